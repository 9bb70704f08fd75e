//! # guppy-sim
//!
//! A 6-DOF underwater-vehicle simulator for guppy-control: Fossen's model (Handbook of Marine
//! Craft Hydrodynamics and Motion Control, 2nd ed., 2021) with the real thruster chain and a
//! noisy odometry sensor, deterministic from a seed.
//!
//! Main types:
//! - [`Simulator`]: one vehicle in the water, stepped at a fixed rate (default 1 kHz RK4);
//!   built from a [`SimConfig`] = [`VehicleModel`] + [`ThrusterSettings`] + [`CurrentSettings`]
//!   + [`OdometrySettings`] + rate + seed.
//! - [`SimVehicle`]: the built-in vehicles (`config/sim/guppy.yaml`,
//!   `config/sim/bluerov2_heavy.yaml`); [`config::load_sim_file`] reads any such file (ROS 2
//!   params format, node `guppy_sim`).
//! - [`Dynamics`] and [`RigidBodyState`]: the equations of motion and the true state;
//!   [`dynamics`] documents the equations.
//! - [`thrusters`]: throttle -> board PWM (50 Hz sample-and-hold, 500 ms timeout) -> T200
//!   thrust at the supply voltage -> first-order lag; or direct forces (Gazebo-style).
//! - [`Odometry`]: what the sensor fusion reports ([`odometry`] documents the noise model).
//! - [`open_loop`]: forces-in, states-out runs for model validation (`guppy sim --open-loop`).
//! - [`closed_loop`] and [`scenario`]: the vehicle's control loop against the simulated
//!   vehicle and the scenarios scored on it. The offline tools built on them (analyze,
//!   identify, robustness sets, tuning, reports, recordings) are guppy-lab's.
//! - [`SimError`]: every error, naming the parameter or the simulated time.
//!
//! ## Conventions
//! ROS REP-103: world frame `odom` is ENU (Z up, gravity along -Z), body frame `base_link` is
//! FLU (X forward, Y left, Z up). Quaternions are world <- body; in ROS order they are
//! `[x, y, z, w]` ([`RigidBodyState::orientation_xyzw`]). Twists are `[u, v, w, p, q, r]` in body
//! axes (m/s, rad/s), wrenches `[Fx, Fy, Fz, Tx, Ty, Tz]` in body axes about the body origin
//! (N, N m), torque = r x F. SI units everywhere except motor angles (degrees, as in the
//! controller's params). Time is simulated nanoseconds (`u64`), exact.
//!
//! ## Driving a simulation (what a scenario runner does)
//! ```
//! use guppy_sim::{SimVehicle, Simulator};
//!
//! let mut config = guppy_sim::load_builtin(SimVehicle::Guppy)?.config;
//! config.seed = 7; // change anything before building: current, noise, seed
//! let mut sim = Simulator::new(&config)?;
//! // Forward: m0, m1 (front, angled forward) ahead, m2, m3 (rear, angled backward) reversed.
//! let throttles = [0.3, 0.3, -0.3, -0.3, 0.0, 0.0, 0.0, 0.0];
//! for tick in 0..1000 {
//!     // Latest odometry the controller would have (sampled at 50 Hz, 20 ms late, noisy).
//!     if let Some(odometry) = sim.latest_odometry() {
//!         let _position = odometry.position_world_m;
//!     }
//!     // Send what the controller sends the board (here at 100 Hz): one frame per motor.
//!     if tick % 10 == 0 {
//!         sim.send_throttles(&throttles)?;
//!     }
//!     sim.step()?; // 1 ms
//! }
//! let truth = sim.body(); // the true state, for metrics
//! assert!(truth.position_world_m.x > 0.0);
//! # Ok::<(), guppy_sim::SimError>(())
//! ```
//! Or [`Simulator::set_motor_forces`] to drive it with Newtons per motor (the Gazebo topics'
//! contract). [`Simulator::snapshot`] / [`Simulator::restore`] save and rewind the complete
//! state; [`Simulator::applied_thrust_n`] and [`Simulator::diagnostics`] tell what the last step
//! applied.
//!
//! Randomness: guppy-control's SplitMix64 generator with Box-Muller Gaussians ([`rng`]), one
//! stream per noise source derived from [`SimConfig::seed`], so a run is bit-identical for a
//! seed and never changes under a dependency update.

#![warn(missing_docs)]

pub mod bench;
pub mod board;
pub mod closed_loop;
pub mod config;
pub mod current;
pub mod dynamics;
mod error;
pub mod excite;
pub mod fault_scenario;
pub mod model;
pub mod odometry;
pub mod open_loop;
/// The project's one generator, from guppy-control.
pub use guppy_control::rng;
pub mod scenario;
pub mod sensor_scenarios;
pub mod sensors;
pub mod simulator;
mod supervision;
pub mod thrusters;
pub mod vehicles;

pub use config::{LoadedSimConfig, SIM_NODE_NAME, SimWarning, load_sim_file, parse_sim_str};
pub use current::CurrentSettings;
pub use dynamics::{Dynamics, RigidBodyState};
pub use error::{SimError, SimErrorKind};
pub use model::VehicleModel;
pub use odometry::{Odometry, OdometrySettings};
pub use simulator::{SimConfig, SimSnapshot, SimState, Simulator, StepDiagnostics};
pub use thrusters::{Pca9685Timing, PwmOutput, ThrusterFault, ThrusterMode, ThrusterSettings};
pub use vehicles::{SimVehicle, load_builtin};
