//! The `/diagnostics` message (1 Hz): loop rate, wake-up lateness p50/p99/max, overruns, input
//! ages, saturation, rejected messages, CAN errors (by kind and by motor) and the state, with a
//! level per component.

use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use guppy_msgs::std_msgs::Header;

use guppy_pwm::PwmStatus;

use crate::shared::{CanStatus, LoopCounters, LoopOutputs, OutputStatus};

/// Percentiles of a set of samples (same unit as the samples).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Percentiles {
    /// Number of samples.
    pub count: usize,
    /// Median.
    pub p50: u64,
    /// 90th percentile.
    pub p90: u64,
    /// 99th percentile.
    pub p99: u64,
    /// Largest.
    pub max: u64,
}

impl Percentiles {
    /// Nearest-rank percentiles of `samples` (sorted in place).
    pub fn of(samples: &mut [u64]) -> Self {
        if samples.is_empty() {
            return Self::default();
        }
        samples.sort_unstable();
        let rank = |p: f64| {
            let index = ((p * samples.len() as f64).ceil() as usize).clamp(1, samples.len()) - 1;
            samples[index]
        };
        Self {
            count: samples.len(),
            p50: rank(0.50),
            p90: rank(0.90),
            p99: rank(0.99),
            max: samples[samples.len() - 1],
        }
    }
}

/// Counts kept on the ROS side.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RosCounters {
    /// `/cmd_vel` messages accepted.
    pub cmd_received: u64,
    /// Odometry messages accepted.
    pub odom_received: u64,
    /// `/state` messages accepted.
    pub state_received: u64,
    /// Messages dropped for NaN, infinities, absurd values or a quaternion that cannot be
    /// normalised, by topic: cmd_vel, odometry, state, IMU, pressure, DVL
    /// ([`crate::sensors::SampleRefusal`] for the last three).
    pub rejected: [u64; 6],
    /// IMU, pressure and DVL samples accepted.
    pub sensor_received: [u64; 3],
    /// Of those, messages whose CDR length does not fit their type (bytes after the message,
    /// or an over-long frame name); counted in `rejected` too.
    pub rejected_size: u64,
    /// Hold requests received.
    pub hold_requests: u64,
    /// Hold requests rejected (unknown type, bad pose, queue full).
    pub hold_rejected: u64,
    /// Messages that could not be read (deserialisation errors).
    pub read_errors: u64,
    /// Publications that failed.
    pub publish_errors: u64,
    /// Publications of the outputs right after a tick that used a new input.
    pub input_publications: u64,
    /// Keep-alive publications of the outputs (`1 / sim_publish_hz` without new input).
    pub keepalive_publications: u64,
    /// `/state` publishers (at the last check) that reach neither `/state` subscription:
    /// another type on the topic, or QoS policies neither accepts.
    pub state_publishers_unmatched: u64,
}

/// One diagnostics window: what changed since the previous message.
#[derive(Clone, Copy, Debug, Default)]
pub struct Window {
    /// Wall-clock length of the window (s).
    pub seconds: f64,
    /// Loop counters at the start of the window.
    pub start: LoopCounters,
    /// Wake-up lateness over the window (ns).
    pub lateness_ns: Percentiles,
    /// Parameter changes accepted and rejected since start.
    pub params_accepted: u64,
    /// Rejected since start.
    pub params_rejected: u64,
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue {
        key: key.to_owned(),
        value: value.to_string(),
    }
}

fn age_text(age_ns: Option<u64>) -> String {
    match age_ns {
        Some(ns) => format!("{:.3}", ns as f64 * 1e-9),
        None => "never".to_owned(),
    }
}

/// The control loop's status: its rate against the nominal one, lateness and overruns.
fn loop_status(node_name: &str, out: &LoopOutputs, window: &Window) -> DiagnosticStatus {
    let counters = &out.counters;
    let ticks = counters.supervisor.ticks - window.start.supervisor.ticks;
    let rate_hz = if window.seconds > 0.0 {
        ticks as f64 / window.seconds
    } else {
        0.0
    };
    let nominal_hz = if out.period_ns > 0 {
        1e9 / out.period_ns as f64
    } else {
        0.0
    };
    let overruns = counters.overruns - window.start.overruns;
    let us = |ns: u64| format!("{:.1}", ns as f64 * 1e-3);

    let (loop_level, loop_message) = if out.stopped {
        (DiagnosticStatus::STALE, "stopped".to_owned())
    } else if ticks == 0 {
        (
            DiagnosticStatus::ERROR,
            "the control loop is not running".to_owned(),
        )
    } else if rate_hz < 0.9 * nominal_hz {
        (
            DiagnosticStatus::WARN,
            format!("loop at {rate_hz:.0} Hz of {nominal_hz:.0} Hz"),
        )
    } else if overruns > 0 {
        (DiagnosticStatus::WARN, format!("{overruns} overruns"))
    } else {
        (DiagnosticStatus::OK, format!("{rate_hz:.0} Hz"))
    };
    DiagnosticStatus {
        level: loop_level,
        name: format!("{node_name}: control loop"),
        message: loop_message,
        hardware_id: String::new(),
        values: vec![
            kv("loop_rate_hz", format!("{rate_hz:.1}")),
            kv("nominal_rate_hz", format!("{nominal_hz:.1}")),
            kv("wakeup_lateness_p50_us", us(window.lateness_ns.p50)),
            kv("wakeup_lateness_p99_us", us(window.lateness_ns.p99)),
            kv("wakeup_lateness_max_us", us(window.lateness_ns.max)),
            kv("lateness_samples", window.lateness_ns.count),
            kv("overruns", overruns),
            kv("overruns_total", counters.overruns),
            kv("skipped_deadlines_total", counters.skipped_deadlines),
            kv("last_dt_s", format!("{:.6}", out.dt_s)),
            kv("ticks_total", counters.supervisor.ticks),
        ],
    }
}

/// The controller's status: state, watchdogs, faults, saturation, the ROS-side counters.
/// At least WARN, and said in the message, while a `/state` publisher cannot reach the node.
fn with_unmatched_state(level: u8, message: String, unmatched: u64) -> (u8, String) {
    if unmatched == 0 {
        return (level, message);
    }
    (
        level.max(DiagnosticStatus::WARN),
        format!(
            "{message}; {unmatched} /state publisher(s) cannot reach the node (type or QoS; see the log)"
        ),
    )
}

fn control_status(
    node_name: &str,
    out: &LoopOutputs,
    window: &Window,
    ros: &RosCounters,
) -> DiagnosticStatus {
    let (level, message) = control_verdict(out);
    let (level, message) = with_unmatched_state(level, message, ros.state_publishers_unmatched);
    let mut values = supervision_values(out, window);
    values.extend(input_values(out, ros));
    values.extend(publication_values(window, ros));
    DiagnosticStatus {
        level,
        name: format!("{node_name}: control"),
        message,
        hardware_id: String::new(),
        values,
    }
}

/// The supervisor's side: state, thrust, input freshness, saturation and faults.
fn supervision_values(out: &LoopOutputs, window: &Window) -> Vec<KeyValue> {
    let supervisor = &out.counters.supervisor;
    let state_text = if out.state_received {
        out.state.name().to_owned()
    } else {
        format!("{} (initial_state; no /state received)", out.state.name())
    };
    let fault = out
        .fault
        .map_or_else(|| "none".to_owned(), |f| f.to_string());
    let saturated_in_window = supervisor.saturated_ticks - window.start.supervisor.saturated_ticks;
    vec![
        kv("state", state_text),
        kv("thrust_active", out.active),
        kv("odom_age_s", age_text(out.odom_age_ns)),
        kv("cmd_vel_age_s", age_text(out.cmd_age_ns)),
        kv("odom_fresh", out.odom_fresh),
        kv("cmd_vel_fresh", out.cmd_fresh),
        kv("odom_lost_total", supervisor.odom_lost),
        kv("saturated_ticks", saturated_in_window),
        kv("saturated_ticks_total", supervisor.saturated_ticks),
        kv("fault_ticks_total", supervisor.fault_ticks),
        kv("fault", fault),
    ]
}

/// What arrived from ROS: refused messages, cmd_vel, hold requests and the hold target.
fn input_values(out: &LoopOutputs, ros: &RosCounters) -> Vec<KeyValue> {
    let supervisor = &out.counters.supervisor;
    let target = out.hold_target.position;
    vec![
        kv("rejected_cmd_vel", ros.rejected[0]),
        kv("rejected_odometry", ros.rejected[1]),
        kv("rejected_state", ros.rejected[2]),
        kv("state_publishers_unmatched", ros.state_publishers_unmatched),
        kv("rejected_messages", ros.rejected.iter().sum::<u64>()),
        kv("rejected_size", ros.rejected_size),
        kv("cmd_vel_received", ros.cmd_received),
        kv("read_errors", ros.read_errors),
        kv("hold_requests", ros.hold_requests),
        kv("hold_rejected", ros.hold_rejected),
        kv(
            "hold_target_xyz",
            format!("{:.3},{:.3},{:.3}", target.x, target.y, target.z),
        ),
        kv("holds_applied", supervisor.holds_applied),
        kv("holds_dropped_thrust_off", supervisor.holds_dropped),
    ]
}

/// Parameter changes in the window and the outputs' publications.
fn publication_values(window: &Window, ros: &RosCounters) -> Vec<KeyValue> {
    vec![
        kv("params_accepted", window.params_accepted),
        kv("params_rejected", window.params_rejected),
        kv("publish_errors", ros.publish_errors),
        kv("publications_on_input", ros.input_publications),
        kv("publications_keepalive", ros.keepalive_publications),
    ]
}

/// The control status's level and message: the first of stopped, degraded (odometry missing,
/// driven from the IMU and pressure), odometry missing, inputs
/// refused, thrust off, saturated, controlling.
fn control_verdict(out: &LoopOutputs) -> (u8, String) {
    let odometry_missing = out.state.drives() && !out.odom_fresh;
    if out.stopped {
        (DiagnosticStatus::STALE, "stopped: zero thrust".to_owned())
    } else if odometry_missing && out.active {
        // odom_loss DEGRADE with a fresh IMU: driven from the other sensors (see sources).
        (
            DiagnosticStatus::WARN,
            "no fresh odometry: degraded to the IMU and pressure sensor".to_owned(),
        )
    } else if odometry_missing {
        let why = if out.odom_age_ns.is_none() {
            "no odometry received"
        } else {
            "odometry is stale"
        };
        (DiagnosticStatus::ERROR, format!("{why}: zero thrust"))
    } else if let Some(fault) = out.fault {
        (DiagnosticStatus::ERROR, format!("inputs refused: {fault}"))
    } else if !out.active {
        (
            DiagnosticStatus::OK,
            format!("{}: zero thrust", out.state.name()),
        )
    } else if out.saturated_motors > 0 {
        (
            DiagnosticStatus::WARN,
            format!(
                "{}: {} motors saturated",
                out.state.name(),
                out.saturated_motors
            ),
        )
    } else {
        (
            DiagnosticStatus::OK,
            format!("{}: controlling", out.state.name()),
        )
    }
}

/// `812,812,811`: one count per motor.
fn per_motor(counts: &[u64]) -> String {
    let parts: Vec<String> = counts.iter().map(u64::to_string).collect();
    parts.join(",")
}

/// The thruster output's status: the CAN interface's or the PCA9685's.
fn output_status(node_name: &str, out: &LoopOutputs) -> DiagnosticStatus {
    match &out.output {
        None => DiagnosticStatus {
            level: DiagnosticStatus::OK,
            name: format!("{node_name}: thrusters"),
            message: "no thruster output (topics only)".to_owned(),
            hardware_id: String::new(),
            values: vec![],
        },
        Some(OutputStatus::Can(can)) => can_status(node_name, out, can),
        Some(OutputStatus::Pwm(pwm)) => pwm_status(node_name, out, pwm),
    }
}

/// The CAN interface's status: frames, errors (by kind and by motor), the board's disable
/// reasons; after shutdown, which motors' zeros the driver's queue took (ERROR if not all).
fn can_status(node_name: &str, out: &LoopOutputs, can: &CanStatus) -> DiagnosticStatus {
    let c = &can.counters;
    let errors: u64 = c.send_errors.iter().sum::<u64>() + c.receive_errors.iter().sum::<u64>();
    let reasons = can.disable_reasons;
    let motors = out.motor_count.min(c.motor_frames_sent.len());
    let (level, message) = match c.shutdown_zeros {
        Some(zeros) if !zeros.all_confirmed() => {
            (DiagnosticStatus::ERROR, format!("stopped: {zeros}"))
        }
        Some(zeros) => (DiagnosticStatus::OK, format!("stopped: {zeros}")),
        None if errors > 0 => (DiagnosticStatus::WARN, reasons.to_string()),
        None => (DiagnosticStatus::OK, reasons.to_string()),
    };
    DiagnosticStatus {
        level,
        name: format!("{node_name}: CAN"),
        message,
        hardware_id: String::new(),
        values: vec![
            kv("frames_sent", c.frames_sent),
            kv("frames_failed", c.frames_failed),
            kv("can_errors", errors),
            kv("send_errors", c.send_errors.iter().sum::<u64>()),
            kv("receive_errors", c.receive_errors.iter().sum::<u64>()),
            kv(
                "last_send_error",
                c.last_send_error
                    .map_or_else(|| "none".to_owned(), |k| k.to_string()),
            ),
            kv(
                "frames_sent_per_motor",
                per_motor(&c.motor_frames_sent[..motors]),
            ),
            kv(
                "frames_failed_per_motor",
                per_motor(&c.motor_frames_failed[..motors]),
            ),
            kv("late_frames_sent", c.late_frames_sent),
            kv(
                "shutdown_zeros",
                c.shutdown_zeros
                    .map_or_else(|| "not shut down".to_owned(), |z| z.to_string()),
            ),
            kv("rounds", c.rounds),
            kv("disabled_rounds", c.disabled_rounds),
            kv("estop_engaged", reasons.estop_engaged),
            kv("heartbeat_ok", reasons.heartbeat.is_none()),
            kv("output", reasons.to_string()),
            kv(
                "controller_disabled_ticks_total",
                out.counters.supervisor.board_disabled_ticks,
            ),
        ],
    }
}

/// The PCA9685's status: arming, writes, I2C errors (by motor; a failing motor is retried
/// every tick), the counts last commanded; after shutdown, which motors' neutral the chip
/// took (ERROR if not all).
fn pwm_status(node_name: &str, out: &LoopOutputs, pwm: &PwmStatus) -> DiagnosticStatus {
    let motors = out.motor_count.min(pwm.motor_errors.len());
    let used = if motors >= 16 {
        u16::MAX
    } else {
        (1u16 << motors) - 1
    };
    let last_error = pwm
        .last_error
        .map_or_else(|| "none".to_owned(), |e| e.to_string());
    let (level, message) = match pwm.shutdown_neutral {
        Some(took) if took & used != used => (
            DiagnosticStatus::ERROR,
            format!(
                "stopped: neutral not taken by motors {}",
                motor_list(used & !took)
            ),
        ),
        Some(_) => (
            DiagnosticStatus::OK,
            "stopped: neutral on every motor".to_owned(),
        ),
        None if pwm.failing != 0 => (
            DiagnosticStatus::ERROR,
            format!(
                "I2C writes failing for motors {} ({last_error}); retried every tick",
                motor_list(pwm.failing)
            ),
        ),
        None if pwm.write_errors > 0 => (
            DiagnosticStatus::WARN,
            format!("{} I2C write errors since start", pwm.write_errors),
        ),
        None if !pwm.armed => (DiagnosticStatus::OK, "arming the ESCs: neutral".to_owned()),
        None => (DiagnosticStatus::OK, "driving".to_owned()),
    };
    let counts: Vec<u64> = pwm.counts[..motors].iter().map(|&c| u64::from(c)).collect();
    DiagnosticStatus {
        level,
        name: format!("{node_name}: PCA9685"),
        message,
        hardware_id: String::new(),
        values: vec![
            kv("armed", pwm.armed),
            kv("updates", pwm.updates),
            kv("neutral_updates", pwm.neutral_updates),
            kv("writes", pwm.writes),
            kv("write_errors", pwm.write_errors),
            kv(
                "write_errors_per_motor",
                per_motor(&pwm.motor_errors[..motors]),
            ),
            kv("failing_motors", motor_list(pwm.failing)),
            kv("last_error", last_error),
            kv("off_counts_per_motor", per_motor(&counts)),
            kv("nan_throttles", pwm.nan_throttles),
            kv("count_mismatches", pwm.count_mismatches),
        ],
    }
}

/// `1,4` for bits 1 and 4; `none` for no bit.
fn motor_list(bits: u16) -> String {
    let motors: Vec<String> = (0..16)
        .filter(|i| bits & (1 << i) != 0)
        .map(|i: u16| i.to_string())
        .collect();
    if motors.is_empty() {
        "none".to_owned()
    } else {
        motors.join(",")
    }
}

/// The diagnostics message for node `node_name`: the loop, control and CAN statuses, from the
/// control thread's typed counters (differences over `window` where it says so) and the ROS
/// side's.
pub fn diagnostic_array(
    node_name: &str,
    out: &LoopOutputs,
    window: &Window,
    ros: &RosCounters,
    stamp: Time,
) -> DiagnosticArray {
    DiagnosticArray {
        header: Header {
            stamp,
            frame_id: String::new(),
        },
        status: vec![
            loop_status(node_name, out, window),
            control_status(node_name, out, window, ros),
            output_status(node_name, out),
            crate::sensors::sources_status(node_name, out, ros),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_control::VehicleState;

    #[test]
    fn percentiles_nearest_rank() {
        let mut samples: Vec<u64> = (1..=100).collect();
        let p = Percentiles::of(&mut samples);
        assert_eq!((p.count, p.p50, p.p99, p.max), (100, 50, 99, 100));
        assert_eq!(Percentiles::of(&mut []), Percentiles::default());
        let p = Percentiles::of(&mut [7]);
        assert_eq!((p.p50, p.p99, p.max), (7, 7, 7));
    }

    /// Send failures show per motor; a shutdown that left motors without a confirmed zero is an
    /// error naming them.
    #[test]
    fn can_failures_per_motor_and_the_shutdown_zeros() {
        use crate::shared::CanStatus;
        use guppy_can::{MotorSet, ZeroReport};

        let out = LoopOutputs::initial(3, VehicleState::Holding, 1_000_000);
        let mut can = CanStatus::default();
        can.counters.motor_frames_sent[..3].copy_from_slice(&[90, 95, 100]);
        can.counters.motor_frames_failed[..3].copy_from_slice(&[10, 5, 0]);
        can.counters.send_errors[guppy_can::ErrorKind::NoBufferSpace.index()] = 15;
        let status = can_status("n", &out, &can);
        let value = |status: &DiagnosticStatus, key: &str| {
            status
                .values
                .iter()
                .find(|v| v.key == key)
                .map(|v| v.value.clone())
                .expect(key)
        };
        assert_eq!(status.level, DiagnosticStatus::WARN);
        assert_eq!(value(&status, "frames_sent_per_motor"), "90,95,100");
        assert_eq!(value(&status, "frames_failed_per_motor"), "10,5,0");
        assert_eq!(value(&status, "shutdown_zeros"), "not shut down");

        let mut confirmed = MotorSet::EMPTY;
        confirmed.insert(0);
        confirmed.insert(2);
        can.counters.shutdown_zeros = Some(ZeroReport {
            motors: 3,
            confirmed,
            ..ZeroReport::default()
        });
        let status = can_status("n", &out, &can);
        assert_eq!(status.level, DiagnosticStatus::ERROR);
        assert_eq!(
            status.message,
            "stopped: zero confirmed on 2 of 3 motors, not on m1"
        );
    }

    #[test]
    fn pca9685_errors_per_motor_and_the_shutdown_neutral() {
        let out = LoopOutputs::initial(3, VehicleState::Holding, 1_000_000);
        let value = |status: &DiagnosticStatus, key: &str| {
            status
                .values
                .iter()
                .find(|v| v.key == key)
                .map(|v| v.value.clone())
                .expect(key)
        };
        let mut pwm = PwmStatus {
            armed: true,
            ..PwmStatus::default()
        };
        pwm.counts[..3].copy_from_slice(&[307, 389, 225]);
        let status = pwm_status("n", &out, &pwm);
        assert_eq!(status.name, "n: PCA9685");
        assert_eq!(
            (status.level, status.message.as_str()),
            (DiagnosticStatus::OK, "driving")
        );
        assert_eq!(value(&status, "off_counts_per_motor"), "307,389,225");

        pwm.motor_errors[..3].copy_from_slice(&[0, 4, 0]);
        pwm.write_errors = 4;
        pwm.failing = 1 << 1;
        let status = pwm_status("n", &out, &pwm);
        assert_eq!(status.level, DiagnosticStatus::ERROR);
        assert!(status.message.contains("motors 1"), "{}", status.message);
        assert_eq!(value(&status, "write_errors_per_motor"), "0,4,0");
        assert_eq!(value(&status, "failing_motors"), "1");

        pwm.failing = 0;
        assert_eq!(pwm_status("n", &out, &pwm).level, DiagnosticStatus::WARN);
        pwm.shutdown_neutral = Some(0b101);
        let status = pwm_status("n", &out, &pwm);
        assert_eq!(status.level, DiagnosticStatus::ERROR);
        assert!(status.message.contains("motors 1"), "{}", status.message);
        pwm.shutdown_neutral = Some(0b111);
        assert_eq!(pwm_status("n", &out, &pwm).level, DiagnosticStatus::OK);
    }

    #[test]
    fn stale_odometry_is_an_error_while_driving() {
        let mut out = LoopOutputs::initial(8, VehicleState::Holding, 1_000_000);
        out.counters.supervisor.ticks = 1000;
        let window = Window {
            seconds: 1.0,
            ..Window::default()
        };
        let array = diagnostic_array(
            "control_chassis",
            &out,
            &window,
            &RosCounters::default(),
            Time::default(),
        );
        let control = &array.status[1];
        assert_eq!(control.level, DiagnosticStatus::ERROR);
        assert!(
            control.message.contains("no odometry"),
            "{}",
            control.message
        );
        assert_eq!(array.status[0].level, DiagnosticStatus::OK);
        let keys: Vec<&str> = array
            .status
            .iter()
            .flat_map(|s| s.values.iter().map(|v| v.key.as_str()))
            .collect();
        for key in [
            "loop_rate_hz",
            "wakeup_lateness_p99_us",
            "overruns",
            "odom_age_s",
            "saturated_ticks",
            "rejected_messages",
            "state",
        ] {
            assert!(keys.contains(&key), "{key}");
        }
    }
}
