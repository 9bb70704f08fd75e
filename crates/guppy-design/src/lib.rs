//! # guppy-design
//!
//! Design-time figures of guppy-control, built on the real-time core (guppy-control) and
//! never run on the control thread:
//! - [`analysis`]: what a parameter set allows (largest wrench per axis, conditioning of H,
//!   regularisation bias, bounds beyond the T200 curve), as `guppy check` prints it.
//! - [`margins`]: each velocity loop's gain and phase margins on a first-order plant.
//! - [`excitation`]: the bounded `/cmd_vel` sequences (steps and chirps per axis) of an
//!   identification run, a pure function of time (`guppy excite`, `guppy sim --scenario excite`).
//! - [`bench`]: the allocation benchmark's workloads and the allocator and tick timing (this
//!   crate reads the monotonic clock; the core does not).
//!
//! Conventions as in guppy-control: body FLU, wrenches `[Fx, Fy, Fz, Tx, Ty, Tz]` in N and N m.

pub mod analysis;
pub mod bench;
pub mod excitation;
pub mod margins;
