//! `nav_msgs`: odometry.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::{PoseWithCovariance, TwistWithCovariance};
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

ros_message!(Odometry, "nav_msgs", "Odometry");
