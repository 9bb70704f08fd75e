//! # guppy-pwm
//!
//! Blue Robotics T200 thrusters through Basic ESCs, driven by RC-style PWM from an NXP PCA9685
//! (16 channels, 12 bits) over Linux I2C.
//!
//! - [`regs`]: the chip's registers and the register math: the prescale for a PWM frequency,
//!   the frequency a prescale gives, the 12-bit counts of a pulse width.
//! - [`bus`]: the [`I2cBus`] the driver speaks (SMBus byte-data and I2C-block transfers only),
//!   with [`LinuxI2c`] (`/dev/i2c-N`, the `I2C_SMBUS` ioctl) and [`Pca9685Model`] (an in-memory
//!   emulation of the chip's 256 registers, for tests and simulation).
//! - [`motor`]: per motor its channel, direction and pulse limits ([`MotorPwm`]), and the
//!   output's settings ([`PwmConfig`]) with their checks.
//! - [`output`]: [`Pca9685Output`], the start sequence, ESC arming, neutral on zero thrust and
//!   at shutdown (also from `Drop`), per-motor error counts; the vehicle tick's
//!   `ThrusterOutput`, reporting a [`PwmStatus`].
//! - [`PwmError`]: the crate's one error type.
//!
//! Units: pulse widths in microseconds (us), frequencies in Hz, times in nanoseconds of the
//! caller's monotonic clock (as the tick's `now_ns`). A throttle t in [-1, 1] is the board
//! protocol's pulse 1500 + 400 t us (guppy-control's `thruster::pwm_from_throttle`); the tick's
//! throttles come from the T200 curve at the supply voltage, so the pulses follow Blue
//! Robotics' measured table (dead band and forward/reverse asymmetry included).

#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod bus;
pub mod error;
pub mod motor;
pub mod output;
pub mod params;
pub mod regs;
pub mod report;

pub use bus::{BusError, I2cBus, LinuxI2c, Pca9685Model};
pub use error::PwmError;
pub use motor::{MotorPwm, PwmConfig};
pub use output::{Pca9685Output, PwmStatus};
