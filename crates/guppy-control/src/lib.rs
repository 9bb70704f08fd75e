//! # guppy-control
//!
//! The pure chassis-controller core of guppy-control: no I/O, no threads, no clocks and no heap
//! allocation on the per-tick path. The design-time figures built on it (`guppy check`'s
//! analysis, loop margins, the identification excitation, the benchmarks) are guppy-design's.
//!
//! Brief overview:
//! - [`params`]: [`params::ChassisControllerParams`] and its validation, with errors that name
//!   the parameter (reading it from ROS 2 parameters is the configuration crate's job).
//! - [`geometry`]: motor poses to the 6 x N motor coefficient matrix (torque = r x F).
//! - [`allocation`]: the exact box-constrained least-squares thrust allocator.
//! - [`capability`]: the largest pure wrench along an axis within the thrust box (a small
//!   linear program, run when the parameters change: the shaping's derived limits).
//! - [`rng`]: the project's one random number generator (SplitMix64, Box-Muller).
//! - [`thruster`]: the T200 thrust curve, Newtons <-> throttle.
//! - [`controller`]: [`controller::ChassisController`], whose `tick` runs the control law:
//!   velocity [`pid`], [`feedforward`] (drag, restoring forces), [`station_keeping`], then
//!   allocation and the thruster curve.
//! - [`supervisor`]: [`supervisor::Supervisor`], the gate around the controller that the node
//!   and the simulator share: vehicle state ([`VehicleState`]), cmd_vel and odometry watchdogs,
//!   the thruster board's disable reasons, hold requests. Time comes in as an argument.
//! - [`fault`]: thruster faults found from the residual wrench (the motion the odometry shows
//!   against the thrust given, through a vehicle model), a CUSUM per motor; the tick disables
//!   a detected motor at once.
//! - [`tick`]: [`tick::VehicleTick`], the one tick the node's control thread and the
//!   simulator's closed loop both run: the thruster output's board status, the supervisor's
//!   step, the output's update ([`tick::ThrusterOutput`]).
//!
//! Conventions: ROS REP-103. Body frame `base_link` is FLU (X forward, Y left, Z up) with its
//! origin at the centre of mass; wrenches are ordered `[Fx, Fy, Fz, Tx, Ty, Tz]` in N and N m.
//! SI units everywhere except motor angles, which the params file gives in degrees.

pub mod allocation;
pub mod capability;
pub mod controller;
pub mod fault;
pub mod feedforward;
pub mod geometry;
pub mod params;
pub mod pid;
pub mod rng;
pub mod shaping;
pub mod sources;
pub mod station_keeping;
pub mod supervisor;
pub mod thruster;
pub mod tick;
pub mod vehicle_state;

pub use vehicle_state::VehicleState;

/// Most motors a vehicle may have; fixed so the allocator needs no heap.
pub const MAX_MOTORS: usize = 16;

/// The slowest rate any rate setting accepts (Hz): a 10 s period. Slower is no use to a
/// control loop, and 1e-300 Hz would make a period no `Duration` can hold. The node's `*_hz`
/// parameters, the CAN interface's rates and every `--*-hz` flag check against this range.
pub const MIN_RATE_HZ: f64 = 0.1;
/// The fastest rate any rate setting accepts (Hz).
pub const MAX_RATE_HZ: f64 = 10_000.0;

/// Names of the six wrench axes, in order.
pub const AXIS_NAMES: [&str; 6] = ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"];
