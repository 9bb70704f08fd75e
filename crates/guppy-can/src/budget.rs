//! The CAN bus budget: bits per frame with worst-case bit stuffing, and the load our traffic
//! puts on the bus.
//!
//! A classic frame with a standard (11-bit) id and `n` data bytes has 34 + 8n bits that are
//! subject to bit stuffing (SOF, id, RTR, IDE, r0, DLC, data, CRC) and 13 that are not (CRC
//! delimiter, ACK slot and delimiter, 7 EOF bits, 3 intermission bits). The transmitter inserts
//! a stuff bit after 5 equal bits, and the worst case is one after the first 5 bits and then one
//! every 4: floor((34 + 8n - 1) / 4) stuff bits. For the 4-byte throttle frame that is
//! 66 + 16 + 13 = 95 bits (79 without stuffing), 190 us at 500 kbit/s.

use crate::error::CanError;
use std::fmt;

/// Above this fraction of the bus, start-up warns.
pub const WARN_LOAD: f64 = 0.5;
/// Above this fraction of the bus, start-up refuses.
pub const REFUSE_LOAD: f64 = 0.9;
/// Data bytes in every frame this crate sends (throttle and board state frames).
pub const FRAME_DATA_BYTES: usize = 4;

/// Bits on the wire of a classic standard-id data frame with `data_len` bytes, without stuffing,
/// including the 3-bit intermission.
#[must_use]
pub const fn frame_bits_unstuffed(data_len: usize) -> u32 {
    (47 + 8 * data_len) as u32
}

/// Bits on the wire of a classic standard-id data frame with `data_len` bytes, with worst-case
/// bit stuffing, including the 3-bit intermission.
#[must_use]
pub const fn frame_bits_worst_case(data_len: usize) -> u32 {
    let stuffed_region = 34 + 8 * data_len;
    (stuffed_region + (stuffed_region - 1) / 4 + 13) as u32
}

/// How a load compares with the limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BusVerdict {
    /// At most [`WARN_LOAD`].
    Ok,
    /// Above [`WARN_LOAD`], at most [`REFUSE_LOAD`]: allowed with a warning.
    Warn,
    /// Above [`REFUSE_LOAD`]: refused.
    Refuse,
}

/// The load a stream of 4-byte frames puts on the bus, worst case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusLoad {
    /// Frames sent per second.
    pub frames_per_second: f64,
    /// Bits per frame with worst-case stuffing.
    pub bits_per_frame: u32,
    /// Bits per frame without stuffing (the best case).
    pub bits_per_frame_unstuffed: u32,
    /// Bus bit rate, bit/s.
    pub bitrate: u32,
}

impl BusLoad {
    /// Worst-case bits per second on the bus.
    #[must_use]
    pub fn bits_per_second(&self) -> f64 {
        self.frames_per_second * f64::from(self.bits_per_frame)
    }

    /// Worst-case fraction of the bus's time used (0..; above 1 the bus cannot carry it).
    #[must_use]
    pub fn load(&self) -> f64 {
        self.bits_per_second() / f64::from(self.bitrate)
    }

    /// Best-case (no stuffing) fraction of the bus's time used.
    #[must_use]
    pub fn load_unstuffed(&self) -> f64 {
        self.frames_per_second * f64::from(self.bits_per_frame_unstuffed) / f64::from(self.bitrate)
    }

    /// [`BusLoad::load`] in percent.
    #[must_use]
    pub fn percent(&self) -> f64 {
        100.0 * self.load()
    }

    /// Time one frame occupies the bus, worst case, in microseconds.
    #[must_use]
    pub fn frame_time_us(&self) -> f64 {
        1e6 * f64::from(self.bits_per_frame) / f64::from(self.bitrate)
    }

    /// How the worst-case load compares with [`WARN_LOAD`] and [`REFUSE_LOAD`].
    #[must_use]
    pub fn verdict(&self) -> BusVerdict {
        let load = self.load();
        if load.is_nan() || load > REFUSE_LOAD {
            BusVerdict::Refuse
        } else if load > WARN_LOAD {
            BusVerdict::Warn
        } else {
            BusVerdict::Ok
        }
    }

    /// `Ok(self)` unless the verdict is [`BusVerdict::Refuse`], then [`CanError::BusOverload`]
    /// with the numbers.
    pub fn check(self) -> Result<BusLoad, CanError> {
        match self.verdict() {
            BusVerdict::Refuse => Err(CanError::BusOverload {
                load: self,
                limit_percent: 100.0 * REFUSE_LOAD,
            }),
            BusVerdict::Ok | BusVerdict::Warn => Ok(self),
        }
    }
}

impl fmt::Display for BusLoad {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:.1} frames/s x {} bits (worst-case stuffing) = {:.0} bit/s = {:.1} % of {} bit/s \
             ({:.1} % without stuffing)",
            self.frames_per_second,
            self.bits_per_frame,
            self.bits_per_second(),
            self.percent(),
            self.bitrate,
            100.0 * self.load_unstuffed(),
        )
    }
}

/// The worst-case load of `frames_per_second` classic 4-byte standard-id frames at `bitrate`
/// bit/s. For `guppy check`: `bus_load(tx_hz * motors, bitrate)`.
#[must_use]
pub fn bus_load(frames_per_second: f64, bitrate: u32) -> BusLoad {
    BusLoad {
        frames_per_second,
        bits_per_frame: frame_bits_worst_case(FRAME_DATA_BYTES),
        bits_per_frame_unstuffed: frame_bits_unstuffed(FRAME_DATA_BYTES),
        bitrate,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_per_frame() {
        // Standard-id classic frames: 55 + 10 n bits worst case (the usual closed form).
        for n in 0..=8usize {
            assert_eq!(frame_bits_worst_case(n), 55 + 10 * n as u32);
            assert_eq!(frame_bits_unstuffed(n), 47 + 8 * n as u32);
        }
        assert_eq!(frame_bits_worst_case(4), 95);
        assert_eq!(frame_bits_unstuffed(4), 79);
    }

    #[test]
    fn guppy_default_budget() {
        // 8 motors at 100 Hz, 500 kbit/s: 800 frames/s x 95 bits = 76 kbit/s = 15.2 %.
        let load = bus_load(800.0, 500_000);
        assert!((load.percent() - 15.2).abs() < 1e-9, "{load}");
        assert!((load.frame_time_us() - 190.0).abs() < 1e-9);
        assert_eq!(load.verdict(), BusVerdict::Ok);
        assert!(load.check().is_ok());
        assert!(load.to_string().contains("15.2 %"), "{load}");
    }

    #[test]
    fn warn_and_refuse_limits() {
        // 1 kHz x 8 motors is 152 %: the bus cannot carry it.
        let overload = bus_load(8000.0, 500_000);
        assert_eq!(overload.verdict(), BusVerdict::Refuse);
        let e = overload.check().unwrap_err();
        assert!(e.to_string().contains("152.0 %"), "{e}");
        assert_eq!(e.kind(), crate::ErrorKind::Config);
        // Up to 50 % is allowed silently, above warns; up to 90 % warns, above refuses.
        let at = |load: f64| bus_load(load * 500_000.0 / 95.0, 500_000).verdict();
        assert_eq!(at(0.4999), BusVerdict::Ok);
        assert_eq!(at(0.5001), BusVerdict::Warn);
        assert_eq!(at(0.8999), BusVerdict::Warn);
        assert_eq!(at(0.9001), BusVerdict::Refuse);
        assert_eq!(bus_load(1.0, 0).verdict(), BusVerdict::Refuse);
    }
}
