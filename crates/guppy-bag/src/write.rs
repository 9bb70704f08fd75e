//! Writing ROS 2 messages into MCAP: the CDR payload of a message (as ros2-client's encoder
//! writes it) and the `ros2msg` schema text of its type, as rosbag2 stores them. The recorder
//! of scenario runs (`guppy sim --record`, in guppy-lab) builds its file from these.

use byteorder::LittleEndian;
use serde::Serialize;

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// A message type has no `.msg` definition in [`DEFINITIONS`].
    #[error("no message definition for {name}")]
    NoDefinition {
        /// `pkg/Type`.
        name: String,
    },
    /// A message could not be CDR-encoded.
    #[error("CDR encoding of {type_name}: {message}")]
    Cdr {
        /// The ROS type, or the Rust type when it has none.
        type_name: &'static str,
        /// What the encoder said.
        message: String,
    },
    /// The MCAP writer failed.
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// The file could not be created or written.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The recording's path.
        path: std::path::PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
}

/// The CDR encapsulation header of a little-endian plain CDR payload (representation
/// identifier `CDR_LE` = 0x0001, options 0).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// The `.msg` text of every type the recording uses (ROS 2's definitions, comments left out),
/// by `pkg/Type`. Field types name their package, so each text stands on its own.
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec"),
    (
        "std_msgs/Header",
        "builtin_interfaces/Time stamp\nstring frame_id",
    ),
    ("std_msgs/Float32", "float32 data"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z"),
    (
        "geometry_msgs/Quaternion",
        "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    ),
    (
        "geometry_msgs/Pose",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    ),
    (
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose pose\nfloat64[36] covariance",
    ),
    (
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular",
    ),
    (
        "geometry_msgs/TwistWithCovariance",
        "geometry_msgs/Twist twist\nfloat64[36] covariance",
    ),
    (
        "geometry_msgs/Wrench",
        "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque",
    ),
    (
        "geometry_msgs/WrenchStamped",
        "std_msgs/Header header\ngeometry_msgs/Wrench wrench",
    ),
    (
        "geometry_msgs/PoseStamped",
        "std_msgs/Header header\ngeometry_msgs/Pose pose",
    ),
    (
        "guppy_msgs/State",
        "uint8 STARTUP=0\nuint8 HOLDING=1\nuint8 NAV=2\nuint8 TASK=3\nuint8 TELEOP=4\n\
         uint8 DISABLED=5\nuint8 FAULT=6\nuint8 state",
    ),
    (
        "nav_msgs/Odometry",
        "std_msgs/Header header\nstring child_frame_id\n\
         geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist",
    ),
];

fn definition_text(name: &str) -> Result<&'static str, RecordError> {
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
        .ok_or_else(|| RecordError::NoDefinition {
            name: name.to_owned(),
        })
}

/// The complex field types of a `.msg` text, in order (`pkg/Type`, array suffixes dropped).
fn field_types(text: &str) -> Vec<&str> {
    text.lines()
        .filter_map(|line| line.split_whitespace().next())
        .map(|ty| ty.split('[').next().unwrap_or(ty))
        .filter(|ty| ty.contains('/'))
        .collect()
}

/// The `ros2msg` schema of `pkg/Type`: its text, then every type it depends on (depth first,
/// each once) after the rosbag2 separator.
pub fn message_definition(root: &str) -> Result<String, RecordError> {
    let mut text = definition_text(root)?.to_owned();
    let mut done = vec![root.to_owned()];
    let mut stack: Vec<String> = field_types(definition_text(root)?)
        .into_iter()
        .rev()
        .map(str::to_owned)
        .collect();
    while let Some(name) = stack.pop() {
        if done.contains(&name) {
            continue;
        }
        let body = definition_text(&name)?;
        text.push_str("\n================================================================================\nMSG: ");
        text.push_str(&name);
        text.push('\n');
        text.push_str(body);
        stack.extend(field_types(body).into_iter().rev().map(str::to_owned));
        done.push(name);
    }
    Ok(text)
}

/// `message` as a ROS 2 CDR payload: the encapsulation header, then the little-endian CDR body
/// (aligned from the end of the header, as ROS 2 does).
pub fn cdr<T: Serialize>(message: &T) -> Result<Vec<u8>, RecordError> {
    let mut bytes = CDR_LE_HEADER.to_vec();
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut bytes, message).map_err(|e| {
        RecordError::Cdr {
            type_name: std::any::type_name::<T>(),
            message: e.to_string(),
        }
    })?;
    Ok(bytes)
}
