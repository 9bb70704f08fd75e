//! `guppy analyze`: the scenarios' metrics on a recording of a vehicle (the real one, or
//! `guppy sim --record`), read with [`guppy_bag`].
//!
//! From the recording's topics (those of [`crate::record`]; the node publishes the same):
//! - **hold segments**: odometry samples while a hold target is in force
//!   (`/control_chassis/hold_target`: the controller drives and holds) and every axis of the
//!   latest `/cmd_vel` is inside the params' `pose_lock_deadband`, cut where the target moves.
//!   A segment is measured from [`HOLD_SETTLE_S`] after its start (as the hold scenarios are): RMS and
//!   max position error and RMS attitude error against the target, by
//!   [`guppy_sim::scenario::pose_errors`].
//! - **steps**: a `/cmd_vel` from rest (every axis zero) to a non-zero value on one axis, held
//!   for at least [`MIN_STEP_S`]; rise time, overshoot and steady-state error of the odometry's
//!   body velocity on that axis until the command next changes, by
//!   [`guppy_sim::scenario::step_metrics`].
//! - **saturation**: the `/sim/motor_forces/m_i` rows with a motor within
//!   [`SATURATION_TOLERANCE`] of the span of its bound (the params' motor bounds).
//! - **odometry gaps**: consecutive odometry stamps further apart than 1.5 median periods.
//! - **state changes**: the node's `/state` (`guppy_msgs/msg/State`), if recorded: its first
//!   value and every change.
//! - **thruster faults**: guppy-control's fault detector over the recorded motor forces and
//!   odometry (`faults`), with the time, motor and estimated loss of each detection.
//!
//! The metrics are those of the recorded odometry (what the vehicle believed), not the truth:
//! its noise adds to the hold errors and to the overshoot, and a drift of the odometry the
//! controller follows is not seen. Time is the odometry's header stamp (the time the state
//! refers to; the log time when the stamp is zero), and the log time of the other topics, in
//! seconds from the recording's first used message.

use guppy_bag::{Recording, Stamped};
use guppy_control::VehicleState;
use guppy_control::params::ChassisControllerParams;
use guppy_control::station_keeping::Pose;
use guppy_msgs::topics;
use guppy_sim::scenario::{Metric, SETTLE_S, Sample, Trace, pose_errors, step_metrics};
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};

mod faults;
mod output;
mod segments;

pub use output::{AnalyzedSection, MAX_LISTED_LINES, MAX_LISTED_SEGMENTS};
pub use segments::{AXIS_NAMES, HoldSegment, StepSegment};

/// The node's vehicle state topic.
pub const STATE_TOPIC: &str = guppy_msgs::topics::STATE_TOPIC;

/// Shortest step analysed (s): the steady-state error is the mean of the step's last 3 s.
pub const MIN_STEP_S: f64 = 4.0;
/// A motor force within this fraction of its bound span of a bound is saturated.
pub const SATURATION_TOLERANCE: f64 = 1e-3;
/// Shortest hold measured after its settling time (s); shorter segments are only counted.
pub const MIN_HOLD_MEASURED_S: f64 = 1.0;

/// Why a recording cannot be analysed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnalyzeError {
    /// The odometry topic holds no usable message.
    #[error("no usable nav_msgs/Odometry on {topic} ({skipped} unusable)")]
    NoOdometry {
        /// The topic.
        topic: String,
        /// Messages on it that could not be used.
        skipped: u64,
    },
    /// The params give motor bounds of another count than the recording's motor topics.
    #[error("the recording has motor force topics up to m_{highest}, the params {motors} motors")]
    MotorCount {
        /// Highest motor index recorded.
        highest: usize,
        /// Motors in the params.
        motors: usize,
    },
}

/// What the analysis needs from the controller's params.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyzeSettings {
    /// Per axis `[x, y, z, roll, pitch, yaw]` deadband (m/s, rad/s) under which an axis holds.
    pub deadband: Vector6<f64>,
    /// Lower thrust bound per motor (N).
    pub lower: Vec<f64>,
    /// Upper thrust bound per motor (N).
    pub upper: Vec<f64>,
    /// Where they came from (a params file, a built-in vehicle), for the report.
    pub source: String,
    /// The vehicle the thruster fault detector runs for (its geometry and model figures);
    /// `None`: no fault detection.
    pub fault_params: Option<ChassisControllerParams>,
}

impl AnalyzeSettings {
    /// From controller params, `source` naming them.
    pub fn from_params(params: &ChassisControllerParams, source: &str) -> Self {
        Self {
            deadband: params.pose_lock_deadband,
            lower: params.motor_lower_bounds.iter().copied().collect(),
            upper: params.motor_upper_bounds.iter().copied().collect(),
            source: source.to_owned(),
            fault_params: Some(params.clone()),
        }
    }
}

/// One odometry sample, time in s from the recording's start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometrySample {
    /// Time (s).
    pub t: f64,
    /// Position, world ENU (m).
    pub position: Vector3<f64>,
    /// Attitude, world <- body.
    pub orientation: UnitQuaternion<f64>,
    /// Body twist (m/s, rad/s).
    pub twist: Vector6<f64>,
}

/// Saturation of the allocated thrusts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saturation {
    /// Rows of motor forces (one per m_0 message with every motor known).
    pub rows: usize,
    /// Rows with a motor at a bound.
    pub saturated: usize,
}

/// An interval without odometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gap {
    /// Last stamp before it (s).
    pub from_s: f64,
    /// Its length (s).
    pub length_s: f64,
}

/// A vehicle state in force from a time on.
#[derive(Clone, Debug, PartialEq)]
pub struct StateChange {
    /// When it was logged (s).
    pub t: f64,
    /// Its name (`HOLDING`, `DISABLED`, ...), or `unknown (N)` for a code the node never sends.
    pub state: String,
}

/// The analysis of one recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// The recording's start on its own clock (ns); every time is in s from it.
    pub start_ns: u64,
    /// The odometry used.
    pub odometry: Vec<OdometrySample>,
    /// Its median period (s).
    pub odometry_period_s: f64,
    /// Hold segments long enough to measure, in time order.
    pub holds: Vec<HoldSegment>,
    /// Hold segments too short to measure (a target that moves, a hold under
    /// [`HOLD_SETTLE_S`] + [`MIN_HOLD_MEASURED_S`]).
    pub short_holds: usize,
    /// Steps, in time order.
    pub steps: Vec<StepSegment>,
    /// Saturation (None without motor forces).
    pub saturation: Option<Saturation>,
    /// Odometry gaps.
    pub gaps: Vec<Gap>,
    /// The recorded `/state`: its first value and every change (empty if not recorded).
    pub states: Vec<StateChange>,
    /// Messages not used, one line per topic and reason.
    pub unused: Vec<String>,
    /// Where the file ended early, if it did.
    pub damage: Option<String>,
    /// Where the deadband and bounds came from.
    pub settings_source: String,
    /// The recording resampled at the odometry's times, for the report.
    pub trace: Trace,
}

/// The recorded topics as time series (s from `start_ns`).
pub(crate) struct Series {
    pub(crate) odometry: Vec<OdometrySample>,
    pub(crate) cmd: Vec<(f64, Vector6<f64>)>,
    pub(crate) targets: Vec<(f64, Pose)>,
    pub(crate) motors: Vec<Vec<(f64, f64)>>,
    pub(crate) desired: Vec<(f64, Vector6<f64>)>,
    pub(crate) achieved: Vec<(f64, Vector6<f64>)>,
}

fn ns_of_odometry(o: &Stamped<guppy_msgs::nav_msgs::Odometry>) -> u64 {
    u64::try_from(o.message.header.stamp.as_nanos())
        .ok()
        .filter(|&ns| ns > 0)
        .unwrap_or(o.log_time_ns)
}

fn seconds(ns: u64, start_ns: u64) -> f64 {
    ns.saturating_sub(start_ns) as f64 * 1e-9
}

fn finite6(v: &Vector6<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// A ROS quaternion `(x, y, z, w)` normalised, or None if it is not finite or near zero.
fn unit_quaternion(q: &guppy_msgs::geometry_msgs::Quaternion) -> Option<UnitQuaternion<f64>> {
    let q = Quaternion::new(q.w, q.x, q.y, q.z);
    let norm = q.norm();
    (norm.is_finite() && norm > 1e-6).then(|| UnitQuaternion::new_normalize(q))
}

/// Counts unusable messages per topic: `topic: N messages not used: reason`.
#[derive(Default)]
struct Unused(std::collections::BTreeMap<String, (u64, &'static str)>);

impl Unused {
    fn add(&mut self, topic: &str, reason: &'static str) {
        self.0.entry(topic.to_owned()).or_insert((0, reason)).0 += 1;
    }

    fn lines(&self) -> Vec<String> {
        self.0
            .iter()
            .map(|(topic, (n, reason))| format!("{topic}: {n} messages not used: {reason}"))
            .collect()
    }

    fn count(&self, topic: &str) -> u64 {
        self.0.get(topic).map_or(0, |(n, _)| *n)
    }
}

fn odometry_series(
    recording: &Recording,
    topic: &str,
    start_ns: u64,
    unused: &mut Unused,
) -> Vec<OdometrySample> {
    let mut out = Vec::new();
    for o in recording.odometry(topic) {
        let pose = &o.message.pose.pose;
        let position = Vector3::new(pose.position.x, pose.position.y, pose.position.z);
        let twist = Vector6::from(&o.message.twist.twist);
        let orientation = unit_quaternion(&pose.orientation);
        match orientation {
            Some(q) if position.iter().all(|x| x.is_finite()) && finite6(&twist) => {
                out.push(OdometrySample {
                    t: seconds(ns_of_odometry(o), start_ns),
                    position,
                    orientation: q,
                    twist,
                });
            }
            _ => unused.add(topic, "non-finite values or a zero quaternion"),
        }
    }
    out.sort_by(|a, b| a.t.total_cmp(&b.t));
    out
}

/// The earliest time of the topics used (ns).
fn start_of(recording: &Recording, odom_topic: &str) -> u64 {
    let odometry = recording.odometry(odom_topic).iter().map(ns_of_odometry);
    let cmd = recording
        .twist(topics::CMD_VEL_TOPIC)
        .iter()
        .map(|m| m.log_time_ns);
    odometry.chain(cmd).min().unwrap_or(0)
}

fn hold_target_topic() -> String {
    format!(
        "/{}/{}",
        topics::DEFAULT_NODE_NAME,
        topics::HOLD_TARGET_TOPIC
    )
}

fn wrench_topic(name: &str) -> String {
    format!("/{}/{name}", topics::DEFAULT_NODE_NAME)
}

/// Time-ordered (s from `start_ns`) values of one topic's messages, those `value` refuses
/// counted as unused with `reason`.
fn series_from<M, V>(
    messages: &[Stamped<M>],
    topic: &str,
    start_ns: u64,
    unused: &mut Unused,
    reason: &'static str,
    value: impl Fn(&M) -> Option<V>,
) -> Vec<(f64, V)> {
    let mut out = Vec::with_capacity(messages.len());
    for m in messages {
        match value(&m.message) {
            Some(v) => out.push((seconds(m.log_time_ns, start_ns), v)),
            None => unused.add(topic, reason),
        }
    }
    // Log times of a rosbag are in receive order, nearly always time order: make it so.
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

fn finite_twist(t: &guppy_msgs::geometry_msgs::Twist) -> Option<Vector6<f64>> {
    Some(Vector6::from(t)).filter(finite6)
}

fn finite_wrench(m: &guppy_msgs::geometry_msgs::WrenchStamped) -> Option<Vector6<f64>> {
    let w = &m.wrench;
    Some(Vector6::new(
        w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
    ))
    .filter(finite6)
}

fn finite_pose(m: &guppy_msgs::geometry_msgs::PoseStamped) -> Option<Pose> {
    let p = &m.pose;
    let position = Vector3::new(p.position.x, p.position.y, p.position.z);
    let orientation = unit_quaternion(&p.orientation)?;
    position.iter().all(|x| x.is_finite()).then_some(Pose {
        position,
        orientation,
    })
}

fn series_of(
    recording: &Recording,
    odom_topic: &str,
    motors: usize,
    unused: &mut Unused,
) -> Series {
    let start_ns = start_of(recording, odom_topic);
    let cmd_topic = topics::CMD_VEL_TOPIC;
    let cmd = recording.twist(cmd_topic);
    let target_topic = hold_target_topic();
    let targets = recording.pose_stamped(&target_topic);
    let motors = (0..motors)
        .map(|i| {
            let topic = format!("{}{i}", topics::MOTOR_FORCE_PREFIX);
            let forces = recording.float32(&topic);
            let finite = |f: &guppy_msgs::std_msgs::Float32| {
                Some(f64::from(f.data)).filter(|v| v.is_finite())
            };
            series_from(forces, &topic, start_ns, unused, "non-finite value", finite)
        })
        .collect();
    let mut wrenches = |name: &str| {
        let topic = wrench_topic(name);
        let messages = recording.wrench_stamped(&topic);
        series_from(
            messages,
            &topic,
            start_ns,
            unused,
            "non-finite values",
            finite_wrench,
        )
    };
    let desired = wrenches(topics::WRENCH_DESIRED_TOPIC);
    let achieved = wrenches(topics::WRENCH_ACHIEVED_TOPIC);
    let zero_quaternion = "non-finite values or a zero quaternion";
    Series {
        odometry: odometry_series(recording, odom_topic, start_ns, unused),
        cmd: series_from(
            cmd,
            cmd_topic,
            start_ns,
            unused,
            "non-finite values",
            finite_twist,
        ),
        targets: series_from(
            targets,
            &target_topic,
            start_ns,
            unused,
            zero_quaternion,
            finite_pose,
        ),
        motors,
        desired,
        achieved,
    }
}

/// The highest motor index with a force topic in the recording.
fn highest_motor(recording: &Recording) -> Option<usize> {
    recording
        .topics
        .keys()
        .filter_map(|t| t.strip_prefix(topics::MOTOR_FORCE_PREFIX))
        .filter_map(|i| i.parse::<usize>().ok())
        .max()
}

/// Analyses `recording` (odometry on `odom_topic`) with the deadband and motor bounds of
/// `settings`.
pub fn analyze(
    recording: &Recording,
    odom_topic: &str,
    settings: &AnalyzeSettings,
) -> Result<Analysis, AnalyzeError> {
    let motors = settings.lower.len().min(settings.upper.len());
    if let Some(highest) = highest_motor(recording).filter(|&h| h >= motors) {
        return Err(AnalyzeError::MotorCount { highest, motors });
    }
    let mut unused = Unused::default();
    let series = series_of(recording, odom_topic, motors, &mut unused);
    if series.odometry.is_empty() {
        let skipped = recording.skipped.get(odom_topic).map_or(0, |s| s.count);
        return Err(AnalyzeError::NoOdometry {
            topic: odom_topic.to_owned(),
            skipped: skipped + unused.count(odom_topic),
        });
    }
    let period = median_period(&series.odometry);
    let (holds, short_holds) = segments::holds(&series, settings, period);
    let steps = segments::steps(&series);
    let saturation = saturation(&series, settings);
    let mut trace = segments::trace(&series, settings, period);
    trace.detections = settings
        .fault_params
        .as_ref()
        .map(|params| faults::detect(&series, settings, params))
        .unwrap_or_default();
    let mut lines = recording.skipped_lines();
    lines.extend(unused.lines());
    Ok(Analysis {
        start_ns: start_of(recording, odom_topic),
        gaps: gaps(&series.odometry, period),
        states: state_changes(recording, start_of(recording, odom_topic)),
        odometry_period_s: period,
        odometry: series.odometry,
        holds,
        short_holds,
        steps,
        saturation,
        unused: lines,
        damage: recording.damage.clone(),
        settings_source: settings.source.clone(),
        trace,
    })
}

fn state_changes(recording: &Recording, start_ns: u64) -> Vec<StateChange> {
    let mut out: Vec<(f64, u8)> = Vec::new();
    let mut states: Vec<(u64, u8)> = recording
        .state(STATE_TOPIC)
        .iter()
        .map(|m| (m.log_time_ns, m.message.state))
        .collect();
    states.sort_by_key(|(t, _)| *t);
    for (t, code) in states {
        if out.last().is_none_or(|(_, last)| *last != code) {
            out.push((seconds(t, start_ns), code));
        }
    }
    out.into_iter()
        .map(|(t, code)| StateChange {
            t,
            state: VehicleState::from_u8(code)
                .map_or_else(|| format!("unknown ({code})"), |s| s.name().to_owned()),
        })
        .collect()
}

/// The median interval between odometry stamps (s); 0.02 with fewer than two samples.
fn median_period(odometry: &[OdometrySample]) -> f64 {
    let mut periods: Vec<f64> = odometry
        .windows(2)
        .map(|w| w[1].t - w[0].t)
        .filter(|d| *d > 0.0)
        .collect();
    if periods.is_empty() {
        return 0.02;
    }
    periods.sort_by(f64::total_cmp);
    periods[periods.len() / 2]
}

fn gaps(odometry: &[OdometrySample], period: f64) -> Vec<Gap> {
    odometry
        .windows(2)
        .filter(|w| w[1].t - w[0].t > 1.5 * period)
        .map(|w| Gap {
            from_s: w[0].t,
            length_s: w[1].t - w[0].t,
        })
        .collect()
}

/// Whether a row of motor forces has one at a bound.
pub(crate) fn row_saturated(forces: &[f64], settings: &AnalyzeSettings) -> bool {
    forces.iter().enumerate().any(|(i, f)| {
        let (lo, hi) = (settings.lower[i], settings.upper[i]);
        let tolerance = SATURATION_TOLERANCE * (hi - lo).abs().max(1e-9);
        *f <= lo + tolerance || *f >= hi - tolerance
    })
}

fn saturation(series: &Series, settings: &AnalyzeSettings) -> Option<Saturation> {
    let rows = series.motors.iter().map(Vec::len).min()?;
    if rows == 0 {
        return None;
    }
    let saturated = (0..rows)
        .filter(|&k| {
            let row: Vec<f64> = series.motors.iter().map(|m| m[k].1).collect();
            row_saturated(&row, settings)
        })
        .count();
    Some(Saturation { rows, saturated })
}

impl Analysis {
    /// The metrics of the whole recording: saturation, odometry, counts.
    pub fn summary_metrics(&self) -> Vec<Metric> {
        let mut metrics = vec![
            Metric::reported("odometry_samples", self.odometry.len() as f64),
            Metric::reported("odometry_period_s", self.odometry_period_s),
            Metric::reported("odometry_gaps", self.gaps.len() as f64),
            Metric::reported(
                "longest_odometry_gap_s",
                self.gaps.iter().map(|g| g.length_s).fold(0.0, f64::max),
            ),
            Metric::reported("hold_segments", self.holds.len() as f64),
            Metric::reported("short_hold_segments", self.short_holds as f64),
            Metric::reported("steps", self.steps.len() as f64),
            Metric::reported("state_changes", self.states.len().saturating_sub(1) as f64),
        ];
        metrics.push(Metric::reported(
            "fault_detections",
            self.trace.detections.len() as f64,
        ));
        for (k, (t, d)) in self
            .trace
            .detections
            .iter()
            .enumerate()
            .take(MAX_LISTED_LINES)
        {
            metrics.push(Metric::reported(format!("fault_{k}_at_s"), *t));
            metrics.push(Metric::reported(format!("fault_{k}_motor"), d.motor as f64));
            metrics.push(Metric::reported(
                format!("fault_{k}_loss_fraction"),
                d.loss_fraction,
            ));
        }
        if let Some(s) = self.saturation {
            metrics.push(Metric::reported("motor_force_rows", s.rows as f64));
            metrics.push(Metric::reported(
                "saturated_fraction",
                s.saturated as f64 / s.rows as f64,
            ));
        }
        metrics
    }
}

/// A trace sample with nothing known but the time and the odometry.
pub(crate) fn bare_sample(o: &OdometrySample, motors: usize) -> Sample {
    let (r, p, y) = o.orientation.euler_angles();
    Sample {
        t: o.t,
        position: o.position,
        rpy_deg: Vector3::new(r, p, y).map(f64::to_degrees),
        target_position: Vector3::repeat(f64::NAN),
        target_rpy_deg: Vector3::repeat(f64::NAN),
        hold_target: None,
        twist: o.twist,
        command: Vector6::repeat(f64::NAN),
        thrust: vec![f64::NAN; motors],
        applied_thrust: vec![f64::NAN; motors],
        saturated: false,
        desired_wrench: Vector6::repeat(f64::NAN),
        achieved_wrench: Vector6::repeat(f64::NAN),
        measured: None,
        state: VehicleState::Startup,
        active: false,
    }
}

/// Errors of a hold's poses, as the hold scenarios measure them.
pub(crate) fn hold_metrics(
    poses: &[(Vector3<f64>, UnitQuaternion<f64>)],
    target: &Pose,
) -> (f64, f64, f64) {
    pose_errors(poses, target)
}

/// A step's metrics, as the steps scenario measures them.
pub(crate) fn step_of(
    odometry: &[OdometrySample],
    axis: usize,
    start_s: f64,
    end_s: f64,
    value: f64,
) -> (f64, f64, f64) {
    step_metrics(
        odometry.iter().map(|o| (o.t, o.twist[axis])),
        start_s,
        end_s,
        value,
    )
}

/// The hold scenarios' settling time, skipped at the start of every hold segment (s).
pub const HOLD_SETTLE_S: f64 = SETTLE_S;
