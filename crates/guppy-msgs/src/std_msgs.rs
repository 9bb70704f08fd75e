//! `std_msgs`: the header and the Float32 the motor-force topics carry.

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
