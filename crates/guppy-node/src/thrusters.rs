//! The node's thruster output, chosen at start from `thruster_output`: Guppy's board over CAN
//! (`can`), Basic ESCs on a PCA9685 over Linux I2C (`pca9685`), or nothing but the topics
//! (`none`, or `--no-can` whatever the parameter says). Each is one backend behind the tick's
//! [`ThrusterOutput`]; this module only opens the one asked for and tags its status, so the
//! diagnostics and the exit line know which it was.

use std::path::Path;

use guppy_can::{CanBus, CanStatus, MonoTime, SocketCanBus, T200Interface};
use guppy_control::supervisor::BoardStatus;
use guppy_control::tick::{OutputCommand, ThrusterOutput};
use guppy_pwm::params::OutputKind;
use guppy_pwm::{I2cBus, LinuxI2c, MotorPwm, Pca9685Output, PwmStatus, regs};

use crate::clock::mono_ns;
use crate::config::NodeConfig;
use crate::error::NodeError;
use crate::shared::LoopOutputs;

/// What the thruster output reported after the last tick.
// Copied by value every tick through the outputs cell: boxing the larger variant would
// allocate on the control thread.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OutputStatus {
    /// The CAN interface's counters and the board's disable reasons.
    Can(CanStatus),
    /// The PCA9685's counts, arming and I2C errors.
    Pwm(PwmStatus),
}

impl OutputStatus {
    /// The CAN status, if this is the CAN output.
    #[must_use]
    pub fn can(&self) -> Option<&CanStatus> {
        match self {
            Self::Can(can) => Some(can),
            Self::Pwm(_) => None,
        }
    }

    /// The PCA9685 status, if this is the PWM output.
    #[must_use]
    pub fn pwm(&self) -> Option<&PwmStatus> {
        match self {
            Self::Pwm(pwm) => Some(pwm),
            Self::Can(_) => None,
        }
    }
}

/// Which thruster output `guppy node` was asked for on its command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum OutputChoice {
    /// None, whatever `thruster_output` says (`--no-can`): the topics only.
    None,
    /// The one `thruster_output` names; for `can`, the board on this SocketCAN interface
    /// (`--can`, or `can_interface`).
    Configured {
        /// The SocketCAN interface, used when `thruster_output` is `can`.
        can_interface: String,
    },
}

impl OutputChoice {
    /// The choice `guppy node`'s flags make: `--no-can` is no output whatever the params say;
    /// `--can IFACE` names the board's interface and is refused unless `thruster_output` is
    /// `can` (the interface would be ignored silently otherwise).
    pub fn from_flags(
        no_can: bool,
        can: Option<&str>,
        config: &NodeConfig,
    ) -> Result<Self, NodeError> {
        if no_can {
            return Ok(Self::None);
        }
        let kind = config.pwm.output;
        if let Some(iface) = can.filter(|_| kind != OutputKind::Can) {
            return Err(NodeError::Parameter {
                name: "--can".to_owned(),
                value: iface.to_owned(),
                rule: format!(
                    "it names the CAN board's interface, and the params say thruster_output: {}",
                    kind.name()
                ),
            });
        }
        Ok(Self::Configured {
            can_interface: can.unwrap_or(&config.node.can_interface).to_owned(),
        })
    }
}

/// The output the control thread drives: on the vehicle over SocketCAN and Linux i2c-dev
/// (the defaults); tests put other buses under the same output.
// One value for the whole run, owned by the control thread: its size does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum NodeThrusters<C: CanBus = SocketCanBus, I: I2cBus = LinuxI2c> {
    /// The topics only.
    None,
    /// Guppy's thruster board over CAN.
    Can(T200Interface<C>),
    /// ESCs on a PCA9685 over I2C.
    Pwm(Pca9685Output<I>),
}

impl NodeThrusters {
    /// Opens the output `choice` and `config` ask for for `motors` motors. First thing at
    /// start-up: a missing interface or bus, or a chip that does not answer, is an error
    /// (a configuration fault) before anything joins the graph.
    pub fn open(
        choice: &OutputChoice,
        config: &NodeConfig,
        motors: usize,
    ) -> Result<Self, NodeError> {
        let OutputChoice::Configured { can_interface } = choice else {
            return Ok(Self::None);
        };
        match config.pwm.output {
            OutputKind::None => Ok(Self::None),
            OutputKind::Can => open_can(can_interface, config, motors),
            OutputKind::Pca9685 => open_pwm(config),
        }
    }
}

fn open_can(iface: &str, config: &NodeConfig, motors: usize) -> Result<NodeThrusters, NodeError> {
    let t200 = crate::node::can_config(&config.node, motors)?;
    let interface =
        T200Interface::open(iface, t200, MonoTime::from_ns(mono_ns())).map_err(|e| {
            NodeError::Can {
                iface: iface.to_owned(),
                message: e.to_string(),
            }
        })?;
    tracing::info!(
        "CAN {iface}: {motors} motors, {} Hz, bus load {}",
        config.node.can_tx_hz,
        interface.bus_load()
    );
    Ok(NodeThrusters::Can(interface))
}

fn open_pwm(config: &NodeConfig) -> Result<NodeThrusters, NodeError> {
    let pwm = &config.pwm;
    let output = Pca9685Output::open(
        Path::new(&pwm.i2c_device),
        pwm.address,
        config.pwm_config.clone(),
        mono_ns(),
    )
    .map_err(NodeError::Pwm)?;
    tracing::info!(
        "PCA9685 on {} at {:#04x}: {} motors, {:.3} Hz, ESC arming {} s",
        pwm.i2c_device,
        pwm.address,
        config.pwm_config.motors.len(),
        output.timing().frequency_hz,
        pwm.arming_s
    );
    Ok(NodeThrusters::Pwm(output))
}

impl<C: CanBus, I: I2cBus> ThrusterOutput for NodeThrusters<C, I> {
    type Status = Option<OutputStatus>;

    fn board_status(&mut self, now_ns: u64) -> BoardStatus {
        match self {
            Self::None => BoardStatus::default(),
            Self::Can(can) => ThrusterOutput::board_status(can, now_ns),
            Self::Pwm(pwm) => ThrusterOutput::board_status(pwm, now_ns),
        }
    }

    fn update(&mut self, now_ns: u64, command: &OutputCommand<'_>) -> Option<OutputStatus> {
        match self {
            Self::None => None,
            Self::Can(can) => Some(OutputStatus::Can(ThrusterOutput::update(
                can, now_ns, command,
            ))),
            Self::Pwm(pwm) => Some(OutputStatus::Pwm(ThrusterOutput::update(
                pwm, now_ns, command,
            ))),
        }
    }

    fn shutdown(&mut self) -> Option<OutputStatus> {
        match self {
            Self::None => None,
            Self::Can(can) => Some(OutputStatus::Can(ThrusterOutput::shutdown(can))),
            Self::Pwm(pwm) => Some(OutputStatus::Pwm(ThrusterOutput::shutdown(pwm))),
        }
    }
}

/// The pulse-width topic's values (`<node>/thruster_pulses`, us, motor order): with the
/// PCA9685 output, the pulse each channel is putting out (its OFF count, so neutral while
/// the ESCs arm, quantised to the chip's counts); with any other output, the pulse the PWM
/// settings (`pwm_reversed`, `pwm_min_us` / `pwm_neutral_us` / `pwm_max_us`) give the
/// tick's throttle, for a team's own board to put out: 1500 + 400 x throttle us by default.
/// Neutral whenever thrust is off.
#[derive(Clone, Debug, PartialEq)]
pub struct PulseWidths {
    motors: Vec<MotorPwm>,
    /// The PCA9685's oscillator (Hz) and prescale, when it is the output.
    chip: Option<(f64, u8)>,
}

impl PulseWidths {
    /// From the node's PWM settings.
    #[must_use]
    pub fn new(config: &NodeConfig) -> Self {
        let pwm = &config.pwm_config;
        let chip = match (config.pwm.output, pwm.validate()) {
            (OutputKind::Pca9685, Ok(timing)) => Some((pwm.oscillator_hz, timing.prescale)),
            _ => None,
        };
        Self {
            motors: pwm.motors.clone(),
            chip,
        }
    }

    /// The pulses (us, rounded) of the tick whose outputs are `out`.
    #[must_use]
    pub fn of(&self, out: &LoopOutputs) -> Vec<u16> {
        let chip_counts = match (self.chip, &out.output) {
            (Some(chip), Some(OutputStatus::Pwm(status))) => Some((chip, &status.counts)),
            _ => None,
        };
        self.motors
            .iter()
            .enumerate()
            .map(|(i, motor)| match chip_counts {
                Some(((osc, prescale), counts)) => regs::pulse_us(counts[i], osc, prescale),
                None => motor.pulse_us(out.throttle[i]),
            })
            .map(round_us)
            .collect()
    }

    /// Every motor's neutral pulse (us, rounded).
    #[must_use]
    pub fn neutral(&self) -> Vec<u16> {
        self.motors.iter().map(|m| round_us(m.neutral_us)).collect()
    }
}

/// A pulse (us, within 500..=2500 once validated) as the topic's integer.
fn round_us(pulse_us: f64) -> u16 {
    pulse_us.round().clamp(0.0, f64::from(u16::MAX)) as u16
}

/// What the node's final log line says of the outputs, from the control thread's last
/// outputs: the topics are zeroed by the control thread itself; on CAN only what the
/// shutdown's zeros confirmed, on the PCA9685 which motors' neutral the chip took. `false`
/// when a motor's stop was not confirmed.
#[must_use]
pub fn outputs_at_stop(last: &LoopOutputs) -> (bool, String) {
    match &last.output {
        None => (
            true,
            "topic outputs at zero (no thruster output)".to_owned(),
        ),
        Some(OutputStatus::Can(can)) => can_at_stop(can),
        Some(OutputStatus::Pwm(pwm)) => pwm_at_stop(pwm, last.motor_count),
    }
}

fn can_at_stop(can: &CanStatus) -> (bool, String) {
    match can.counters.shutdown_zeros {
        None => (
            false,
            "topic outputs at zero; CAN zeros not sent".to_owned(),
        ),
        Some(zeros) if zeros.all_confirmed() => (
            true,
            format!(
                "topic outputs at zero; CAN {zeros} ({:.0} ms)",
                zeros.elapsed.as_secs_f64() * 1e3
            ),
        ),
        Some(zeros) => (
            false,
            format!(
                "topic outputs at zero; CAN {zeros} (gave up after {:.0} ms; the board zeroes a \
                 motor 500 ms after its last frame)",
                zeros.elapsed.as_secs_f64() * 1e3
            ),
        ),
    }
}

fn pwm_at_stop(pwm: &PwmStatus, motors: usize) -> (bool, String) {
    let Some(took) = pwm.shutdown_neutral else {
        return (
            false,
            "topic outputs at zero; PCA9685 neutral not written".to_owned(),
        );
    };
    let missing: Vec<String> = (0..motors.min(16))
        .filter(|&m| took & (1 << m) == 0)
        .map(|m| format!("m{m}"))
        .collect();
    if missing.is_empty() {
        return (
            true,
            format!("topic outputs at zero; PCA9685 neutral on all {motors} motors"),
        );
    }
    (
        false,
        format!(
            "topic outputs at zero; PCA9685 neutral NOT taken by {} (the chip keeps their last \
             pulse until power-off)",
            missing.join(", ")
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_can::{MotorSet, ZeroReport};
    use guppy_control::VehicleState;
    use std::time::Duration;

    fn last(output: Option<OutputStatus>) -> LoopOutputs {
        let mut last = LoopOutputs::initial(8, VehicleState::Disabled, 1_000_000);
        last.output = output;
        last
    }

    /// The final line says what the shutdown's zeros confirmed, never "every output at zero"
    /// on its own word.
    #[test]
    fn the_final_line_says_what_the_can_board_confirmed() {
        assert_eq!(
            outputs_at_stop(&last(None)),
            (true, "topic outputs at zero (no thruster output)".into())
        );
        let mut can = CanStatus::default();
        assert!(!outputs_at_stop(&last(Some(OutputStatus::Can(can)))).0);
        let mut report = ZeroReport {
            motors: 8,
            confirmed: MotorSet::first(8),
            elapsed: Duration::from_millis(20),
            ..ZeroReport::default()
        };
        can.counters.shutdown_zeros = Some(report);
        assert_eq!(
            outputs_at_stop(&last(Some(OutputStatus::Can(can)))),
            (
                true,
                "topic outputs at zero; CAN zero confirmed on 8 of 8 motors (20 ms)".into()
            )
        );
        report.confirmed.remove(3);
        can.counters.shutdown_zeros = Some(report);
        let (confirmed, text) = outputs_at_stop(&last(Some(OutputStatus::Can(can))));
        assert!(!confirmed);
        assert!(
            text.contains("zero confirmed on 7 of 8 motors, not on m3 (gave up after 20 ms"),
            "{text}"
        );
    }

    fn config(extra: &[(&str, guppy_config::ParamValue)]) -> NodeConfig {
        let guppy = guppy_config::vehicles::Vehicle::Guppy;
        let mut map = guppy_config::read_param_map(guppy.params_text(), "control_chassis", "g")
            .expect("the built-in file");
        for (name, value) in extra {
            map.insert(*name, value.clone());
        }
        crate::config::config_from_map(&map, "test", Vec::new()).expect("valid")
    }

    /// Without PWM settings the topic is the board protocol's 1500 + 400 t us; a reversed
    /// motor mirrors it; thrust off is neutral.
    #[test]
    fn pulse_widths_follow_the_throttle_and_the_pwm_settings() {
        use guppy_config::ParamValue;
        let widths = PulseWidths::new(&config(&[]));
        let mut out = last(None);
        out.throttle[..8].copy_from_slice(&[1.0, -1.0, 0.5, -0.5, 0.0, 0.01, 0.2, -0.2]);
        assert_eq!(
            widths.of(&out),
            [1900, 1100, 1700, 1300, 1500, 1504, 1580, 1420]
        );
        let reversed = PulseWidths::new(&config(&[
            ("pwm_reversed", ParamValue::IntegerArray(vec![1, 2])),
            ("pwm_max_us", ParamValue::Double(1800.0)),
        ]));
        assert_eq!(
            reversed.of(&out),
            [1800, 1800, 1300, 1300, 1500, 1504, 1580, 1420]
        );
        out.throttle = [0.0; guppy_control::MAX_MOTORS];
        assert_eq!(reversed.of(&out), reversed.neutral());
        assert_eq!(reversed.neutral(), [1500; 8]);
    }

    /// `--no-can` is no output whatever the params say; `--can` names the board's interface
    /// and is refused with any other output.
    #[test]
    fn the_flags_choose_the_output() {
        use guppy_config::ParamValue;
        let can = config(&[]);
        let choice = |no_can, iface, config| OutputChoice::from_flags(no_can, iface, config);
        assert_eq!(choice(true, None, &can).ok(), Some(OutputChoice::None));
        let vcan1 = OutputChoice::Configured {
            can_interface: "vcan1".into(),
        };
        assert_eq!(choice(false, Some("vcan1"), &can).ok(), Some(vcan1));
        let pca = config(&[("thruster_output", ParamValue::String("pca9685".into()))]);
        assert_eq!(choice(true, None, &pca).ok(), Some(OutputChoice::None));
        let refused = choice(false, Some("vcan1"), &pca).expect_err("--can with pca9685");
        assert_eq!(refused.kind(), crate::error::NodeErrorKind::Parameter);
        assert!(
            refused.to_string().contains("thruster_output: pca9685"),
            "{refused}"
        );
    }

    /// With the PCA9685 output the topic carries the chip's own pulse: its OFF count at
    /// 50 Hz (prescale 121, 4.88 us a count).
    #[test]
    fn pulse_widths_of_the_pca9685_are_its_counts() {
        use guppy_config::ParamValue;
        let widths = PulseWidths::new(&config(&[(
            "thruster_output",
            ParamValue::String("pca9685".into()),
        )]));
        let mut status = PwmStatus::default();
        status.counts[..8].copy_from_slice(&[307, 389, 225, 307, 307, 307, 307, 307]);
        let mut out = last(Some(OutputStatus::Pwm(status)));
        out.throttle[0] = 1.0; // not what the chip puts out while arming
        assert_eq!(widths.of(&out)[..3], [1498, 1898, 1098]);
    }

    #[test]
    fn the_final_line_says_which_escs_got_neutral() {
        let mut pwm = PwmStatus::default();
        assert!(!outputs_at_stop(&last(Some(OutputStatus::Pwm(pwm)))).0);
        pwm.shutdown_neutral = Some(0xff);
        assert_eq!(
            outputs_at_stop(&last(Some(OutputStatus::Pwm(pwm)))),
            (
                true,
                "topic outputs at zero; PCA9685 neutral on all 8 motors".into()
            )
        );
        pwm.shutdown_neutral = Some(0xff & !(1 << 2) & !(1 << 7));
        let (confirmed, text) = outputs_at_stop(&last(Some(OutputStatus::Pwm(pwm))));
        assert!(!confirmed);
        assert!(text.contains("NOT taken by m2, m7"), "{text}");
    }
}
