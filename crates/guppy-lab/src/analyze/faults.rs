//! The thruster fault detector (guppy-control's `fault`) run over a recording: the recorded
//! motor forces (`/sim/motor_forces/m_i`, the thrusts the controller allocated) held from each
//! row to the next, the odometry as the vehicle's tick read it. The recording has no shaped
//! reference, so a `/cmd_vel` change or a new hold target stands for the controller's
//! manoeuvre; the detected motor is not disabled (the recording goes on as it was), so after
//! a detection the detector rests and may name the motor again.

use guppy_control::controller::Odometry;
use guppy_control::fault::{Detection, FaultDetector};
use guppy_control::params::ChassisControllerParams;

use super::{AnalyzeSettings, OdometrySample, Series, row_saturated};

/// Every detection in `series` (time s from the recording's start, the detection), for the
/// vehicle of `params`; none without motor forces.
pub(crate) fn detect(
    series: &Series,
    settings: &AnalyzeSettings,
    params: &ChassisControllerParams,
) -> Vec<(f64, Detection)> {
    let Ok(mut detector) = FaultDetector::from_params(params) else {
        return Vec::new();
    };
    let motors = params.motor_count();
    if series.motors.len() != motors || series.motors.iter().any(Vec::is_empty) {
        return Vec::new();
    }
    let settle_s = detector
        .settings()
        .settle_s
        .max(detector.settings().target_settle_s);
    let mut found = Vec::new();
    let mut previous: Option<&OdometrySample> = None;
    let disabled = vec![false; motors];
    for sample in &series.odometry {
        if let Some(before) = previous {
            let dt = sample.t - before.t;
            if !(dt > 0.0 && dt <= 0.25) {
                detector.reset();
            } else {
                let thrust = thrust_at(series, before.t);
                detector.advance(&thrust, &odometry_of(before), dt);
            }
        }
        previous = Some(sample);
        let thrust = thrust_at(series, sample.t);
        let saturated: Vec<bool> = (0..motors)
            .map(|i| {
                let mut row = vec![0.0; motors];
                row[i] = thrust[i];
                row_saturated(&row, settings)
            })
            .collect();
        let manoeuvre = changed_within(series, sample.t, settle_s);
        let now_ns = (sample.t * 1e9).round().max(0.0) as u64;
        let odometry = odometry_of(sample);
        if let Some(d) = detector.sample(now_ns, &odometry, manoeuvre, &saturated, &disabled) {
            found.push((sample.t, d));
        }
    }
    found
}

fn odometry_of(sample: &OdometrySample) -> Odometry {
    Odometry {
        position: sample.position,
        orientation: *sample.orientation.quaternion(),
        twist: sample.twist,
    }
}

/// Each motor's latest recorded force at or before `t` (N; 0 before its first).
fn thrust_at(series: &Series, t: f64) -> Vec<f64> {
    series
        .motors
        .iter()
        .map(|rows| {
            let k = rows.partition_point(|(at, _)| *at <= t);
            if k == 0 { 0.0 } else { rows[k - 1].1 }
        })
        .collect()
}

/// Whether `/cmd_vel` changed or a new hold target came within `window_s` before `t`.
fn changed_within(series: &Series, t: f64, window_s: f64) -> bool {
    let recent = |at: f64| at <= t && at > t - window_s;
    let cmd_changed = series
        .cmd
        .windows(2)
        .any(|w| recent(w[1].0) && w[1].1 != w[0].1);
    let target_moved = series.targets.windows(2).any(|w| {
        recent(w[1].0) && (w[1].1.position - w[0].1.position).amax() > 0.05
            || recent(w[1].0) && w[1].1.orientation.angle_to(&w[0].1.orientation) > 0.05
    });
    cmd_changed || target_moved
}
