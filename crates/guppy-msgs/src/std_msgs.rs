//! `std_msgs`: the header, the Float32 the motor-force topics carry, and the UInt16MultiArray
//! of the pulse-width topic.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::ros_message;

/// `std_msgs/msg/Header`: when and in which frame a stamped message was measured.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Time of the measurement.
    pub stamp: Time,
    /// Frame the data are expressed in (`odom`, `base_link`, ...).
    pub frame_id: String,
}

/// `std_msgs/msg/Float32`: one number. On `/sim/motor_forces/m_i`, a thrust in N.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Float32 {
    /// The value.
    pub data: f32,
}

ros_message!(
    Header,
    "std_msgs",
    "Header",
    "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01"
);
ros_message!(
    Float32,
    "std_msgs",
    "Float32",
    "RIHS01_7170d3d8f841f7be3172ce5f4f59f3a4d7f63b0447e8b33327601ad64d83d6e2"
);

/// `std_msgs/msg/MultiArrayDimension`: one dimension of a multi-array.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// What the dimension indexes (`motor`).
    pub label: String,
    /// Its length.
    pub size: u32,
    /// Elements spanned by one step of this dimension and every one after it.
    pub stride: u32,
}

/// `std_msgs/msg/MultiArrayLayout`: how a multi-array's flat `data` is laid out.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// The dimensions, outermost first.
    pub dim: Vec<MultiArrayDimension>,
    /// Elements before the first one.
    pub data_offset: u32,
}

/// `std_msgs/msg/UInt16MultiArray`: on `<node>/thruster_pulses`, every motor's pulse width
/// (us) in motor order.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct UInt16MultiArray {
    /// The layout (one dimension, `motor`).
    pub layout: MultiArrayLayout,
    /// The values.
    pub data: Vec<u16>,
}

ros_message!(
    MultiArrayDimension,
    "std_msgs",
    "MultiArrayDimension",
    "RIHS01_5e773a60a4c7fc8a54985f307c7837aa2994252a126c301957a24e31282c9cbe"
);
ros_message!(
    MultiArrayLayout,
    "std_msgs",
    "MultiArrayLayout",
    "RIHS01_4c66e6f78e740ac103a94cf63259f968e48c617e7699e829b63c21a5cb50dac6"
);
ros_message!(
    UInt16MultiArray,
    "std_msgs",
    "UInt16MultiArray",
    "RIHS01_94fe73428ec63baecc774f8fb82406123e9291cf728f1b7c91caf5335129492b"
);
