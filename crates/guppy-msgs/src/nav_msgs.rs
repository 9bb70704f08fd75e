//! `nav_msgs`: odometry.

use serde::{Deserialize, Serialize};

use nalgebra::{UnitQuaternion, Vector3, Vector6};

use crate::builtin_interfaces::Time;
use crate::geometry_msgs::{Pose, PoseWithCovariance, TwistWithCovariance};
use crate::ros_message;
use crate::std_msgs::Header;

/// `nav_msgs/msg/Odometry`: the pose in `header.frame_id` (the world frame `odom`, ENU) and the
/// twist in `child_frame_id` (the body frame `base_link`, FLU).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and world frame.
    pub header: Header,
    /// Body frame of the twist.
    pub child_frame_id: String,
    /// Pose of the body in the world frame.
    pub pose: PoseWithCovariance,
    /// Twist of the body, in body axes.
    pub twist: TwistWithCovariance,
}

ros_message!(
    Odometry,
    "nav_msgs",
    "Odometry",
    "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0"
);

impl Odometry {
    /// An odometry message in `odom` (pose: position in m, world ENU; orientation body to
    /// world) and `base_link` (twist in body FLU axes, m/s and rad/s), zero covariances.
    pub fn from_state(
        stamp: Time,
        position_world_m: &Vector3<f64>,
        orientation: &UnitQuaternion<f64>,
        twist_body: &Vector6<f64>,
    ) -> Self {
        Self {
            header: Header {
                stamp,
                frame_id: "odom".to_owned(),
            },
            child_frame_id: "base_link".to_owned(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: position_world_m.into(),
                    orientation: orientation.into(),
                },
                ..PoseWithCovariance::default()
            },
            twist: TwistWithCovariance {
                twist: twist_body.into(),
                ..TwistWithCovariance::default()
            },
        }
    }
}
