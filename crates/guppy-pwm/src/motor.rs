//! Per motor its channel, direction and pulse limits, and the output's settings.

use guppy_control::MAX_MOTORS;
use guppy_control::thruster::{PWM_NEUTRAL_US, PWM_PER_THROTTLE_US, T200Curve};

use crate::error::PwmError;
use crate::regs;

/// The Basic ESC's shortest pulse (us), the default lower limit.
pub const DEFAULT_MIN_US: f64 = 1100.0;
/// The Basic ESC's longest pulse (us), the default upper limit.
pub const DEFAULT_MAX_US: f64 = 1900.0;
/// The ESC's stop pulse (us).
pub const DEFAULT_NEUTRAL_US: f64 = PWM_NEUTRAL_US;
/// The RC servo frequency ESCs expect (Hz).
pub const DEFAULT_FREQUENCY_HZ: f64 = 50.0;
/// How long the ESCs see neutral after start before any other pulse (s): the Basic ESC
/// initialises only after it has seen the stop pulse for a moment after power-up.
pub const DEFAULT_ARMING_S: f64 = 2.0;
/// The shortest pulse limit accepted (us).
pub const LIMIT_MIN_US: f64 = 500.0;
/// The longest pulse limit accepted (us).
pub const LIMIT_MAX_US: f64 = 2500.0;

/// One motor's PWM output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorPwm {
    /// The chip's channel, 0..=15.
    pub channel: u8,
    /// The pulse is mirrored about neutral (an ESC whose motor wires are swapped).
    pub reversed: bool,
    /// Shortest pulse (us).
    pub min_us: f64,
    /// Stop pulse (us).
    pub neutral_us: f64,
    /// Longest pulse (us).
    pub max_us: f64,
}

impl MotorPwm {
    /// A motor on `channel` with the Basic ESC's limits (1100, 1500, 1900 us), not reversed.
    #[must_use]
    pub fn on_channel(channel: u8) -> Self {
        Self {
            channel,
            reversed: false,
            min_us: DEFAULT_MIN_US,
            neutral_us: DEFAULT_NEUTRAL_US,
            max_us: DEFAULT_MAX_US,
        }
    }

    /// The pulse (us) for a throttle in [-1, 1]: the board protocol's neutral + 400 x throttle
    /// (negated when reversed), clamped to the limits. NaN is neutral; a throttle beyond
    /// [-1, 1] is clamped to it first.
    #[must_use]
    pub fn pulse_us(&self, throttle: f64) -> f64 {
        let throttle = if throttle.is_nan() {
            0.0
        } else {
            throttle.clamp(-1.0, 1.0)
        };
        let signed = if self.reversed { -throttle } else { throttle };
        (self.neutral_us + PWM_PER_THROTTLE_US * signed).clamp(self.min_us, self.max_us)
    }

    /// The pulse (us) for `thrust_n` (N) through the T200 curve (the tick's own thrust to
    /// throttle map): neutral for zero, outside the measured dead band otherwise.
    #[must_use]
    pub fn pulse_for_thrust(&self, curve: &T200Curve, thrust_n: f64) -> f64 {
        self.pulse_us(curve.throttle_from_thrust(thrust_n))
    }

    fn check(&self, motor: usize) -> Result<(), PwmError> {
        if usize::from(self.channel) >= regs::CHANNELS {
            return Err(PwmError::Channel {
                motor,
                channel: self.channel,
            });
        }
        let ordered = LIMIT_MIN_US <= self.min_us
            && self.min_us < self.neutral_us
            && self.neutral_us < self.max_us
            && self.max_us <= LIMIT_MAX_US;
        if !ordered {
            return Err(PwmError::PulseLimits {
                motor,
                min_us: self.min_us,
                neutral_us: self.neutral_us,
                max_us: self.max_us,
            });
        }
        Ok(())
    }
}

/// The PCA9685 output's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PwmConfig {
    /// Per motor, in the controller's motor order.
    pub motors: Vec<MotorPwm>,
    /// PWM frequency asked for (Hz); the chip runs at the nearest its prescale gives.
    pub frequency_hz: f64,
    /// The chip's oscillator (Hz): 25 MHz nominal internal (+-10 % chip to chip), or the
    /// external clock's.
    pub oscillator_hz: f64,
    /// Neutral on every channel for this long after start before any other pulse (s).
    pub arming_s: f64,
}

/// What [`PwmConfig::validate`] derived.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PwmTiming {
    /// The PRE_SCALE value.
    pub prescale: u8,
    /// The frequency it gives (Hz).
    pub frequency_hz: f64,
    /// One count (us).
    pub count_us: f64,
}

impl PwmConfig {
    /// `motors` motors, motor i on channel i, 1100-1900 us, 50 Hz, 25 MHz, 2 s arming.
    #[must_use]
    pub fn default_for(motors: usize) -> Self {
        Self {
            motors: (0..motors)
                .map(|i| MotorPwm::on_channel(u8::try_from(i).unwrap_or(u8::MAX)))
                .collect(),
            frequency_hz: DEFAULT_FREQUENCY_HZ,
            oscillator_hz: regs::INTERNAL_OSC_HZ,
            arming_s: DEFAULT_ARMING_S,
        }
    }

    /// Checks the settings in order (motor count, oscillator, frequency, arming time, then per
    /// motor: channel, limits, a channel used twice, the longest pulse within the period) and
    /// returns the prescale and the frequency it gives.
    pub fn validate(&self) -> Result<PwmTiming, PwmError> {
        let motors = self.motors.len();
        if motors == 0 || motors > regs::CHANNELS.min(MAX_MOTORS) {
            return Err(PwmError::MotorCount { motors });
        }
        let prescale = regs::prescale(self.oscillator_hz, self.frequency_hz)?;
        if !(self.arming_s.is_finite() && self.arming_s >= 0.0) {
            return Err(PwmError::Arming {
                seconds: self.arming_s,
            });
        }
        let frequency_hz = regs::frequency_hz(self.oscillator_hz, prescale);
        let period_us = 1e6 / frequency_hz;
        let mut users = [None; regs::CHANNELS];
        for (motor, m) in self.motors.iter().enumerate() {
            m.check(motor)?;
            if let Some(first) = users[usize::from(m.channel)] {
                return Err(PwmError::DuplicateChannel {
                    channel: m.channel,
                    first,
                    second: motor,
                });
            }
            users[usize::from(m.channel)] = Some(motor);
            if m.max_us >= period_us {
                return Err(PwmError::PeriodTooShort {
                    motor,
                    max_us: m.max_us,
                    period_us,
                });
            }
        }
        Ok(PwmTiming {
            prescale,
            frequency_hz,
            count_us: regs::pulse_us(1, self.oscillator_hz, prescale),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn throttle_to_pulse_within_limits() {
        let m = MotorPwm::on_channel(3);
        assert_eq!(m.pulse_us(0.0), 1500.0);
        assert_eq!(m.pulse_us(1.0), 1900.0);
        assert_eq!(m.pulse_us(-1.0), 1100.0);
        assert_eq!(m.pulse_us(0.25), 1600.0);
        assert_eq!(m.pulse_us(7.0), 1900.0);
        assert_eq!(m.pulse_us(f64::NAN), 1500.0);
        // Narrower limits clamp; the curve's pulses are not rescaled.
        let narrow = MotorPwm {
            min_us: 1300.0,
            max_us: 1700.0,
            ..m
        };
        assert_eq!(narrow.pulse_us(0.25), 1600.0);
        assert_eq!(narrow.pulse_us(1.0), 1700.0);
        assert_eq!(narrow.pulse_us(-1.0), 1300.0);
    }

    #[test]
    fn reversed_motors_mirror_about_neutral() {
        let m = MotorPwm {
            reversed: true,
            ..MotorPwm::on_channel(0)
        };
        assert_eq!(m.pulse_us(0.25), 1400.0);
        assert_eq!(m.pulse_us(-1.0), 1900.0);
        assert_eq!(m.pulse_us(0.0), 1500.0);
    }

    #[test]
    fn thrust_follows_the_measured_curve() {
        let curve = T200Curve::at_voltage(16.0).unwrap();
        let m = MotorPwm::on_channel(0);
        let (low, high) = curve.dead_band_us();
        assert!(low < 1500.0 && high > 1500.0, "{low} {high}");
        // Any thrust, however small, leaves the dead band; zero is neutral.
        assert_eq!(m.pulse_for_thrust(&curve, 0.0), 1500.0);
        assert!(m.pulse_for_thrust(&curve, 0.01) > high);
        assert!(m.pulse_for_thrust(&curve, -0.01) < low);
        // Forward is stronger: 20 N needs a shorter step from neutral forward than in reverse.
        let forward = m.pulse_for_thrust(&curve, 20.0) - 1500.0;
        let reverse = 1500.0 - m.pulse_for_thrust(&curve, -20.0);
        assert!(forward < reverse, "{forward} {reverse}");
        // Beyond reach: the limits.
        assert_eq!(m.pulse_for_thrust(&curve, 1e6), 1900.0);
        assert_eq!(m.pulse_for_thrust(&curve, -1e6), 1100.0);
    }

    #[test]
    fn settings_are_checked() {
        let good = PwmConfig::default_for(8);
        let timing = good.validate().unwrap();
        assert_eq!(timing.prescale, 121);
        assert!((timing.count_us - 4.88).abs() < 1e-9);
        let with = |f: &dyn Fn(&mut PwmConfig)| {
            let mut c = good.clone();
            f(&mut c);
            c.validate().unwrap_err()
        };
        let e = with(&|c| c.motors[5].channel = 16);
        assert!(
            matches!(
                e,
                PwmError::Channel {
                    motor: 5,
                    channel: 16
                }
            ),
            "{e}"
        );
        let e = with(&|c| c.motors[6].channel = 2);
        assert!(
            matches!(
                e,
                PwmError::DuplicateChannel {
                    channel: 2,
                    first: 2,
                    second: 6
                }
            ),
            "{e}"
        );
        let e = with(&|c| c.motors[1].min_us = 400.0);
        assert!(matches!(e, PwmError::PulseLimits { motor: 1, .. }), "{e}");
        let e = with(&|c| c.motors[1].max_us = 2600.0);
        assert!(matches!(e, PwmError::PulseLimits { motor: 1, .. }), "{e}");
        let e = with(&|c| c.motors[0].neutral_us = 1000.0);
        assert!(matches!(e, PwmError::PulseLimits { motor: 0, .. }), "{e}");
        let e = with(&|c| c.motors[0].max_us = f64::NAN);
        assert!(matches!(e, PwmError::PulseLimits { motor: 0, .. }), "{e}");
        // 400 Hz is a 2500 us period: 1900 fits; at 500 Hz (2000 us) 2100 does not.
        let mut fast = good.clone();
        fast.frequency_hz = 400.0;
        fast.validate().unwrap();
        fast.frequency_hz = 500.0;
        fast.motors[3].max_us = 2100.0;
        assert!(matches!(
            fast.validate().unwrap_err(),
            PwmError::PeriodTooShort { motor: 3, .. }
        ));
        let e = with(&|c| c.frequency_hz = 2000.0);
        assert!(matches!(e, PwmError::Frequency { .. }), "{e}");
        let e = with(&|c| c.arming_s = -1.0);
        assert!(matches!(e, PwmError::Arming { .. }), "{e}");
        assert!(matches!(
            PwmConfig::default_for(17).validate().unwrap_err(),
            PwmError::MotorCount { motors: 17 }
        ));
        assert!(matches!(
            PwmConfig::default_for(0).validate().unwrap_err(),
            PwmError::MotorCount { motors: 0 }
        ));
    }
}
