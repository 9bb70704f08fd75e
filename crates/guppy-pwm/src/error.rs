//! The crate's one error type.

use std::path::PathBuf;

use crate::bus::BusError;

/// Why the PCA9685 output could not be set up, or a transfer failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PwmError {
    /// The PWM frequency is outside what the prescale (3..=255) reaches from the oscillator.
    #[error(
        "PWM frequency {hz} Hz is outside what the PCA9685 reaches from its oscillator \
         ({min_hz:.2} to {max_hz:.2} Hz, prescale 255 to 3)"
    )]
    Frequency {
        /// The frequency asked for (Hz).
        hz: f64,
        /// The lowest frequency (prescale 255, Hz).
        min_hz: f64,
        /// The highest frequency (prescale 3, Hz).
        max_hz: f64,
    },
    /// The oscillator frequency is not a positive number of at most 50 MHz.
    #[error("oscillator frequency {hz} Hz is not in (0, 50e6] Hz")]
    Oscillator {
        /// The value given (Hz).
        hz: f64,
    },
    /// No motors, or more than the chip's 16 channels or the controller's motors.
    #[error("{motors} motors: the PCA9685 output drives 1 to 16")]
    MotorCount {
        /// Motors configured.
        motors: usize,
    },
    /// A motor's channel is outside 0..=15.
    #[error("motor {motor}: channel {channel} is outside 0..=15")]
    Channel {
        /// The motor (0-based).
        motor: usize,
        /// The channel given.
        channel: u8,
    },
    /// Two motors on one channel.
    #[error("channel {channel} is used by motors {first} and {second}")]
    DuplicateChannel {
        /// The channel.
        channel: u8,
        /// The first motor using it.
        first: usize,
        /// The second.
        second: usize,
    },
    /// A motor's pulse limits break 500 <= min < neutral < max <= 2500 us.
    #[error(
        "motor {motor}: pulse limits min {min_us} us, neutral {neutral_us} us, max {max_us} us \
         break 500 <= min < neutral < max <= 2500 us"
    )]
    PulseLimits {
        /// The motor.
        motor: usize,
        /// Shortest pulse (us).
        min_us: f64,
        /// Neutral pulse (us).
        neutral_us: f64,
        /// Longest pulse (us).
        max_us: f64,
    },
    /// The PWM period cannot hold the longest pulse.
    #[error(
        "motor {motor}: its longest pulse {max_us} us does not fit in the PWM period \
         {period_us:.1} us"
    )]
    PeriodTooShort {
        /// The motor.
        motor: usize,
        /// Its longest pulse (us).
        max_us: f64,
        /// The period at the actual frequency (us).
        period_us: f64,
    },
    /// The arming time is negative or not finite.
    #[error("arming time {seconds} s is not a finite number >= 0")]
    Arming {
        /// The value given (s).
        seconds: f64,
    },
    /// The 7-bit address is outside 0x03..=0x77.
    #[error("I2C address {address:#04x} is not a 7-bit device address (0x03 to 0x77)")]
    Address {
        /// The address given.
        address: u16,
    },
    /// The I2C device could not be opened (missing bus, no i2c-dev, permissions).
    #[error("cannot open I2C bus {}", path.display())]
    Open {
        /// The device path.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// The adapter cannot do the SMBus transfers the driver uses.
    #[error(
        "I2C bus {}: the adapter lacks SMBus byte-data or I2C-block writes (functionality {funcs:#010x})",
        path.display()
    )]
    Unsupported {
        /// The device path.
        path: PathBuf,
        /// The adapter's functionality bits (`I2C_FUNCS`).
        funcs: u64,
    },
    /// No chip answered at the address (or the start sequence failed).
    #[error("no PCA9685 answers at {address:#04x} on {}", path.display())]
    NoChip {
        /// The device path.
        path: PathBuf,
        /// The address.
        address: u16,
        /// The failed transfer.
        source: BusError,
    },
    /// A transfer failed.
    #[error(transparent)]
    Bus(#[from] BusError),
}

impl PwmError {
    /// Whether the error is a configuration fault (the settings, the bus or the chip the
    /// settings name): everything found at start. Only a failed transfer later is not.
    #[must_use]
    pub fn is_config_fault(&self) -> bool {
        !matches!(self, PwmError::Bus(_))
    }
}
