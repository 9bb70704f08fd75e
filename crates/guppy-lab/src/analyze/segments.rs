//! Finding the hold segments and steps of a recording, and resampling it as a trace.

use super::{AnalyzeSettings, HOLD_SETTLE_S, MIN_HOLD_MEASURED_S, MIN_STEP_S, Series};
use guppy_control::station_keeping::Pose;
use guppy_sim::scenario::Trace;
use nalgebra::{UnitQuaternion, Vector3, Vector6};

/// Axis names as the steps scenario names its metrics.
pub const AXIS_NAMES: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

/// A target moving less than this (m, rad) is the same target.
const SAME_TARGET: f64 = 1e-3;
/// A command component at most this (m/s, rad/s) is zero.
const ZERO_COMMAND: f64 = 1e-9;

/// A stretch of station keeping on one target.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldSegment {
    /// First odometry sample in it (s).
    pub start_s: f64,
    /// Last odometry sample in it (s).
    pub end_s: f64,
    /// The hold target (world).
    pub target: Pose,
    /// Odometry samples measured (from `start_s` + the settling time on).
    pub samples: usize,
    /// RMS and max position error (m), RMS attitude error (deg).
    pub errors: (f64, f64, f64),
}

/// A velocity step from rest on one axis.
#[derive(Clone, Debug, PartialEq)]
pub struct StepSegment {
    /// Body axis (0..6: u, v, w, p, q, r).
    pub axis: usize,
    /// Commanded value (m/s or rad/s).
    pub value: f64,
    /// When it was commanded (s).
    pub start_s: f64,
    /// When the command next changed, or the last command (s).
    pub end_s: f64,
    /// Rise time 10-90 % (s), overshoot (%), steady-state error (%).
    pub metrics: (f64, f64, f64),
}

impl StepSegment {
    /// `surge`, `sway`, `heave`, `roll`, `pitch` or `yaw`.
    pub fn axis_name(&self) -> &'static str {
        AXIS_NAMES[self.axis]
    }
}

/// The index of the last `(t, _)` at or before `t` in time-ordered `items`, from `cursor` on.
fn advance<T>(items: &[(f64, T)], cursor: &mut usize, t: f64) -> Option<usize> {
    while *cursor < items.len() && items[*cursor].0 <= t {
        *cursor += 1;
    }
    cursor.checked_sub(1)
}

/// The median interval of time-ordered stamps (s), or `fallback` with fewer than two.
fn median_interval(times: impl Iterator<Item = f64>, fallback: f64) -> f64 {
    let times: Vec<f64> = times.collect();
    let mut d: Vec<f64> = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if d.is_empty() {
        return fallback;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

/// The latest hold target at each odometry sample, None when none is in force: silence for
/// more than three publishing periods (and three odometry periods) means no hold.
fn targets_at(series: &Series, period: f64) -> Vec<Option<Pose>> {
    let interval = median_interval(series.targets.iter().map(|(t, _)| *t), period);
    let max_age = 3.0 * interval.max(period);
    let mut cursor = 0;
    series
        .odometry
        .iter()
        .map(|o| {
            let i = advance(&series.targets, &mut cursor, o.t)?;
            let (t, pose) = series.targets[i];
            (o.t - t <= max_age).then_some(pose)
        })
        .collect()
}

/// The latest command at each odometry sample (zero before the first).
fn commands_at(series: &Series) -> Vec<Vector6<f64>> {
    let mut cursor = 0;
    series
        .odometry
        .iter()
        .map(|o| {
            advance(&series.cmd, &mut cursor, o.t).map_or(Vector6::zeros(), |i| series.cmd[i].1)
        })
        .collect()
}

fn same_target(a: &Pose, b: &Pose) -> bool {
    (a.position - b.position).norm() < SAME_TARGET
        && a.orientation.angle_to(&b.orientation) < SAME_TARGET
}

/// The hold segments (see the module docs of [`crate::analyze`]) long enough to measure (at
/// least [`MIN_HOLD_MEASURED_S`] after the settling time), and how many were shorter.
pub(crate) fn holds(
    series: &Series,
    settings: &AnalyzeSettings,
    period: f64,
) -> (Vec<HoldSegment>, usize) {
    let targets = targets_at(series, period);
    let commands = commands_at(series);
    let mut runs: Vec<(Pose, Vec<usize>)> = Vec::new();
    let mut open = false;
    for (k, (target, cmd)) in targets.iter().zip(&commands).enumerate() {
        let inside = cmd
            .iter()
            .zip(settings.deadband.iter())
            .all(|(c, d)| c.abs() <= *d);
        let Some(target) = target.filter(|_| inside) else {
            open = false;
            continue;
        };
        match runs.last_mut() {
            Some((last, members)) if open && same_target(last, &target) => members.push(k),
            _ => runs.push((target, vec![k])),
        }
        open = true;
    }
    let all = runs.len();
    let measured: Vec<HoldSegment> = runs
        .into_iter()
        .filter_map(|(target, members)| measure_hold(series, target, &members))
        .collect();
    let short = all - measured.len();
    (measured, short)
}

fn measure_hold(series: &Series, target: Pose, members: &[usize]) -> Option<HoldSegment> {
    let odometry = &series.odometry;
    let start_s = odometry[members[0]].t;
    let end_s = odometry[members[members.len() - 1]].t;
    let from_s = start_s + HOLD_SETTLE_S;
    let poses: Vec<(Vector3<f64>, UnitQuaternion<f64>)> = members
        .iter()
        .map(|&k| &odometry[k])
        .filter(|o| o.t >= from_s)
        .map(|o| (o.position, o.orientation))
        .collect();
    if end_s - from_s < MIN_HOLD_MEASURED_S {
        return None;
    }
    Some(HoldSegment {
        start_s,
        end_s,
        target,
        samples: poses.len(),
        errors: super::hold_metrics(&poses, &target),
    })
}

/// The command's changes: (time, new value), the first command included.
fn changes(cmd: &[(f64, Vector6<f64>)]) -> Vec<(f64, Vector6<f64>)> {
    let mut out: Vec<(f64, Vector6<f64>)> = Vec::new();
    for (t, v) in cmd {
        let changed = out
            .last()
            .is_none_or(|(_, last)| (last - v).amax() > ZERO_COMMAND);
        if changed {
            out.push((*t, *v));
        }
    }
    out
}

/// The steps from rest (see the module docs of [`crate::analyze`]).
pub(crate) fn steps(series: &Series) -> Vec<StepSegment> {
    let changes = changes(&series.cmd);
    let last_s = series.cmd.last().map_or(0.0, |(t, _)| *t);
    let mut out = Vec::new();
    for (k, (start_s, value)) in changes.iter().enumerate() {
        let from_rest = k == 0 || changes[k - 1].1.amax() <= ZERO_COMMAND;
        let moving: Vec<usize> = (0..6).filter(|&i| value[i].abs() > ZERO_COMMAND).collect();
        let end_s = changes.get(k + 1).map_or(last_s, |(t, _)| *t);
        let [axis] = moving[..] else { continue };
        if !from_rest || end_s - start_s < MIN_STEP_S {
            continue;
        }
        out.push(StepSegment {
            axis,
            value: value[axis],
            start_s: *start_s,
            end_s,
            metrics: super::step_of(&series.odometry, axis, *start_s, end_s, value[axis]),
        });
    }
    out
}

/// The recording at the odometry's times: odometry, and the latest command, hold target in
/// force, motor forces and wrenches.
pub(crate) fn trace(series: &Series, settings: &AnalyzeSettings, period: f64) -> Trace {
    let motors = series.motors.len();
    let targets = targets_at(series, period);
    let commands = commands_at(series);
    let mut motor_cursors = vec![0; motors];
    let (mut desired, mut achieved) = (0, 0);
    let mut samples = Vec::with_capacity(series.odometry.len());
    for (k, o) in series.odometry.iter().enumerate() {
        let mut s = super::bare_sample(o, motors);
        s.command = commands[k];
        if let Some(target) = targets[k] {
            let (r, p, y) = target.orientation.euler_angles();
            s.target_position = target.position;
            s.target_rpy_deg = Vector3::new(r, p, y).map(f64::to_degrees);
            s.hold_target = Some(target);
        }
        for (m, forces) in series.motors.iter().enumerate() {
            if let Some(i) = advance(forces, &mut motor_cursors[m], o.t) {
                s.thrust[m] = forces[i].1;
            }
        }
        if let Some(i) = advance(&series.desired, &mut desired, o.t) {
            s.desired_wrench = series.desired[i].1;
        }
        if let Some(i) = advance(&series.achieved, &mut achieved, o.t) {
            s.achieved_wrench = series.achieved[i].1;
        }
        s.saturated =
            s.thrust.iter().all(|f| f.is_finite()) && super::row_saturated(&s.thrust, settings);
        s.active = s.hold_target.is_some() || s.thrust.iter().any(|f| *f != 0.0 && f.is_finite());
        samples.push(s);
    }
    Trace {
        label: "recording".to_owned(),
        samples,
        odometry: Vec::new(),
        lower: settings.lower[..motors].to_vec(),
        upper: settings.upper[..motors].to_vec(),
        detections: Vec::new(),
    }
}
