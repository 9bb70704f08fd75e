//! Thruster faults on the ROS side: what the control thread's fault monitor found
//! ([`FaultOutputs`] in the loop's outputs), reported and made visible as a parameter.
//!
//! The control thread has already held the motor at 0 N from the tick after the detection
//! (guppy-control's `FaultMonitor`: bounds only, nothing rebuilt). Here, within
//! [`POLL_PERIOD`] of it:
//! - the log says it once (a `warn` line with the evidence and the reduced capability);
//! - the node's `disabled_motors` parameter is set to the configured motors plus the detected
//!   one, through the same gate as `ros2 param set` (so `ros2 param get disabled_motors` shows
//!   it, and a later `ros2 param set disabled_motors` without it puts it back: the monitor
//!   gives a motor back when the configured set changes to one without it);
//! - `/diagnostics` carries a thruster-health status ([`FaultBoard::status`]) every second,
//!   and the node's latched `thruster_faults` topic ([`THRUSTER_FAULTS_TOPIC`],
//!   diagnostic_msgs/DiagnosticArray, reliable, transient-local, keep last 1) the same status
//!   at start and at every change, so a late subscriber gets the current one.
//!
//! The detector rests 3 s after each detection, so two detections never fall within one poll;
//! the evidence of each is the latest [`FaultOutputs::last`] when its motor first shows as
//! detected.

use std::cell::RefCell;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use async_io::Timer;
use guppy_config::fault_model::read_fault_model;
use guppy_config::node_params::{FAULT_MODEL_FROM_PARAMS, NodeParams};
use guppy_control::capability::{Direction, pure_axis_extreme};
use guppy_control::fault::{Detection, FaultDetector, FaultSettings};
use guppy_control::params::ChassisControllerParams;
use guppy_control::params::names::DISABLED_MOTORS;
use guppy_control::{AXIS_NAMES, MAX_MOTORS};
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use guppy_msgs::std_msgs::Header;
use ros2_client::{ParameterValue, Publisher};

use crate::NodeError;
use crate::clock::mono_ns;
use crate::diagnostics::RosCounters;
use crate::param_bridge::ParamGate;
use crate::ros_env::{latched_qos, ros_name, type_name};
use crate::shared::{FaultOutputs, LoopOutputs};

/// The latched topic under the node's name (`/control_chassis/thruster_faults`).
pub const THRUSTER_FAULTS_TOPIC: &str = "thruster_faults";

/// How often the ROS side looks at the monitor's findings.
pub const POLL_PERIOD: Duration = Duration::from_millis(100);

/// Units of the six wrench axes, as [`AXIS_NAMES`].
const AXIS_UNITS: [&str; 6] = ["N", "N", "N", "N m", "N m", "N m"];

/// The largest pure wrench along one body axis (N or N m, FLU), each way; `None` where no
/// thrusts within the bounds give one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisReach {
    /// Along the axis.
    pub positive: Option<f64>,
    /// Against it (a negative value).
    pub negative: Option<f64>,
}

/// The largest pure wrench along each axis with the motors marked in `off` held at 0 N (and
/// the configured `disabled_motors` too), within the parameters' thrust bounds.
pub fn capability(params: &ChassisControllerParams, off: &[bool]) -> [AxisReach; 6] {
    let n = params.motor_count();
    let mut lower = params.motor_lower_bounds.clone();
    let mut upper = params.motor_upper_bounds.clone();
    let held =
        |m: usize| off.get(m).copied().unwrap_or(false) || params.disabled_motors.contains(&m);
    for m in (0..n).filter(|&m| held(m)) {
        lower[m] = 0.0;
        upper[m] = 0.0;
    }
    let a = &params.motor_coefficients;
    std::array::from_fn(|axis| AxisReach {
        positive: pure_axis_extreme(
            a,
            lower.as_slice(),
            upper.as_slice(),
            axis,
            Direction::Positive,
        ),
        negative: pure_axis_extreme(
            a,
            lower.as_slice(),
            upper.as_slice(),
            axis,
            Direction::Negative,
        ),
    })
}

/// The `disabled_motors` list that holds the configured motors and those in `detected`, in
/// motor order; `None` when it is the configured list already.
pub fn disabled_with(params: &ChassisControllerParams, detected: &[bool]) -> Option<Vec<usize>> {
    let list: Vec<usize> = (0..params.motor_count())
        .filter(|&m| {
            params.disabled_motors.contains(&m) || detected.get(m).copied().unwrap_or(false)
        })
        .collect();
    let mut configured = params.disabled_motors.clone();
    configured.sort_unstable();
    configured.dedup();
    (list != configured).then_some(list)
}

/// A motor the monitor holds at 0 N, as reported.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldMotor {
    /// The detection with its evidence; `None` if its evidence was not seen (a newer
    /// detection replaced it within one poll, which the detector's rest rules out).
    pub detection: Option<Detection>,
    /// When it was found (ROS time, from the monotonic detection time).
    pub detected_at: Time,
}

/// What changed since the last look.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultEvent {
    /// The monitor found this motor faulty and holds it at 0 N.
    Detected(usize),
    /// The monitor gave this motor back (a `disabled_motors` change without it).
    Restored(usize),
}

/// The ROS side's view of the fault monitor: the held motors with their evidence and the
/// vehicle's capability without them.
#[derive(Clone, Debug, Default)]
pub struct FaultBoard {
    detector_on: bool,
    threshold: f64,
    detections: u32,
    held: [Option<HeldMotor>; MAX_MOTORS],
    capability: Option<[AxisReach; 6]>,
}

impl FaultBoard {
    /// Takes in the monitor's findings (`faults`), read at monotonic `mono_now_ns` and ROS
    /// time `now`; returns what changed, in motor order.
    pub fn observe(
        &mut self,
        faults: &FaultOutputs,
        mono_now_ns: u64,
        now: Time,
    ) -> Vec<FaultEvent> {
        self.detector_on = faults.detector_on;
        self.threshold = faults.threshold;
        self.detections = faults.detections;
        let mut events = Vec::new();
        for (motor, (held, &detected)) in self.held.iter_mut().zip(&faults.detected).enumerate() {
            match (held.is_some(), detected) {
                (false, true) => {
                    let detection = faults.last.filter(|d| d.motor == motor);
                    let at_ns = detection.map_or(mono_now_ns, |d| d.at_ns);
                    let ago = i64::try_from(mono_now_ns.saturating_sub(at_ns)).unwrap_or(0);
                    *held = Some(HeldMotor {
                        detection,
                        detected_at: Time::from_nanos(now.as_nanos().saturating_sub(ago)),
                    });
                    events.push(FaultEvent::Detected(motor));
                }
                (true, false) => {
                    *held = None;
                    events.push(FaultEvent::Restored(motor));
                }
                _ => {}
            }
        }
        events
    }

    /// Per motor: held at 0 N by the monitor.
    pub fn held(&self) -> [bool; MAX_MOTORS] {
        self.held.map(|h| h.is_some())
    }

    /// A held motor's report.
    pub fn motor(&self, motor: usize) -> Option<&HeldMotor> {
        self.held.get(motor).and_then(Option::as_ref)
    }

    /// Recomputes the capability without the held motors (after a change; a few small LPs).
    pub fn update_capability(&mut self, params: &ChassisControllerParams) {
        let held = self.held();
        self.capability = held.iter().any(|&h| h).then(|| capability(params, &held));
    }

    /// The capability without the held motors, if any is held.
    pub fn capability(&self) -> Option<&[AxisReach; 6]> {
        self.capability.as_ref()
    }

    /// The thruster-health status of node `node_name`: OK with no motor held, WARN naming the
    /// held motors, with the evidence per motor (`m<i>_...`) and the capability left.
    pub fn status(&self, node_name: &str) -> DiagnosticStatus {
        let held: Vec<usize> = (0..MAX_MOTORS)
            .filter(|&m| self.held[m].is_some())
            .collect();
        let (level, message) = if !self.detector_on {
            (DiagnosticStatus::OK, "fault detection off".to_owned())
        } else if held.is_empty() {
            (DiagnosticStatus::OK, "no thruster fault found".to_owned())
        } else {
            (
                DiagnosticStatus::WARN,
                format!(
                    "thruster(s) {} found faulty and held at 0 N; the others carry the load",
                    motor_names(&held)
                ),
            )
        };
        let mut values = vec![
            kv("detector_on", self.detector_on),
            kv("detections_total", self.detections),
            kv("cusum_threshold", format!("{:.3}", self.threshold)),
            kv(
                "held_motors",
                if held.is_empty() {
                    "none".to_owned()
                } else {
                    motor_names(&held)
                },
            ),
        ];
        for &m in &held {
            if let Some(report) = &self.held[m] {
                values.extend(motor_values(m, report));
            }
        }
        if let Some(reach) = &self.capability {
            values.extend(capability_values(reach));
        }
        DiagnosticStatus {
            level,
            name: format!("{node_name}: thruster health"),
            message,
            hardware_id: String::new(),
            values,
        }
    }

    /// The latched topic's message: the thruster-health status.
    pub fn message(&self, node_name: &str, stamp: Time) -> DiagnosticArray {
        DiagnosticArray {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            status: vec![self.status(node_name)],
        }
    }

    /// The log line for an event, said once.
    pub fn log_line(&self, event: FaultEvent) -> String {
        match event {
            FaultEvent::Detected(m) => {
                let evidence = self.motor(m).and_then(|h| h.detection).map_or_else(
                    || "evidence not seen".to_owned(),
                    |d| evidence_text(&d, self.threshold),
                );
                let reach = self.capability.as_ref().map_or_else(String::new, |r| {
                    format!("; capability left: {}", reach_text(r))
                });
                format!(
                    "thruster m{m} found faulty ({evidence}): held at 0 N, the others carry its share{reach}"
                )
            }
            FaultEvent::Restored(m) => format!("thruster m{m} given back to the allocation"),
        }
    }
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue {
        key: key.to_owned(),
        value: value.to_string(),
    }
}

fn motor_names(motors: &[usize]) -> String {
    motors
        .iter()
        .map(|m| format!("m{m}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn vector_text(v: &nalgebra::Vector6<f64>) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.3}")).collect();
    format!("[{}]", parts.join(", "))
}

fn evidence_text(d: &Detection, threshold: f64) -> String {
    format!(
        "loss {:.0} %, CUSUM {:.1} over {threshold:.1}, commanded {:.2} N, residual change {} N, N m",
        d.loss_fraction * 100.0,
        d.statistic,
        d.thrust_n,
        vector_text(&d.residual_change)
    )
}

fn reach_text(reach: &[AxisReach; 6]) -> String {
    let one = |v: Option<f64>| v.map_or_else(|| "none".to_owned(), |x| format!("{x:+.2}"));
    let parts: Vec<String> = reach
        .iter()
        .zip(AXIS_NAMES.iter().zip(AXIS_UNITS))
        .map(|(r, (name, unit))| format!("{name} {} / {} {unit}", one(r.positive), one(r.negative)))
        .collect();
    parts.join(", ")
}

fn motor_values(m: usize, report: &HeldMotor) -> Vec<KeyValue> {
    let at = report.detected_at;
    let mut values = vec![kv(
        &format!("m{m}_detected_at"),
        format!("{}.{:09}", at.sec, at.nanosec),
    )];
    if let Some(d) = &report.detection {
        let onset_s = d.at_ns.saturating_sub(d.onset_ns) as f64 * 1e-9;
        values.extend([
            kv(&format!("m{m}_onset_before_s"), format!("{onset_s:.3}")),
            kv(
                &format!("m{m}_loss_fraction"),
                format!("{:.3}", d.loss_fraction),
            ),
            kv(
                &format!("m{m}_cusum_statistic"),
                format!("{:.3}", d.statistic),
            ),
            kv(&format!("m{m}_thrust_n"), format!("{:.3}", d.thrust_n)),
            kv(
                &format!("m{m}_residual_change"),
                vector_text(&d.residual_change),
            ),
        ]);
    }
    values
}

fn capability_values(reach: &[AxisReach; 6]) -> Vec<KeyValue> {
    let one = |v: Option<f64>| v.map_or_else(|| "none".to_owned(), |x| format!("{x:.3}"));
    reach
        .iter()
        .zip(AXIS_NAMES)
        .flat_map(|(r, name)| {
            [
                kv(&format!("capability_{name}_max"), one(r.positive)),
                kv(&format!("capability_{name}_min"), one(r.negative)),
            ]
        })
        .collect()
}

/// Writes the detected motors into the node's `disabled_motors` parameter, through `set`
/// (ros2-client's `Node::set_parameter`: the gate's check and apply, a parameter event),
/// when they are not there yet. The error is the gate's reason.
pub fn write_disabled_motors(
    params: &ChassisControllerParams,
    detected: &[bool],
    set: impl FnOnce(&str, ParameterValue) -> Result<(), String>,
) -> Result<Option<Vec<usize>>, String> {
    let Some(list) = disabled_with(params, detected) else {
        return Ok(None);
    };
    let value = list
        .iter()
        .map(|&m| i64::try_from(m).map_err(|_| format!("motor index {m}")))
        .collect::<Result<Vec<i64>, String>>()?;
    set(DISABLED_MOTORS, ParameterValue::IntegerArray(value))?;
    Ok(Some(list))
}

/// The latched (reliable, transient-local, keep last 1) publisher of `topic` (ROS name).
pub(crate) fn latched_publisher(
    node: &mut ros2_client::Node,
    topic: &str,
) -> Result<Publisher<DiagnosticArray>, NodeError> {
    let what = |e: &dyn std::fmt::Debug| NodeError::Ros(format!("{topic} publisher: {e:?}"));
    let dds_topic = node
        .create_topic(
            &ros_name(topic)?,
            type_name::<DiagnosticArray>(),
            &latched_qos(),
        )
        .map_err(|e| what(&e))?;
    node.create_publisher(&dds_topic, Some(latched_qos()))
        .map_err(|e| what(&e))
}

/// The fault detector `fault_model_file` asks for: `None` for [`FAULT_MODEL_FROM_PARAMS`]
/// (the tick builds its default from the params file's figures), else one on the file's
/// model with the default settings. The error names the file, the parameter and the rule.
pub fn detector_for(
    params: &ChassisControllerParams,
    node: &NodeParams,
) -> Result<Option<FaultDetector>, NodeError> {
    let file = node.fault_model_file.as_str();
    if file == FAULT_MODEL_FROM_PARAMS {
        return Ok(None);
    }
    let model = read_fault_model(Path::new(file)).map_err(|e| NodeError::Config {
        message: e.to_string(),
    })?;
    FaultDetector::new(params, model, FaultSettings::default())
        .map(Some)
        .map_err(|e| NodeError::Config {
            message: format!("fault_model_file {file}: the detector cannot use it: {e}"),
        })
}

/// What the fault task works with.
pub(crate) struct FaultLink<'a> {
    /// The node (to set its `disabled_motors` parameter).
    pub node: &'a ros2_client::Node,
    /// The latched `thruster_faults` publisher.
    pub publisher: &'a Publisher<DiagnosticArray>,
    /// The parameters in force.
    pub gate: &'a Arc<Mutex<ParamGate>>,
    /// The node's fully qualified name.
    pub fq_name: &'a str,
}

/// Every [`POLL_PERIOD`]: reads the loop's latest outputs, and on a change logs it once,
/// writes a detected motor into `disabled_motors` and republishes the latched status.
pub(crate) async fn fault_reports(
    link: &FaultLink<'_>,
    outputs: &RefCell<triple_buffer::Output<LoopOutputs>>,
    board: &RefCell<FaultBoard>,
    counters: &RefCell<RosCounters>,
) {
    let failed =
        |result: Result<(), ()>| counters.borrow_mut().publish_errors += u64::from(result.is_err());
    // The first status once the control thread has ticked: until then its outputs do not say
    // whether the detector runs.
    while outputs.borrow_mut().read().tick == 0 {
        Timer::after(POLL_PERIOD).await;
    }
    let mut first = true;
    loop {
        let faults = outputs.borrow_mut().read().faults;
        let events = board.borrow_mut().observe(&faults, mono_ns(), Time::now());
        if !events.is_empty() {
            react(link, board, &events);
        }
        if first || !events.is_empty() {
            failed(publish(link, &board.borrow()));
        }
        first = false;
        Timer::after(POLL_PERIOD).await;
    }
}

/// On new events: the capability left, the log lines, and a detected motor into
/// `disabled_motors`.
fn react(link: &FaultLink<'_>, board: &RefCell<FaultBoard>, events: &[FaultEvent]) {
    let params = link.gate.lock().ok().map(|g| g.controller().clone());
    if let Some(params) = &params {
        board.borrow_mut().update_capability(params);
    }
    for &event in events {
        let line = board.borrow().log_line(event);
        match event {
            FaultEvent::Detected(_) => tracing::warn!("{line}"),
            FaultEvent::Restored(_) => tracing::info!("{line}"),
        }
    }
    if !events.iter().any(|e| matches!(e, FaultEvent::Detected(_))) {
        return;
    }
    let Some(params) = params else {
        tracing::warn!("{DISABLED_MOTORS} not updated: the parameter gate is unusable");
        return;
    };
    let held = board.borrow().held();
    match write_disabled_motors(&params, &held, |name, value| {
        link.node.set_parameter(name, value)
    }) {
        Ok(Some(list)) => {
            tracing::info!("{DISABLED_MOTORS} set to {list:?} (the detected motors held)")
        }
        Ok(None) => {}
        Err(reason) => tracing::warn!(
            "{DISABLED_MOTORS} not updated with the detected motors: {reason}; they stay held \
             at 0 N"
        ),
    }
}

fn publish(link: &FaultLink<'_>, board: &FaultBoard) -> Result<(), ()> {
    link.publisher
        .publish(board.message(link.fq_name, Time::now()))
        .map_err(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector6;

    fn params() -> ChassisControllerParams {
        guppy_config::Vehicle::Guppy.params().expect("loads").params
    }

    fn detection(motor: usize, at_ns: u64) -> Detection {
        Detection {
            motor,
            at_ns,
            onset_ns: at_ns - 400_000_000,
            loss_fraction: 0.97,
            statistic: 6.4,
            thrust_n: 12.5,
            residual_change: Vector6::new(0.0, 0.0, 11.0, 1.5, -0.7, 0.0),
        }
    }

    #[test]
    fn a_detection_is_reported_once_with_its_evidence_and_a_restore_after() {
        let mut board = FaultBoard::default();
        let mut faults = FaultOutputs {
            detector_on: true,
            threshold: 6.0,
            ..FaultOutputs::default()
        };
        let now = Time::from_nanos(1_700_000_000_000_000_000);
        assert!(board.observe(&faults, 5_000_000_000, now).is_empty());
        assert_eq!(board.status("/n").level, DiagnosticStatus::OK);
        faults.detected[4] = true;
        faults.detections = 1;
        faults.last = Some(detection(4, 4_900_000_000));
        assert_eq!(
            board.observe(&faults, 5_000_000_000, now),
            vec![FaultEvent::Detected(4)]
        );
        assert!(
            board.observe(&faults, 5_100_000_000, now).is_empty(),
            "said once"
        );
        let held = board.motor(4).expect("held");
        assert_eq!(now.as_nanos() - held.detected_at.as_nanos(), 100_000_000);
        board.update_capability(&params());
        let status = board.status("/n");
        assert_eq!(status.level, DiagnosticStatus::WARN);
        assert!(status.message.contains("m4"), "{}", status.message);
        let value = |key: &str| {
            status
                .values
                .iter()
                .find(|kv| kv.key == key)
                .map(|kv| kv.value.clone())
                .unwrap_or_else(|| panic!("{key} in {:?}", status.values))
        };
        assert_eq!(value("m4_cusum_statistic"), "6.400");
        assert_eq!(value("m4_loss_fraction"), "0.970");
        assert!(value("m4_residual_change").contains("11.000"));
        assert_eq!(value("held_motors"), "m4");
        value("capability_Fz_max");
        let line = board.log_line(FaultEvent::Detected(4));
        assert!(line.contains("m4") && line.contains("CUSUM 6.4"), "{line}");
        faults.detected[4] = false;
        assert_eq!(
            board.observe(&faults, 9_000_000_000, now),
            vec![FaultEvent::Restored(4)]
        );
        board.update_capability(&params());
        assert!(board.capability().is_none());
        assert_eq!(board.status("/n").level, DiagnosticStatus::OK);
    }

    #[test]
    fn the_capability_without_a_vertical_thruster_is_smaller_on_its_axes() {
        let p = params();
        let all = capability(&p, &[false; MAX_MOTORS]);
        let mut off = [false; MAX_MOTORS];
        off[4] = true;
        let without = capability(&p, &off);
        let fz = |r: &[AxisReach; 6]| r[2].positive.expect("Fz reachable");
        assert!(
            fz(&without) < fz(&all) - 1.0,
            "{} vs {}",
            fz(&without),
            fz(&all)
        );
        // The horizontal thrusters do not move with a vertical one out.
        let fx = |r: &[AxisReach; 6]| r[0].positive.expect("Fx reachable");
        assert!((fx(&without) - fx(&all)).abs() < 1e-6 * fx(&all));
    }

    #[test]
    fn the_model_comes_from_the_params_file_or_the_file_named() {
        let p = params();
        let mut node = NodeParams::default();
        assert_eq!(node.fault_model_file, FAULT_MODEL_FROM_PARAMS);
        assert!(detector_for(&p, &node).expect("default").is_none());
        node.fault_model_file =
            concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/sim/guppy.yaml").to_owned();
        let detector = detector_for(&p, &node).expect("reads").expect("a detector");
        assert!((detector.model().mass_inertia[0] - (35.0 + 18.81)).abs() < 1e-9);
        assert_eq!(detector.model().linear_damping[2], 67.99);
        node.fault_model_file = "/nonexistent/guppy_model.yaml".to_owned();
        let error = detector_for(&p, &node).expect_err("no file");
        assert!(matches!(error, NodeError::Config { .. }), "{error:?}");
        assert!(
            error.to_string().contains("/nonexistent/guppy_model.yaml"),
            "{error}"
        );
    }

    #[test]
    fn the_parameter_gets_the_configured_motors_plus_the_detected_ones() {
        let mut p = params();
        p.disabled_motors = vec![6];
        let mut detected = [false; MAX_MOTORS];
        assert_eq!(disabled_with(&p, &detected), None);
        detected[4] = true;
        assert_eq!(disabled_with(&p, &detected), Some(vec![4, 6]));
        let mut written = None;
        let list = write_disabled_motors(&p, &detected, |name, value| {
            written = Some((name.to_owned(), value));
            Ok(())
        })
        .expect("written");
        assert_eq!(list, Some(vec![4, 6]));
        assert!(matches!(
            written,
            Some((ref n, ParameterValue::IntegerArray(ref v))) if n == DISABLED_MOTORS && v == &[4, 6]
        ));
        p.disabled_motors = vec![4, 6];
        assert_eq!(disabled_with(&p, &detected), None, "already there");
        let refused = write_disabled_motors(&params(), &detected, |_, _| Err("queue full".into()));
        assert_eq!(refused, Err("queue full".to_owned()));
    }
}
