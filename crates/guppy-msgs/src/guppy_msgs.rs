//! `guppy_msgs`: the vehicle state and the hold-pose service of the team's stack.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::Pose;
use crate::{RosService, ros_message, ros_service_part};

/// `guppy_msgs/msg/State`: the vehicle's mode (published transient-local by the state manager).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct State {
    /// One of the constants below.
    pub state: u8,
}

impl State {
    /// Starting up: no thrust.
    pub const STARTUP: u8 = 0;
    /// Holding station.
    pub const HOLDING: u8 = 1;
    /// Navigating.
    pub const NAV: u8 = 2;
    /// Performing a task.
    pub const TASK: u8 = 3;
    /// Driven by an operator.
    pub const TELEOP: u8 = 4;
    /// Disabled: no thrust.
    pub const DISABLED: u8 = 5;
    /// Fault: no thrust.
    pub const FAULT: u8 = 6;
}

/// `guppy_msgs/srv/SetHoldPose`.
#[derive(Clone, Copy, Debug)]
pub struct SetHoldPose;

/// `guppy_msgs/srv/SetHoldPose` request.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SetHoldPoseRequest {
    /// [`SetHoldPoseRequest::RESET`], `GLOBAL`, `LOCAL` or `RELATIVE` (`uint8 type`).
    pub r#type: u8,
    /// The pose (GLOBAL, world frame) or offset (LOCAL: body frame; RELATIVE: world axes).
    pub pose: Pose,
}

impl SetHoldPoseRequest {
    /// Hold the current pose; `pose` is ignored.
    pub const RESET: u8 = 0;
    /// Hold `pose`, world frame.
    pub const GLOBAL: u8 = 1;
    /// `pose` is an offset in the body frame.
    pub const LOCAL: u8 = 2;
    /// `pose` is an offset in world axes.
    pub const RELATIVE: u8 = 3;
}

/// `guppy_msgs/srv/SetHoldPose` response: empty, which ROS 2 carries as one `uint8`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SetHoldPoseResponse {
    /// Always 0 (an empty message still has one member on the wire).
    pub structure_needs_at_least_one_member: u8,
}

impl RosService for SetHoldPose {
    const PACKAGE: &'static str = "guppy_msgs";
    const NAME: &'static str = "SetHoldPose";
    type Request = SetHoldPoseRequest;
    type Response = SetHoldPoseResponse;
    const REQUEST_TYPE_HASH: &'static str =
        "RIHS01_bd6872705abf3266b31139873960e1a3ed2edeaecb3a64871b6640104a90e907";
    const RESPONSE_TYPE_HASH: &'static str =
        "RIHS01_dbfb0b51a8b9ede69be739e4ffbde11f49970398601c65c927ad2feba795291e";
}

ros_message!(
    State,
    "guppy_msgs",
    "State",
    "RIHS01_280f08b17c25f02aeffcfcebfd935df59d20a53b4c0b8a85c1ced256826ce08e"
);
ros_service_part!(SetHoldPoseRequest);
ros_service_part!(SetHoldPoseResponse);
