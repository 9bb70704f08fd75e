//! # guppy-node
//!
//! The `control_chassis` ROS 2 node of guppy-control, over real DDS with `ros2-client` (pure
//! Rust, no ROS install). The sim-node that plays Gazebo's part is the `guppy-sim-node`
//! crate, so this one does not link the simulator.
//!
//! Brief overview:
//! - [`node::run_node`]: the node. A ROS side (one thread, async) and a control thread
//!   ([`control::ControlLoop`]) joined by lock-free cells and bounded queues ([`shared`]).
//! - [`control`]: the control thread: absolute-deadline ticks at `dt_us`, watchdogs, the
//!   vehicle state ([`guppy_control::VehicleState`]), the controller, the thruster output
//!   ([`control::NodeOutput`]).
//! - [`thrusters`]: the output `thruster_output` names: Guppy's board over CAN, ESCs on a
//!   PCA9685 over I2C, or none.
//! - [`config`]: the params files: controller parameters plus the node's own
//!   ([`config::NodeParams`]).
//! - [`param_bridge`]: `ros2 param set` validated and applied between ticks.
//! - [`diagnostics`]: the 1 Hz `/diagnostics` message.
//! - [`faults`]: thruster faults the control thread found: logged once, written into
//!   `disabled_motors`, on `/diagnostics` and the latched `thruster_faults` topic.
//! - [`sensors`]: the IMU, pressure and DVL subscriptions, their checks, the sources' diagnostics.
//! - [`ros_env`]: `ROS_DOMAIN_ID`, `ROS_LOCALHOST_ONLY`, `ROS_AUTOMATIC_DISCOVERY_RANGE`,
//!   `RMW_IMPLEMENTATION`; topic and QoS helpers.
//! - [`state_topic`]: `/state` from latching and volatile publishers alike, and the report
//!   of publishers that match neither subscription; [`state_pub`]: `guppy state`, a latched
//!   `/state` publisher for bench tests.
//! - [`bench`]: the control-loop jitter benchmark and the DDS latency probe.
//! - [`excite`]: `guppy excite`, an identification run's bounded `/cmd_vel` sequence.
//! - [`clock`]: `CLOCK_MONOTONIC`, absolute sleeps, `--realtime`.
//! - [`wake`], [`outputs_ready`]: new input wakes the control thread; its outputs wake the
//!   publisher.
//!
//! Frames and units as everywhere in guppy-control: world `odom` ENU, body `base_link` FLU,
//! SI units, quaternions (x, y, z, w) on the wire.

pub mod bench;
pub mod clock;
pub mod config;
pub mod control;
pub mod diagnostics;
mod error;
pub mod excite;
pub mod faults;
pub mod log_limit;
pub mod node;
pub mod outputs_ready;
pub mod param_bridge;
pub mod ros_env;
pub mod sensors;
pub mod shared;
pub mod state_pub;
pub mod state_topic;
mod tasks;
pub mod thrusters;
pub mod wake;

pub use error::{NodeError, NodeErrorKind, ros};
