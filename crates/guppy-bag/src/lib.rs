//! # guppy-bag
//!
//! ROS 2 recordings in MCAP: [`read_recording`] / [`parse_recording`] read what
//! `guppy sim --record` writes and what `ros2 bag record -s mcap` writes, decoded per topic
//! with the guppy-msgs types, every size checked before it is allocated ([`read`] documents
//! the bounds); [`write`] encodes messages (ROS 2 CDR) and their `ros2msg` schemas for a
//! recorder. No simulator, no controller: the offline tools (guppy-lab) and the binary build
//! on it.

pub mod read;
pub mod write;

pub use read::*;
