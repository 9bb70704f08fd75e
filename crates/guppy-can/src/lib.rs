//! # guppy-can
//!
//! Blue Robotics T200 thrusters driven through Guppy's thruster board over CAN.
//!
//! Brief overview:
//! - [`T200Interface`]: throttles in [-1, 1] to one classic frame per motor (ids 0x411.. by
//!   default, DLC 4, float32 little-endian), non-blocking, decimated to `tx_hz`, with zeros at
//!   start, at shutdown (also from `Drop`, so on the panic path) and while disabled. Built from
//!   a [`T200Config`]; counts everything in [`Counters`] (send failures by kind and by motor,
//!   and the shutdown's [`ZeroReport`]: which motors' zeros the queue took, a [`MotorSet`]).
//! - [`output`]: the interface as the vehicle tick's `ThrusterOutput` (guppy-control's
//!   `tick`), reporting a [`CanStatus`].
//! - [`BoardMonitor`]: the board's e-stop (0x01B) and heartbeat (0x010) decide
//!   [`DisableReasons`].
//! - [`codec`]: the wire format as pure functions (throttle, board state 0x201, e-stop,
//!   heartbeat).
//! - [`budget`]: bits per frame with worst-case stuffing and [`bus_load`]; above 50 % warns,
//!   above 90 % is refused.
//! - [`CanBus`]: the bus the interface drives, with [`SocketCanBus`] (Linux SocketCAN),
//!   [`LoopbackBus`] (in memory, for tests and simulation, optionally behind a small
//!   [`TxQueue`] that refuses frames when full) and [`EmbeddedCanBus`] (any
//!   `embedded-can` non-blocking driver).
//! - [`CanError`]: the crate's one error type, with [`CanError::kind`] ([`ErrorKind`]).
//!
//! Units: throttle is dimensionless in [-1, 1] (the board maps it to 1500 + 400 x throttle us
//! of ESC pulse); rates in Hz; bit rates in bit/s; times as [`std::time::Duration`] and
//! [`MonoTime`] (the caller's monotonic clock: `CLOCK_MONOTONIC` on the vehicle, simulated time
//! in the simulator), passed in so the same schedule runs in both and tests control time.

#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod budget;
pub mod bus;
pub mod codec;
pub mod error;
pub mod frame;
pub mod interface;
pub mod monitor;
pub mod motor_set;
pub mod output;
#[cfg(target_os = "linux")]
mod socketcan_bus;
pub mod time;

pub use budget::{BusLoad, BusVerdict, REFUSE_LOAD, WARN_LOAD, bus_load, frame_bits_worst_case};
pub use bus::{CanBus, EmbeddedCanBus, LoopbackBus, TxQueue};
pub use codec::{EstopPolarity, EstopStatus};
pub use error::{CanError, ErrorKind};
pub use frame::{CanFrame, StandardId, default_throttle_ids, parse_standard_id};
pub use guppy_control::VehicleState;
pub use interface::{Counters, T200Config, T200Interface, WriteReport, ZeroReport};
pub use monitor::{BoardMonitor, DisableReasons, HeartbeatFault, MonitorConfig};
pub use motor_set::MotorSet;
pub use output::CanStatus;
#[cfg(target_os = "linux")]
pub use socketcan_bus::SocketCanBus;
pub use time::MonoTime;
