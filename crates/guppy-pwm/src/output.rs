//! The PCA9685 as the vehicle tick's [`ThrusterOutput`]: the start sequence, ESC arming, a
//! pulse per motor each tick (neutral whenever thrust is off), per-motor error counts, and
//! neutral on every used channel at shutdown and from `Drop` (so on a panic's unwind too).
//!
//! The chip has no watchdog: it keeps its last pulses if the process dies without unwinding
//! (SIGKILL, power loss of the computer only). docs/pwm.md says what to add.

use std::path::Path;
use std::time::Duration;

use guppy_control::MAX_MOTORS;
use guppy_control::supervisor::BoardStatus;
use guppy_control::tick::{OutputCommand, ThrusterOutput};

use crate::bus::{BusError, I2cBus, LinuxI2c};
use crate::error::PwmError;
use crate::motor::{PwmConfig, PwmTiming};
use crate::regs;

/// Every channel is written again after this long even if its pulse did not change (ns), so
/// a write the chip lost without an error is repaired.
pub const REFRESH_NS: u64 = 1_000_000_000;
/// Attempts per channel for the neutral pulses at shutdown.
pub const SHUTDOWN_ATTEMPTS: u32 = 3;

/// What the output reports after each call (fixed size: the copy allocates nothing).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PwmStatus {
    /// The arming time has passed: pulses other than neutral may go out.
    pub armed: bool,
    /// Updates run.
    pub updates: u64,
    /// Updates that put neutral on every channel (thrust disabled, or still arming).
    pub neutral_updates: u64,
    /// Channel writes the chip took.
    pub writes: u64,
    /// Channel writes that failed, all motors.
    pub write_errors: u64,
    /// Channel writes that failed, by motor.
    pub motor_errors: [u64; MAX_MOTORS],
    /// Motors whose last write failed (bit i: motor i); retried at the next update.
    pub failing: u16,
    /// The last failed transfer.
    pub last_error: Option<BusError>,
    /// Updates whose throttle count was not the motor count (all neutral then).
    pub count_mismatches: u64,
    /// Throttles that were NaN (sent as neutral).
    pub nan_throttles: u64,
    /// The OFF count last commanded, by motor (ON is always 0).
    pub counts: [u16; MAX_MOTORS],
    /// After shutdown: the motors whose neutral the chip took (bit i: motor i).
    pub shutdown_neutral: Option<u16>,
}

/// A PCA9685 driving one ESC per motor.
#[derive(Debug)]
pub struct Pca9685Output<B: I2cBus> {
    bus: B,
    config: PwmConfig,
    timing: PwmTiming,
    neutral: [u16; MAX_MOTORS],
    written: [Option<u16>; MAX_MOTORS],
    armed_at_ns: u64,
    refreshed_ns: u64,
    status: PwmStatus,
    shut_down: bool,
}

impl Pca9685Output<LinuxI2c> {
    /// Opens `path` at `address` and starts the chip ([`Pca9685Output::start`]); a chip that
    /// does not answer is [`PwmError::NoChip`].
    pub fn open(
        path: &Path,
        address: u16,
        config: PwmConfig,
        now_ns: u64,
    ) -> Result<Self, PwmError> {
        config.validate()?;
        let bus = LinuxI2c::open(path, address)?;
        Self::start(bus, config, now_ns).map_err(|e| match e {
            PwmError::Bus(source) => PwmError::NoChip {
                path: path.to_owned(),
                address,
                source,
            },
            other => other,
        })
    }
}

impl<B: I2cBus> Pca9685Output<B> {
    /// Checks `config`, then starts the chip at `now_ns` (the caller's monotonic clock): MODE1
    /// read (does a chip answer?), SLEEP with auto-increment, PRE_SCALE, MODE2 OUTDRV, neutral
    /// on every used channel, wake, at least 500 us, RESTART. Neutral goes in before the wake
    /// so that the restart cannot resume pulses a previous run left. Blocks for about 0.5 ms.
    pub fn start(mut bus: B, config: PwmConfig, now_ns: u64) -> Result<Self, PwmError> {
        let timing = config.validate()?;
        bus.read_byte(regs::MODE1)?;
        bus.write_byte(regs::MODE1, regs::MODE1_SLEEP | regs::MODE1_AI)?;
        bus.write_byte(regs::PRE_SCALE, timing.prescale)?;
        bus.write_byte(regs::MODE2, regs::MODE2_OUTDRV)?;
        let mut neutral = [0u16; MAX_MOTORS];
        for (i, m) in config.motors.iter().enumerate() {
            neutral[i] = regs::off_count(m.neutral_us, config.oscillator_hz, timing.prescale);
            bus.write_block(
                regs::channel_base(m.channel),
                &regs::channel_bytes(neutral[i]),
            )?;
        }
        bus.write_byte(regs::MODE1, regs::MODE1_AI)?;
        std::thread::sleep(Duration::from_micros(regs::WAKE_WAIT_US));
        bus.write_byte(regs::MODE1, regs::MODE1_RESTART | regs::MODE1_AI)?;
        // Finite and >= 0 (validated); saturates beyond u64's 584 years.
        let arming_ns = (config.arming_s * 1e9) as u64;
        let mut written = [None; MAX_MOTORS];
        written[..config.motors.len()]
            .iter_mut()
            .zip(neutral)
            .for_each(|(w, n)| *w = Some(n));
        let status = PwmStatus {
            counts: neutral,
            ..PwmStatus::default()
        };
        Ok(Self {
            bus,
            config,
            timing,
            neutral,
            written,
            armed_at_ns: now_ns.saturating_add(arming_ns),
            refreshed_ns: now_ns,
            status,
            shut_down: false,
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &PwmConfig {
        &self.config
    }

    /// The prescale and the frequency it gives.
    #[must_use]
    pub fn timing(&self) -> PwmTiming {
        self.timing
    }

    /// When arming ends (ns, the clock `start` was given).
    #[must_use]
    pub fn armed_at_ns(&self) -> u64 {
        self.armed_at_ns
    }

    /// The status now.
    #[must_use]
    pub fn status(&self) -> PwmStatus {
        self.status
    }

    /// The bus (to read an emulated chip in tests).
    #[must_use]
    pub fn bus(&self) -> &B {
        &self.bus
    }

    /// Puts the pulses for `throttles` (one per motor, [-1, 1]) out at `now_ns`, or neutral
    /// on every channel when `enabled` is false or arming is not over. Writes only channels
    /// whose count changed or whose last write failed, and all of them every [`REFRESH_NS`].
    /// A failed write is counted for its motor and retried at the next call. Allocates nothing.
    pub fn apply(&mut self, now_ns: u64, throttles: &[f64], enabled: bool) -> PwmStatus {
        if self.shut_down {
            return self.status;
        }
        let motors = self.config.motors.len();
        self.status.updates += 1;
        self.status.armed = now_ns >= self.armed_at_ns;
        let count_ok = throttles.len() == motors;
        if !count_ok {
            self.status.count_mismatches += 1;
        }
        let drive = enabled && self.status.armed && count_ok;
        if !drive {
            self.status.neutral_updates += 1;
        }
        let refresh = now_ns.saturating_sub(self.refreshed_ns) >= REFRESH_NS;
        if refresh {
            self.refreshed_ns = now_ns;
        }
        for i in 0..motors {
            let count = if drive {
                // `drive` implies one throttle per motor.
                self.count_for(i, throttles.get(i).copied().unwrap_or(0.0))
            } else {
                self.neutral[i]
            };
            self.status.counts[i] = count;
            if refresh || self.written[i] != Some(count) {
                self.write_channel(i, count);
            }
        }
        self.status
    }

    fn count_for(&mut self, motor: usize, throttle: f64) -> u16 {
        if throttle.is_nan() {
            self.status.nan_throttles += 1;
        }
        let pulse = self.config.motors[motor].pulse_us(throttle);
        regs::off_count(pulse, self.config.oscillator_hz, self.timing.prescale)
    }

    fn write_channel(&mut self, motor: usize, count: u16) -> bool {
        let channel = self.config.motors[motor].channel;
        let bit = 1u16 << motor;
        match self
            .bus
            .write_block(regs::channel_base(channel), &regs::channel_bytes(count))
        {
            Ok(()) => {
                self.written[motor] = Some(count);
                self.status.writes += 1;
                self.status.failing &= !bit;
                true
            }
            Err(error) => {
                self.written[motor] = None;
                self.status.write_errors += 1;
                self.status.motor_errors[motor] += 1;
                self.status.failing |= bit;
                self.status.last_error = Some(error);
                false
            }
        }
    }

    /// Neutral on every used channel (each tried up to [`SHUTDOWN_ATTEMPTS`] times), then no
    /// more writes. Idempotent; also run by `Drop`.
    pub fn shutdown(&mut self) -> PwmStatus {
        if self.shut_down {
            return self.status;
        }
        let mut confirmed = 0u16;
        for i in 0..self.config.motors.len() {
            self.status.counts[i] = self.neutral[i];
            if (0..SHUTDOWN_ATTEMPTS).any(|_| self.write_channel(i, self.neutral[i])) {
                confirmed |= 1 << i;
            }
        }
        self.status.shutdown_neutral = Some(confirmed);
        self.shut_down = true;
        self.status
    }
}

impl<B: I2cBus> Drop for Pca9685Output<B> {
    fn drop(&mut self) {
        self.shutdown();
    }
}

impl<B: I2cBus> ThrusterOutput for Pca9685Output<B> {
    type Status = PwmStatus;

    /// No board: nothing blocks thrust from this side.
    fn board_status(&mut self, _now_ns: u64) -> BoardStatus {
        BoardStatus::default()
    }

    /// Every tick writes (a PWM chip has no schedule of its own): `new_input` changes nothing.
    fn update(&mut self, now_ns: u64, command: &OutputCommand<'_>) -> PwmStatus {
        let enabled = command.enabled && command.state.drives();
        self.apply(now_ns, command.throttles, enabled)
    }

    fn shutdown(&mut self) -> PwmStatus {
        Pca9685Output::shutdown(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::Pca9685Model;
    use crate::motor::MotorPwm;
    use guppy_control::VehicleState;

    const S: u64 = 1_000_000_000;
    const OSC: f64 = 25e6;

    /// Motor 0 on channel 4, motor 1 on channel 9 reversed, motor 2 on channel 0.
    fn config() -> PwmConfig {
        let mut c = PwmConfig::default_for(3);
        c.motors[0].channel = 4;
        c.motors[1] = MotorPwm {
            reversed: true,
            ..MotorPwm::on_channel(9)
        };
        c.motors[2].channel = 0;
        c
    }

    fn started() -> (Pca9685Model, Pca9685Output<Pca9685Model>) {
        let chip = Pca9685Model::new();
        let out = Pca9685Output::start(chip.clone(), config(), 0).unwrap();
        (chip, out)
    }

    fn pulses(chip: &Pca9685Model, channels: &[u8]) -> Vec<f64> {
        channels
            .iter()
            .map(|c| chip.pulse_us(*c, OSC).unwrap())
            .collect()
    }

    fn command(throttles: &[f64], state: VehicleState) -> OutputCommand<'_> {
        OutputCommand {
            throttles,
            enabled: state.drives(),
            state,
            new_input: true,
        }
    }

    /// Pulse (us) of `counts` at prescale 121.
    fn us(counts: u16) -> f64 {
        regs::pulse_us(counts, OSC, 121)
    }

    #[test]
    fn start_sequence_leaves_the_chip_running_at_neutral() {
        let (chip, out) = started();
        assert_eq!(chip.register(regs::PRE_SCALE), 121);
        assert_eq!(chip.register(regs::MODE1), regs::MODE1_AI);
        assert_eq!(chip.register(regs::MODE2), regs::MODE2_OUTDRV);
        assert_eq!(chip.early_restarts(), 0);
        assert_eq!(chip.ignored_prescale_writes(), 0);
        // 1500 us is 307 counts: 1498.2 us on the wire.
        assert_eq!(pulses(&chip, &[4, 9, 0]), vec![us(307); 3]);
        // Channels the output does not use are left as the chip had them.
        assert!(chip.channel(1).full_off);
        assert_eq!(out.timing().prescale, 121);
        assert_eq!(out.armed_at_ns(), 2 * S);
    }

    #[test]
    fn arming_holds_neutral_then_pulses_follow() {
        let (chip, mut out) = started();
        let t = [1.0, 0.25, -1.0];
        let status = out.update(S, &command(&t, VehicleState::Teleop));
        assert!(!status.armed);
        assert_eq!(status.neutral_updates, 1);
        assert_eq!(pulses(&chip, &[4, 9, 0]), vec![us(307); 3]);
        let status = out.update(2 * S, &command(&t, VehicleState::Teleop));
        assert!(status.armed);
        // 1900 us: 389; reversed 0.25 is 1400 us: 286.9 -> 287; 1100 us: 225.
        assert_eq!(status.counts[..3], [389, 287, 225]);
        assert_eq!(pulses(&chip, &[4, 9, 0]), vec![us(389), us(287), us(225)]);
    }

    #[test]
    fn zero_thrust_is_neutral_in_the_same_tick() {
        let (chip, mut out) = started();
        let t = [0.5, -0.5, 0.1];
        out.update(3 * S, &command(&t, VehicleState::Nav));
        assert_ne!(pulses(&chip, &[4, 9, 0]), vec![us(307); 3]);
        for (k, state) in [
            VehicleState::Disabled,
            VehicleState::Fault,
            VehicleState::Startup,
        ]
        .into_iter()
        .enumerate()
        {
            out.update(3 * S + 1 + k as u64, &command(&t, state));
            assert_eq!(pulses(&chip, &[4, 9, 0]), vec![us(307); 3], "{state}");
            out.update(3 * S + 10 + k as u64, &command(&t, VehicleState::Nav));
        }
        // A watchdog or the e-stop: the supervisor's `enabled` false in a driving state.
        let watchdog = OutputCommand {
            enabled: false,
            ..command(&t, VehicleState::Holding)
        };
        out.update(4 * S, &watchdog);
        assert_eq!(pulses(&chip, &[4, 9, 0]), vec![us(307); 3]);
        // A wrong throttle count is neutral too, and counted.
        let status = out.update(4 * S + 1, &command(&[1.0], VehicleState::Nav));
        assert_eq!(status.count_mismatches, 1);
        assert_eq!(pulses(&chip, &[4, 9, 0]), vec![us(307); 3]);
    }

    #[test]
    fn an_i2c_error_is_counted_and_retried() {
        let (chip, mut out) = started();
        let t = [0.5, 0.0, 0.0];
        chip.fail_next(1, libc::EIO);
        let status = out.update(3 * S, &command(&t, VehicleState::Teleop));
        assert_eq!(status.write_errors, 1);
        assert_eq!(status.motor_errors[..3], [1, 0, 0]);
        assert_eq!(status.failing, 0b001);
        assert_eq!(status.last_error.map(|e| e.errno), Some(libc::EIO));
        assert_eq!(chip.pulse_us(4, OSC), Some(us(307)));
        // The next tick retries the same pulse; nothing else was rewritten.
        let writes = status.writes;
        let status = out.update(3 * S + 10_000_000, &command(&t, VehicleState::Teleop));
        assert_eq!(status.failing, 0);
        assert_eq!(status.writes, writes + 1);
        // 1700 us: 348.36 -> 348.
        assert_eq!(chip.pulse_us(4, OSC), Some(us(348)));
        // A chip gone for good: every motor counted each tick, never a panic.
        chip.set_absent(true);
        let t = [0.1, 0.2, 0.3];
        for k in 0..5 {
            out.update(4 * S + k, &command(&t, VehicleState::Teleop));
        }
        let status = out.status();
        assert_eq!(status.motor_errors[..3], [1 + 5, 5, 5]);
        assert_eq!(status.failing, 0b111);
        assert_eq!(status.last_error.map(|e| e.errno), Some(libc::ENXIO));
    }

    #[test]
    fn unchanged_channels_are_written_once_per_refresh() {
        let (chip, mut out) = started();
        let t = [0.3, 0.3, 0.3];
        out.update(3 * S, &command(&t, VehicleState::Teleop));
        let after_first = chip.transfers();
        out.update(3 * S + 1, &command(&t, VehicleState::Teleop));
        assert_eq!(chip.transfers(), after_first);
        out.update(3 * S + REFRESH_NS, &command(&t, VehicleState::Teleop));
        assert_eq!(chip.transfers(), after_first + 3);
    }

    #[test]
    fn shutdown_and_drop_write_neutral() {
        let (chip, mut out) = started();
        out.update(3 * S, &command(&[1.0, 1.0, 1.0], VehicleState::Teleop));
        let status = ThrusterOutput::shutdown(&mut out);
        assert_eq!(status.shutdown_neutral, Some(0b111));
        assert_eq!(pulses(&chip, &[4, 9, 0]), vec![us(307); 3]);
        // Nothing after shutdown.
        out.update(4 * S, &command(&[1.0, 1.0, 1.0], VehicleState::Teleop));
        assert_eq!(pulses(&chip, &[4, 9, 0]), vec![us(307); 3]);

        let (chip, mut out) = started();
        out.update(3 * S, &command(&[-1.0, 1.0, 0.5], VehicleState::Teleop));
        // Two failures on the first channel: its third attempt at shutdown gets through.
        chip.fail_next(2, libc::EIO);
        drop(out);
        assert_eq!(pulses(&chip, &[4, 9, 0]), vec![us(307); 3]);
    }

    #[test]
    fn a_panic_unwinds_to_neutral() {
        let chip = Pca9685Model::new();
        let handle = chip.clone();
        let result = std::panic::catch_unwind(move || {
            let mut out = Pca9685Output::start(chip, config(), 0).unwrap();
            out.update(3 * S, &command(&[1.0, 1.0, 1.0], VehicleState::Teleop));
            panic!("controller bug");
        });
        assert!(result.is_err());
        assert_eq!(pulses(&handle, &[4, 9, 0]), vec![us(307); 3]);
    }

    #[test]
    fn start_fails_cleanly_without_a_chip() {
        let chip = Pca9685Model::new();
        chip.set_absent(true);
        let error = Pca9685Output::start(chip, config(), 0).unwrap_err();
        assert!(
            matches!(error, PwmError::Bus(e) if e.errno == libc::ENXIO),
            "{error}"
        );
        let mut bad = config();
        bad.motors[2].channel = 4;
        let error = Pca9685Output::start(Pca9685Model::new(), bad, 0).unwrap_err();
        assert!(error.is_config_fault());
        assert!(matches!(
            error,
            PwmError::DuplicateChannel { channel: 4, .. }
        ));
    }

    #[test]
    fn nan_throttles_are_neutral() {
        let (chip, mut out) = started();
        let status = out.update(3 * S, &command(&[f64::NAN, 1.0, 0.0], VehicleState::Teleop));
        assert_eq!(status.nan_throttles, 1);
        assert_eq!(chip.pulse_us(4, OSC), Some(us(307)));
        // Reversed full forward: 1100 us.
        assert_eq!(chip.pulse_us(9, OSC), Some(us(225)));
    }
}
