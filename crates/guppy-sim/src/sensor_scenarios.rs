//! The scenarios of control from the IMU and the pressure sensor ([`crate::sensors`]), both
//! sensors switched on whatever the vehicle file says:
//! - `imu-depth`: no odometry at all. Hold 30 s (depth, heading, roll and pitch RMS), a 90 deg
//!   heading step and a 0.5 m depth step (RELATIVE hold requests; overshoot), then 0.3 m/s of
//!   surge from feed-forward alone (steady-state speed error);
//! - `odometry-dropout`: the square with odometry out for 10 s in its middle: thrust stays on,
//!   depth and heading through the gap, the square's thresholds after it.
//!
//! Metrics use the true state. Without odometry the hold target lives in the sensors' frames,
//! so the references are the vehicle's own true depth and heading when each hold began.

use nalgebra::{UnitQuaternion, Vector3, Vector6};

use crate::scenario::{
    ClosedLoop, Metric, Outcome, SETTLE_S, Sample, Setup, Threshold, Trace, distance_to_segment,
    global, max, pose, rms,
};
use crate::{SimConfig, SimError};
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};

/// `imu-depth`'s thresholds: depth RMS (m), heading RMS (deg), roll/pitch RMS (deg), heading
/// step overshoot (%), depth step overshoot (%), feed-forward surge speed error (%).
pub const IMU_DEPTH_THRESHOLDS: [Threshold; 6] = [
    Threshold::AtMost(0.03),
    Threshold::AtMost(1.0),
    Threshold::AtMost(1.0),
    Threshold::AtMost(10.0),
    Threshold::AtMost(10.0),
    Threshold::AtMost(15.0),
];

/// `odometry-dropout`'s thresholds through the gap: least fraction of ticks driven, largest
/// depth deviation (m), largest heading deviation (deg).
pub const DROPOUT_GAP_THRESHOLDS: [Threshold; 3] = [
    Threshold::AtLeast(1.0),
    Threshold::AtMost(0.05),
    Threshold::AtMost(2.0),
];

/// The metric the robustness run reports without judging it (the issue judges the
/// feed-forward speed on the nominal model only).
pub const FEED_FORWARD_METRIC: &str = "surge_feed_forward_error_pct";

/// `config` with the IMU and the pressure sensor on.
pub(crate) fn with_imu_and_pressure(config: &SimConfig) -> SimConfig {
    let mut config = config.clone();
    config.sensors.imu.enabled = true;
    config.sensors.pressure.enabled = true;
    config
}

fn yaw_deg(s: &Sample) -> f64 {
    s.rpy_deg.z
}

fn wrap_deg(angle: f64) -> f64 {
    (angle + 180.0).rem_euclid(360.0) - 180.0
}

/// The samples in `[from_s, to_s)`.
fn window(trace: &Trace, from_s: f64, to_s: f64) -> impl Iterator<Item = &Sample> + Clone {
    trace
        .samples
        .iter()
        .filter(move |s| s.t >= from_s && s.t < to_s)
}

/// Overshoot (% of `step`) of `value` past `start + step` over `samples`, for either sign.
fn overshoot_pct<'a>(
    samples: impl Iterator<Item = &'a Sample>,
    value: impl Fn(&Sample) -> f64,
    start: f64,
    step: f64,
) -> f64 {
    let furthest = max(samples.map(|s| (value(s) - start) / step));
    (furthest - 1.0).max(0.0) * 100.0
}

fn relative(position: Vector3<f64>, yaw_deg: f64) -> HoldCommand {
    HoldCommand {
        kind: HoldType::Relative,
        pose: Pose {
            position,
            orientation: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_deg.to_radians()),
        },
    }
}

/// `imu-depth`: control from the IMU and the pressure sensor alone.
pub(crate) fn imu_depth(setup: &Setup) -> Result<Outcome, SimError> {
    let mut cl = setup.start_in(setup.params, &with_imu_and_pressure(setup.config))?;
    cl.set_odometry_outage(true);
    cl.run_until(SETTLE_S, |_, _| {})?;
    let hold_s = (SETTLE_S, SETTLE_S + 30.0);
    let (depth0, yaw0) = (cl.simulator().body().position_world_m.z, true_yaw_deg(&cl));
    cl.run_until(hold_s.1, |_, _| {})?;
    let heading_step = (hold_s.1, hold_s.1 + 15.0, true_yaw_deg(&cl));
    cl.request_hold(relative(Vector3::zeros(), 90.0));
    cl.run_until(heading_step.1, |_, _| {})?;
    let depth_step = (
        heading_step.1,
        heading_step.1 + 15.0,
        cl.simulator().body().position_world_m.z,
    );
    cl.request_hold(relative(Vector3::new(0.0, 0.0, -0.5), 0.0));
    cl.run_until(depth_step.1, |_, _| {})?;
    let surge = (depth_step.1, depth_step.1 + SURGE.1);
    cl.command = Vector6::new(SURGE.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    cl.run_until(surge.1, |_, _| {})?;
    cl.command = Vector6::zeros();
    let trace = cl.into_trace("imu-depth");

    let held = window(&trace, hold_s.0, hold_s.1);
    let depth_rms = rms(held.clone().map(|s| s.position.z - depth0));
    let heading_rms = rms(held.clone().map(|s| wrap_deg(yaw_deg(s) - yaw0)));
    let tilt_rms = rms(held.map(|s| s.rpy_deg.x.hypot(s.rpy_deg.y)));
    let heading_overshoot = overshoot_pct(
        window(&trace, heading_step.0, heading_step.1),
        |s| heading_step.2 + wrap_deg(yaw_deg(s) - heading_step.2),
        heading_step.2,
        90.0,
    );
    let depth_overshoot = overshoot_pct(
        window(&trace, depth_step.0, depth_step.1),
        |s| s.position.z,
        depth_step.2,
        -0.5,
    );
    let vehicle_error = surge_error_pct(&trace, surge.1);
    let nominal_error = nominal_surge_error_pct(setup)?;
    let t = IMU_DEPTH_THRESHOLDS;
    let metrics = vec![
        Metric::judged("depth_rms_m", depth_rms, t[0]),
        Metric::judged("heading_rms_deg", heading_rms, t[1]),
        Metric::judged("roll_pitch_rms_deg", tilt_rms, t[2]),
        Metric::judged("heading_step_overshoot_pct", heading_overshoot, t[3]),
        Metric::judged("depth_step_overshoot_pct", depth_overshoot, t[4]),
        Metric::judged(FEED_FORWARD_METRIC, nominal_error, t[5]),
        Metric::reported("surge_feed_forward_error_vehicle_pct", vehicle_error),
    ];
    Ok((metrics, vec![trace]))
}

/// The surge command of the feed-forward runs (m/s) and how long it is held (s).
const SURGE: (f64, f64) = (0.3, 20.0);

/// The mean true surge speed over the 5 s before `end_s`, as a % error from [`SURGE`].
fn surge_error_pct(trace: &Trace, end_s: f64) -> f64 {
    let tail = window(trace, end_s - 5.0, end_s);
    let speed = tail.clone().map(|s| s.twist[0]).sum::<f64>() / tail.count().max(1) as f64;
    (speed / SURGE.0 - 1.0).abs() * 100.0
}

/// The feed-forward surge on the nominal model: the vehicle with its surge damping replaced
/// by the controller's drag model (`drag_coefficients`, `drag_areas`, `drag_effect_matrix`,
/// `water_density`), so the speed error measures the feed-forward, not the drag model's
/// error against the vehicle file (reported apart: `guppy identify` fits the drag model).
fn nominal_surge_error_pct(setup: &Setup) -> Result<f64, SimError> {
    let p = setup.params;
    let mut config = with_imu_and_pressure(setup.config);
    let damping = &mut config.vehicle.linear_damping;
    damping.row_mut(0).fill(0.0);
    damping.column_mut(0).fill(0.0);
    config.vehicle.quadratic_damping[0] = p.drag_effect_matrix[(0, 0)]
        * 0.5
        * p.water_density
        * p.drag_coefficients[0]
        * p.drag_areas[0];
    let mut cl = setup.start_in(p, &config)?;
    cl.set_odometry_outage(true);
    cl.run_until(SETTLE_S, |_, _| {})?;
    cl.command = Vector6::new(SURGE.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    cl.run_until(SETTLE_S + SURGE.1, |_, _| {})?;
    let trace = cl.into_trace("imu-depth-nominal");
    Ok(surge_error_pct(&trace, SETTLE_S + SURGE.1))
}

fn true_yaw_deg(cl: &ClosedLoop) -> f64 {
    cl.simulator()
        .body()
        .orientation
        .euler_angles()
        .2
        .to_degrees()
}

/// Where the square's odometry gap starts, from the square's start (s), and how long it is.
pub const GAP: (f64, f64) = (26.0, 10.0);

/// `odometry-dropout`: the square with odometry out for 10 s in its middle.
pub(crate) fn odometry_dropout(setup: &Setup) -> Result<Outcome, SimError> {
    let mut cl = setup.start_in(setup.params, &with_imu_and_pressure(setup.config))?;
    cl.run_until(SETTLE_S, |_, _| {})?;
    let corners = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(2.0, 2.0, 0.0),
        Vector3::new(0.0, 2.0, 0.0),
        Vector3::new(0.0, 0.0, 0.0),
    ];
    let (per_side, interval_s) = (4, 4.0);
    let start = cl.time_s();
    let gap = (start + GAP.0, start + GAP.0 + GAP.1);
    let mut waypoint_time = start;
    for side in corners.windows(2) {
        for k in 1..=per_side {
            let point = side[0] + (side[1] - side[0]) * (k as f64 / per_side as f64);
            cl.request_hold(global(pose(point, 0.0, 0.0, 0.0)));
            waypoint_time += interval_s;
            run_with_gap(&mut cl, waypoint_time, gap)?;
        }
    }
    let last_issued = waypoint_time - interval_s;
    run_with_gap(&mut cl, waypoint_time + 15.0, gap)?;
    let trace = cl.into_trace("odometry-dropout");

    let in_gap: Vec<&Sample> = window(&trace, gap.0, gap.1).collect();
    let driven = in_gap.iter().filter(|s| s.active).count() as f64 / in_gap.len().max(1) as f64;
    let depth = max(in_gap.iter().map(|s| s.position.z.abs()));
    let heading = max(in_gap.iter().map(|s| wrap_deg(yaw_deg(s)).abs()));
    let cross_track = |p: &Vector3<f64>| {
        corners
            .windows(2)
            .map(|side| distance_to_segment(p, &side[0], &side[1]))
            .fold(f64::INFINITY, f64::min)
    };
    // The waypoints given in the gap could not be driven to (no position): the first leg
    // after it goes straight to the latest one, off the square; the thresholds apply from
    // the next waypoint on, and that leg is reported.
    let recovered_s = gap.1 + interval_s;
    let recovery = window(&trace, gap.1, recovered_s).map(|s| cross_track(&s.position));
    let after: Vec<&Sample> = trace
        .samples
        .iter()
        .filter(|s| s.t >= recovered_s)
        .collect();
    let errors = after.iter().map(|s| cross_track(&s.position));
    let completion = after
        .iter()
        .rev()
        .take_while(|s| s.position.norm() <= 0.10)
        .last()
        .filter(|s| s.t >= last_issued)
        .map_or(f64::INFINITY, |s| s.t - start);
    let g = DROPOUT_GAP_THRESHOLDS;
    let metrics = vec![
        Metric::judged("gap_driven_fraction", driven, g[0]),
        Metric::judged("gap_max_depth_error_m", depth, g[1]),
        Metric::judged("gap_max_heading_error_deg", heading, g[2]),
        Metric::judged(
            "after_max_cross_track_error_m",
            max(errors.clone()),
            Threshold::AtMost(0.25),
        ),
        Metric::judged(
            "after_rms_cross_track_error_m",
            rms(errors),
            Threshold::AtMost(0.10),
        ),
        Metric::judged("completion_time_s", completion, Threshold::AtMost(80.0)),
        Metric::reported("recovery_max_cross_track_error_m", max(recovery)),
    ];
    Ok((metrics, vec![trace]))
}

/// Runs to `until_s` with the odometry held back inside `gap` (s).
fn run_with_gap(cl: &mut ClosedLoop, until_s: f64, gap: (f64, f64)) -> Result<(), SimError> {
    while cl.time_s() < until_s - 1e-12 {
        let t = cl.time_s();
        cl.set_odometry_outage(t >= gap.0 && t < gap.1);
        cl.tick()?;
    }
    Ok(())
}
