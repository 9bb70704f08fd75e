//! # guppy-msgs
//!
//! The ROS 2 message and service types guppy-control speaks, as plain serde structs with the
//! fields in `.msg` order (which is what the CDR wire format needs), each tagged with its ROS
//! type name through [`RosMessage`] / [`RosService`].
//!
//! Brief overview:
//! - [`builtin_interfaces::Time`], [`std_msgs::Header`], [`std_msgs::Float32`],
//!   [`std_msgs::UInt16MultiArray`] (with its layout types);
//! - [`geometry_msgs`]: `Vector3`, `Point`, `Quaternion` (ROS order x, y, z, w), `Pose`,
//!   `PoseStamped`, `Twist`, `Wrench`, `WrenchStamped`, with-covariance variants (and
//!   `TwistWithCovarianceStamped`, a DVL's velocity);
//! - [`nav_msgs::Odometry`] (pose in the world frame `odom`, twist in the body frame
//!   `base_link`);
//! - [`sensor_msgs`]: `Imu` and `FluidPressure` (the node's sensors besides odometry);
//! - [`diagnostic_msgs`]: `DiagnosticArray`, `DiagnosticStatus`, `KeyValue`;
//! - [`guppy_msgs`]: `State` and the `SetHoldPose` service;
//! - [`topics`]: the node's name and topic names;
//! - [`type_hashes`]: the RIHS01 type hash of every type the node's DDS endpoints use.
//!
//! On the wire a type `pkg/msg/Name` is the DDS type `pkg::msg::dds_::Name_`
//! ([`RosMessage::dds_type_name`]); a service's request and response are
//! `pkg::srv::dds_::Name_Request_` and `_Response_`. With the `ros2-client` feature (default)
//! every type implements `ros2_client::Message`.
//!
//! Units are SI; frames follow REP-103/105 (world ENU, body FLU).

pub mod builtin_interfaces;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod guppy_msgs;
pub mod nav_msgs;
pub mod printable;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod topics;
pub mod type_hashes;

/// A ROS 2 message type: its package and name (`geometry_msgs`, `Twist`).
pub trait RosMessage {
    /// Package, e.g. `geometry_msgs`.
    const PACKAGE: &'static str;
    /// Type name within the package, e.g. `Twist`.
    const NAME: &'static str;
    /// The RIHS01 type hash (REP 2011) of `pkg/msg/Name`, the same in Jazzy and Kilted
    /// (`tests/interop/type_hashes.py` checks it against rosidl and the ROS 2 wheels).
    const TYPE_HASH: &'static str;

    /// `pkg/msg/Name`, as `ros2 topic info` prints it.
    fn ros_type_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }

    /// `pkg::msg::dds_::Name_`, the DDS type name on the wire.
    fn dds_type_name() -> String {
        format!("{}::msg::dds_::{}_", Self::PACKAGE, Self::NAME)
    }
}

/// A ROS 2 service type: package, name, request and response.
pub trait RosService {
    /// Package, e.g. `guppy_msgs`.
    const PACKAGE: &'static str;
    /// Service name within the package, e.g. `SetHoldPose`.
    const NAME: &'static str;
    /// The request message.
    type Request;
    /// The response message.
    type Response;
    /// The RIHS01 type hash (REP 2011) of `pkg/srv/Name_Request`, which the request
    /// endpoints announce (checked as [`RosMessage::TYPE_HASH`]).
    const REQUEST_TYPE_HASH: &'static str;
    /// The RIHS01 type hash of `pkg/srv/Name_Response`, which the reply endpoints announce.
    const RESPONSE_TYPE_HASH: &'static str;

    /// `pkg/srv/Name_Request`, the request's name in its type description.
    fn ros_request_type_name() -> String {
        format!("{}/srv/{}_Request", Self::PACKAGE, Self::NAME)
    }

    /// `pkg/srv/Name_Response`.
    fn ros_response_type_name() -> String {
        format!("{}/srv/{}_Response", Self::PACKAGE, Self::NAME)
    }

    /// `pkg::srv::dds_::Name_Request_`.
    fn dds_request_type_name() -> String {
        format!("{}::srv::dds_::{}_Request_", Self::PACKAGE, Self::NAME)
    }

    /// `pkg::srv::dds_::Name_Response_`.
    fn dds_response_type_name() -> String {
        format!("{}::srv::dds_::{}_Response_", Self::PACKAGE, Self::NAME)
    }
}

/// Tags a message type with its ROS name and type hash (and `ros2_client::Message` with the
/// feature on).
macro_rules! ros_message {
    ($type:ty, $package:literal, $name:literal, $hash:literal) => {
        impl $crate::RosMessage for $type {
            const PACKAGE: &'static str = $package;
            const NAME: &'static str = $name;
            const TYPE_HASH: &'static str = $hash;
        }
        #[cfg(feature = "ros2-client")]
        impl ros2_client::Message for $type {}
    };
}
pub(crate) use ros_message;

/// A service request or response: `ros2_client::Message` only (its name is the service's).
macro_rules! ros_service_part {
    ($type:ty) => {
        #[cfg(feature = "ros2-client")]
        impl ros2_client::Message for $type {}
    };
}
pub(crate) use ros_service_part;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn service_type_names() {
        use guppy_msgs::SetHoldPose;
        assert_eq!(
            SetHoldPose::dds_request_type_name(),
            "guppy_msgs::srv::dds_::SetHoldPose_Request_"
        );
        assert_eq!(
            SetHoldPose::dds_response_type_name(),
            "guppy_msgs::srv::dds_::SetHoldPose_Response_"
        );
    }

    #[test]
    fn request_type_field_is_named_type() {
        let json =
            serde_json::to_string(&guppy_msgs::SetHoldPoseRequest::default()).expect("serialise");
        assert!(json.starts_with("{\"type\":0"), "{json}");
    }
}
