//! RIHS01 type hashes (REP 2011) of every type on the DDS endpoints of guppy's nodes.
//!
//! ROS 2 from Iron on announces each DataReader's and DataWriter's type hash in its discovery
//! data (USER_DATA `typehash=RIHS01_...;`); tools read it (rclpy's `topic_type_hash`,
//! `ros2 topic info -v`). [`type_hash`] is the lookup the node gives ros2-client for that.
//! The hashes are the same under Jazzy and Kilted; `tests/interop/type_hashes.py` writes the
//! hashes of rosidl and of the ROS 2 wheels' type descriptions, and the ignored test
//! `tests/type_hashes.rs` compares every entry of [`all`] with them.

use crate::builtin_interfaces::Time;
use crate::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance,
    TwistWithCovarianceStamped, Vector3, Wrench, WrenchStamped,
};
use crate::guppy_msgs::{SetHoldPose, State};
use crate::nav_msgs::Odometry;
use crate::sensor_msgs::{FluidPressure, Imu};
use crate::std_msgs::{Float32, Header, MultiArrayDimension, MultiArrayLayout, UInt16MultiArray};
use crate::{RosMessage, RosService};

/// The types of ros2-client's own endpoints (not guppy-msgs types): `/rosout`,
/// `/parameter_events`, the six parameter services' requests and replies, and the
/// participant's `ros_discovery_info`.
const ROS2_CLIENT_TYPES: &[(&str, &str)] = &[
    (
        "rcl_interfaces/msg/Log",
        "RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac",
    ),
    (
        "rcl_interfaces/msg/ParameterEvent",
        "RIHS01_043e627780fcad87a22d225bc2a037361dba713fca6a6b9f4b869a5aa0393204",
    ),
    (
        "rcl_interfaces/srv/DescribeParameters_Request",
        "RIHS01_05dd1c2bc87dec2627105c8070d6f9725c781a4f2ab852975bf105462b82b644",
    ),
    (
        "rcl_interfaces/srv/DescribeParameters_Response",
        "RIHS01_ad6747319613c6131589e062e095b469a46cc764f7d0f12a001a49e6cd893995",
    ),
    (
        "rcl_interfaces/srv/GetParameterTypes_Request",
        "RIHS01_87d7ec5ef545d4daa289d500025d31fb2437bc8b8365ca367161c4dac4be33fd",
    ),
    (
        "rcl_interfaces/srv/GetParameterTypes_Response",
        "RIHS01_ac1335dce67c478e669434f6ac2fbff34fcd529580f272d3006785ba8b54e47f",
    ),
    (
        "rcl_interfaces/srv/GetParameters_Request",
        "RIHS01_135a9e1c3d7cebef792f6687d7ddf99949b21a0bd9a320d863a9110a3f5cf4d6",
    ),
    (
        "rcl_interfaces/srv/GetParameters_Response",
        "RIHS01_9fa773b46e39cc5d02db6224d8fd520bb9caeeffc2b27c96c1e59431baba9f2a",
    ),
    (
        "rcl_interfaces/srv/ListParameters_Request",
        "RIHS01_a1b0b5d6b967a5b8ac5bc8563c3ea678f349e312a6a4967227c5a96bc5ce38df",
    ),
    (
        "rcl_interfaces/srv/ListParameters_Response",
        "RIHS01_31b937b82de3612426be79f231e386259f97e8dc843e3f2845288b4bfa296bdd",
    ),
    (
        "rcl_interfaces/srv/SetParameters_Request",
        "RIHS01_130d46386b7e84ea9ecf60608a4d83cbe5e5cb7c6cc5b712b7a4e3a6c254e932",
    ),
    (
        "rcl_interfaces/srv/SetParameters_Response",
        "RIHS01_7a0e8140a0b8d98308fa81a5403a766e610af29a239caf54b7553227906fc266",
    ),
    (
        "rcl_interfaces/srv/SetParametersAtomically_Request",
        "RIHS01_db0bd950ed5ed867a0e90b225e44dea382d762c0762ff3e0ee842190042a59e5",
    ),
    (
        "rcl_interfaces/srv/SetParametersAtomically_Response",
        "RIHS01_31b1a38c5b0b9d893ee24da45f69638f4561c78461d82d52750f429b534502b8",
    ),
    (
        "rmw_dds_common/msg/ParticipantEntitiesInfo",
        "RIHS01_91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e",
    ),
];

fn message<M: RosMessage>() -> (String, &'static str) {
    (M::ros_type_name(), M::TYPE_HASH)
}

fn service<S: RosService>() -> [(String, &'static str); 2] {
    [
        (S::ros_request_type_name(), S::REQUEST_TYPE_HASH),
        (S::ros_response_type_name(), S::RESPONSE_TYPE_HASH),
    ]
}

/// Every known type as (name in its type description, e.g. `geometry_msgs/msg/Twist` or
/// `guppy_msgs/srv/SetHoldPose_Request`; its RIHS01 hash).
pub fn all() -> Vec<(String, &'static str)> {
    let mut known = vec![
        message::<Time>(),
        message::<Header>(),
        message::<Float32>(),
        message::<MultiArrayDimension>(),
        message::<MultiArrayLayout>(),
        message::<UInt16MultiArray>(),
        message::<Vector3>(),
        message::<Point>(),
        message::<Quaternion>(),
        message::<Pose>(),
        message::<Twist>(),
        message::<Wrench>(),
        message::<WrenchStamped>(),
        message::<PoseStamped>(),
        message::<PoseWithCovariance>(),
        message::<TwistWithCovariance>(),
        message::<TwistWithCovarianceStamped>(),
        message::<Odometry>(),
        message::<Imu>(),
        message::<FluidPressure>(),
        message::<KeyValue>(),
        message::<DiagnosticStatus>(),
        message::<DiagnosticArray>(),
        message::<State>(),
    ];
    known.extend(service::<SetHoldPose>());
    known.extend(
        ROS2_CLIENT_TYPES
            .iter()
            .map(|&(name, hash)| (name.to_owned(), hash)),
    );
    known
}

/// The RIHS01 hash of the type named `ros_type_name` (as in [`all`]), `None` for a type
/// guppy does not use. Called once per endpoint as it is created, not on a hot path.
pub fn type_hash(ros_type_name: &str) -> Option<&'static str> {
    all()
        .into_iter()
        .find(|(name, _)| name == ros_type_name)
        .map(|(_, hash)| hash)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_hash_is_rihs01_and_every_name_once() {
        let known = all();
        for (name, hash) in &known {
            let hex = hash.strip_prefix("RIHS01_").unwrap_or("");
            assert!(
                hex.len() == 64 && hex.bytes().all(|b| b.is_ascii_hexdigit()),
                "{name}: {hash}"
            );
            assert_eq!(known.iter().filter(|(n, _)| n == name).count(), 1, "{name}");
        }
    }

    #[test]
    fn lookup_by_name() {
        assert_eq!(type_hash("geometry_msgs/msg/Twist"), Some(Twist::TYPE_HASH));
        assert_eq!(
            type_hash("guppy_msgs/srv/SetHoldPose_Response"),
            Some(SetHoldPose::RESPONSE_TYPE_HASH)
        );
        assert_eq!(
            type_hash("rcl_interfaces/msg/Log"),
            Some("RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac")
        );
        assert_eq!(type_hash("geometry_msgs/msg/Accel"), None);
    }
}
