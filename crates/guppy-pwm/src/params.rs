//! The PCA9685 output's settings as a parameter table ([`PWM`]), in the same
//! `ros__parameters` block as the controller's and the node's: which output drives the
//! thrusters, the bus and address, the frequency and oscillator, the channel map, the reversed
//! motors, the pulse limits and the arming time. The table knows no file format (guppy-config's
//! `read_field` reads a parameter map through it); [`PwmParams::config`] turns the values into
//! a checked [`PwmConfig`].

use guppy_control::params::ParamError;
use guppy_control::params::spec::{Length, Limits, Rule, Value};

use crate::error::PwmError;
use crate::motor::{self, MotorPwm, PwmConfig};
use crate::regs;

/// Which output drives the thrusters (`thruster_output`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OutputKind {
    /// Guppy's thruster board over CAN (`can`, the default).
    #[default]
    Can,
    /// ESCs on a PCA9685 over I2C (`pca9685`).
    Pca9685,
    /// Nothing (`none`): the topics only.
    None,
}

/// `thruster_output`'s choices, in [`OutputKind`] order.
pub const OUTPUT_NAMES: &[&str] = &["can", "pca9685", "none"];

impl OutputKind {
    /// The parameter's value.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Can => "can",
            Self::Pca9685 => "pca9685",
            Self::None => "none",
        }
    }

    /// From the parameter's value (any case).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        match name.trim().to_ascii_lowercase().as_str() {
            "can" => Some(Self::Can),
            "pca9685" => Some(Self::Pca9685),
            "none" => Some(Self::None),
            _ => None,
        }
    }
}

/// Default `pwm_i2c_device`.
pub const DEFAULT_I2C_DEVICE: &str = "/dev/i2c-1";
/// Default `pwm_address` (0x40).
pub const DEFAULT_ADDRESS: i64 = 0x40;
/// The highest `pwm_frequency_hz` (Hz): what ESCs accept.
pub const MAX_FREQUENCY_HZ: f64 = 400.0;
/// The longest `pwm_arming_s` (s).
pub const MAX_ARMING_S: f64 = 60.0;

/// The PWM settings as the params file holds them.
#[derive(Clone, Debug, PartialEq)]
pub struct PwmParams {
    /// Which output drives the thrusters.
    pub output: OutputKind,
    /// The I2C device.
    pub i2c_device: String,
    /// The chip's 7-bit address.
    pub address: u16,
    /// PWM frequency (Hz).
    pub frequency_hz: f64,
    /// The chip's oscillator (Hz).
    pub oscillator_hz: f64,
    /// Channel per motor; empty (not set): motor i on channel i.
    pub channels: Vec<f64>,
    /// Motors whose pulse is mirrored about neutral.
    pub reversed: Vec<usize>,
    /// Shortest pulse (us), every motor.
    pub min_us: f64,
    /// Stop pulse (us), every motor.
    pub neutral_us: f64,
    /// Longest pulse (us), every motor.
    pub max_us: f64,
    /// Neutral after start before any other pulse (s).
    pub arming_s: f64,
}

impl Default for PwmParams {
    fn default() -> Self {
        let mut params = Self {
            output: OutputKind::Can,
            i2c_device: String::new(),
            address: 0,
            frequency_hz: 0.0,
            oscillator_hz: 0.0,
            channels: Vec::new(),
            reversed: Vec::new(),
            min_us: 0.0,
            neutral_us: 0.0,
            max_us: 0.0,
            arming_s: 0.0,
        };
        for spec in PWM {
            spec.reset(&mut params);
        }
        params
    }
}

fn set_output(params: &mut PwmParams, name: &str) -> bool {
    OutputKind::from_name(name)
        .map(|kind| params.output = kind)
        .is_some()
}

/// `pwm_channels`: whole numbers, each channel once.
fn channels_rule(params: &PwmParams) -> Result<(), ParamError> {
    for (motor, &channel) in params.channels.iter().enumerate() {
        if channel.fract() != 0.0 {
            return Err(channel_error(
                motor,
                channel,
                "a channel is a whole number 0 to 15",
            ));
        }
        if let Some(first) = params.channels[..motor].iter().position(|&c| c == channel) {
            return Err(channel_error(
                motor,
                channel,
                &format!("each channel drives one motor (motor {first} is on it too)"),
            ));
        }
    }
    Ok(())
}

fn channel_error(motor: usize, channel: f64, rule: &str) -> ParamError {
    ParamError::Invalid {
        name: names::PWM_CHANNELS,
        value: format!("{channel} (motor {motor})"),
        rule: rule.to_owned(),
    }
}

/// `pwm_min_us < pwm_neutral_us < pwm_max_us`.
fn order_rule(params: &PwmParams) -> Result<(), ParamError> {
    if params.min_us < params.neutral_us && params.neutral_us < params.max_us {
        return Ok(());
    }
    Err(ParamError::Invalid {
        name: names::PWM_NEUTRAL_US,
        value: params.neutral_us.to_string(),
        rule: format!(
            "must lie strictly between pwm_min_us = {} and pwm_max_us = {}",
            params.min_us, params.max_us
        ),
    })
}

/// The frequency within the prescale's reach and its period longer than `pwm_max_us`.
fn frequency_rule(params: &PwmParams) -> Result<(), ParamError> {
    let invalid = |rule: String| ParamError::Invalid {
        name: names::PWM_FREQUENCY_HZ,
        value: params.frequency_hz.to_string(),
        rule,
    };
    let prescale = regs::prescale(params.oscillator_hz, params.frequency_hz)
        .map_err(|e| invalid(e.to_string()))?;
    let period_us = 1e6 / regs::frequency_hz(params.oscillator_hz, prescale);
    if params.max_us >= period_us {
        return Err(invalid(format!(
            "its period {period_us:.1} us (prescale {prescale}) must be longer than \
             pwm_max_us = {} us",
            params.max_us
        )));
    }
    Ok(())
}

const PULSE: Limits = Limits::between(motor::LIMIT_MIN_US, motor::LIMIT_MAX_US);
const PULSE_WHY: &str = "an RC pulse width in microseconds (ESCs use about 1000 to 2000 us)";

guppy_control::parameter_table! {
    /// The PCA9685 output's parameters, declared once.
    pub const PWM: [Spec<PwmParams>];

    THRUSTER_OUTPUT = "thruster_output" {
        description: "What drives the thrusters: can (Guppy's thruster board), pca9685 (ESCs on a PCA9685 over I2C) or none",
        unit: "",
        runtime: false,
        why: "the thruster output's name",
        value: Value::Choice {
            get: |p| p.output.name(),
            set: set_output,
            default: "can",
            choices: OUTPUT_NAMES,
            by_index: false,
        },
        rule: None,
    },
    PWM_I2C_DEVICE = "pwm_i2c_device" {
        description: "The Linux I2C device the PCA9685 is on (i2c-dev)",
        unit: "",
        runtime: false,
        why: "a device path such as /dev/i2c-1",
        value: Value::Text {
            get: |p| p.i2c_device.clone(),
            set: |p, v| p.i2c_device = v,
            default: DEFAULT_I2C_DEVICE,
        },
        rule: None,
    },
    PWM_ADDRESS = "pwm_address" {
        description: "The PCA9685's 7-bit I2C address (64 = 0x40, the default; pins A0-A5 add 0 to 63)",
        unit: "",
        runtime: false,
        why: "a 7-bit I2C device address",
        value: Value::Integer {
            get: |p| i64::from(p.address),
            set: |p, v| p.address = u16::try_from(v).unwrap_or(0),
            default: DEFAULT_ADDRESS,
            min: 0x03,
            max: 0x77,
        },
        rule: None,
    },
    PWM_OSCILLATOR_HZ = "pwm_oscillator_hz" {
        description: "The PCA9685's oscillator: 25 MHz internal (chips differ by several percent: calibrate) or the external clock's",
        unit: "Hz",
        runtime: false,
        why: "the chip runs from at most 50 MHz",
        value: Value::Real {
            get: |p| p.oscillator_hz,
            set: |p, v| p.oscillator_hz = v,
            default: regs::INTERNAL_OSC_HZ,
            limits: Limits::positive_up_to(regs::OSC_MAX_HZ),
        },
        rule: None,
    },
    PWM_CHANNELS = "pwm_channels" {
        description: "The PCA9685 channel of each motor, in motor order (one per motor); not set: motor i on channel i",
        unit: "",
        runtime: false,
        why: "the chip has channels 0 to 15",
        value: Value::Reals {
            get: |p| Some(p.channels.clone()),
            set: |p, v| p.channels = v.to_vec(),
            length: Length::PerMotor(1, "one channel per motor"),
            default: Some(&[]),
            limits: Limits::between(0.0, 15.0),
        },
        rule: Some(Rule {
            text: "whole numbers, each channel once",
            check: channels_rule,
        }),
    },
    PWM_REVERSED = "pwm_reversed" {
        description: "Motors whose pulse is mirrored about neutral (an ESC with its motor wires swapped)",
        unit: "",
        runtime: false,
        why: "motor indices",
        value: Value::MotorIndices {
            get: |p| p.reversed.clone(),
            set: |p, v| p.reversed = v,
        },
        rule: None,
    },
    PWM_MIN_US = "pwm_min_us" {
        description: "Shortest ESC pulse, every motor (full reverse)",
        unit: "us",
        runtime: false,
        why: PULSE_WHY,
        value: Value::Real {
            get: |p| p.min_us,
            set: |p, v| p.min_us = v,
            default: motor::DEFAULT_MIN_US,
            limits: PULSE,
        },
        rule: None,
    },
    PWM_NEUTRAL_US = "pwm_neutral_us" {
        description: "The ESC's stop pulse, every motor; a throttle t is neutral + 400 t us",
        unit: "us",
        runtime: false,
        why: PULSE_WHY,
        value: Value::Real {
            get: |p| p.neutral_us,
            set: |p, v| p.neutral_us = v,
            default: motor::DEFAULT_NEUTRAL_US,
            limits: PULSE,
        },
        rule: Some(Rule {
            text: "pwm_min_us < pwm_neutral_us < pwm_max_us",
            check: order_rule,
        }),
    },
    PWM_MAX_US = "pwm_max_us" {
        description: "Longest ESC pulse, every motor (full forward)",
        unit: "us",
        runtime: false,
        why: PULSE_WHY,
        value: Value::Real {
            get: |p| p.max_us,
            set: |p, v| p.max_us = v,
            default: motor::DEFAULT_MAX_US,
            limits: PULSE,
        },
        rule: None,
    },
    PWM_FREQUENCY_HZ = "pwm_frequency_hz" {
        description: "PWM frequency asked of the PCA9685 (the chip runs at the nearest its prescale gives)",
        unit: "Hz",
        runtime: false,
        why: "ESCs take 50 Hz RC pulses, some up to 400 Hz",
        value: Value::Real {
            get: |p| p.frequency_hz,
            set: |p, v| p.frequency_hz = v,
            default: motor::DEFAULT_FREQUENCY_HZ,
            limits: Limits::positive_up_to(MAX_FREQUENCY_HZ),
        },
        rule: Some(Rule {
            text: "within the prescale's reach (3 to 255) from pwm_oscillator_hz, its period longer than pwm_max_us",
            check: frequency_rule,
        }),
    },
    PWM_ARMING_S = "pwm_arming_s" {
        description: "Neutral on every channel for this long after start before any other pulse (the ESCs arm on it)",
        unit: "s",
        runtime: false,
        why: "a number of seconds; the Basic ESC wants about 2 s",
        value: Value::Real {
            get: |p| p.arming_s,
            set: |p, v| p.arming_s = v,
            default: motor::DEFAULT_ARMING_S,
            limits: Limits::between(0.0, MAX_ARMING_S),
        },
        rule: None,
    },
}

impl PwmParams {
    /// Checks every parameter in table order (limits, then each further rule).
    pub fn validate(&self) -> Result<(), ParamError> {
        PWM.iter().try_for_each(|spec| spec.check(self))
    }

    /// The output's settings for `motors` motors, checked ([`PwmConfig::validate`]).
    pub fn config(&self, motors: usize) -> Result<PwmConfig, PwmError> {
        if motors == 0 || motors > regs::CHANNELS {
            return Err(PwmError::MotorCount { motors });
        }
        let channel = |i: usize| -> u8 {
            match self.channels.get(i) {
                // Whole and within 0..=15 once validated; anything else is refused below.
                Some(&c) if (0.0..=15.0).contains(&c) && c.fract() == 0.0 => c as u8,
                Some(_) => u8::MAX,
                None => u8::try_from(i).unwrap_or(u8::MAX),
            }
        };
        let config = PwmConfig {
            motors: (0..motors)
                .map(|i| MotorPwm {
                    channel: channel(i),
                    reversed: self.reversed.contains(&i),
                    min_us: self.min_us,
                    neutral_us: self.neutral_us,
                    max_us: self.max_us,
                })
                .collect(),
            frequency_hz: self.frequency_hz,
            oscillator_hz: self.oscillator_hz,
            arming_s: self.arming_s,
        };
        config.validate()?;
        Ok(config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_basic_esc_at_50_hz() {
        let p = PwmParams::default();
        p.validate().unwrap();
        assert_eq!(p.output, OutputKind::Can);
        assert_eq!(p.address, 0x40);
        assert_eq!(p.i2c_device, DEFAULT_I2C_DEVICE);
        let c = p.config(8).unwrap();
        assert_eq!(c.motors[5], MotorPwm::on_channel(5));
        assert_eq!(c.frequency_hz, 50.0);
        assert_eq!(names::PWM_CHANNELS, "pwm_channels");
    }

    #[test]
    fn the_rules_name_the_parameter() {
        let with = |f: &dyn Fn(&mut PwmParams)| {
            let mut p = PwmParams::default();
            f(&mut p);
            p.validate().unwrap_err().to_string()
        };
        let e = with(&|p| p.channels = vec![0.0, 1.0, 1.0]);
        assert!(e.contains("pwm_channels") && e.contains("motor 1"), "{e}");
        let e = with(&|p| p.channels = vec![16.0]);
        assert!(
            e.contains("pwm_channels") && e.contains("out of range"),
            "{e}"
        );
        let e = with(&|p| p.channels = vec![1.5]);
        assert!(e.contains("whole number"), "{e}");
        let e = with(&|p| p.min_us = 400.0);
        assert!(e.contains("pwm_min_us"), "{e}");
        let e = with(&|p| p.neutral_us = 2000.0);
        assert!(
            e.contains("pwm_neutral_us") && e.contains("strictly between"),
            "{e}"
        );
        let e = with(&|p| p.frequency_hz = 450.0);
        assert!(e.contains("pwm_frequency_hz"), "{e}");
        // 400 Hz is prescale 14, 406.9 Hz, a 2457.6 us period: 2500 us does not fit.
        let e = with(&|p| {
            p.frequency_hz = 400.0;
            p.max_us = 2500.0;
        });
        assert!(
            e.contains("pwm_frequency_hz") && e.contains("pwm_max_us"),
            "{e}"
        );
        let e = with(&|p| p.oscillator_hz = 80e6);
        assert!(e.contains("pwm_oscillator_hz"), "{e}");
        let e = with(&|p| p.arming_s = -1.0);
        assert!(e.contains("pwm_arming_s"), "{e}");
    }

    #[test]
    fn channels_and_reversed_motors_map() {
        let p = PwmParams {
            channels: vec![15.0, 0.0, 7.0],
            reversed: vec![1],
            ..PwmParams::default()
        };
        p.validate().unwrap();
        let c = p.config(3).unwrap();
        assert_eq!(
            c.motors
                .iter()
                .map(|m| (m.channel, m.reversed))
                .collect::<Vec<_>>(),
            vec![(15, false), (0, true), (7, false)]
        );
        // More motors than channels given: the config refuses what validate could not see.
        assert!(matches!(
            p.config(20).unwrap_err(),
            PwmError::MotorCount { motors: 20 }
        ));
    }
}
