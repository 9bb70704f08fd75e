//! Scenarios that exercise the supervisor and the CAN interface as the vehicle runs them:
//! odometry outages, the vehicle states with a cmd_vel publisher that stops, and the thruster
//! board's e-stop and heartbeat. Delays are measured from the event (the last odometry or
//! cmd_vel received, the board's frame) to the first tick at which every thrust is off: none
//! allocated and a zero in the board's last throttle frame for every motor.

use guppy_control::VehicleState;
use nalgebra::Vector3;

use crate::SimError;
use crate::closed_loop::ClosedLoop;
use crate::scenario::{
    Metric, Outcome, Sample, Setup, Threshold, Trace, cross_current, global, hold_when_driving,
    max, pose, rms,
};

/// Runs until `until_s`; the time of the first tick with every thrust off (s), if any.
fn first_thrust_off(cl: &mut ClosedLoop, until_s: f64) -> Result<Option<f64>, SimError> {
    let mut first = None;
    cl.run_until(until_s, |cl, d| {
        if first.is_none() && !d.active() && cl.thrust_off(d) {
            first = Some(cl.last_tick_s());
        }
    })?;
    Ok(first)
}

/// When control resumed after an interruption.
struct Resume {
    /// Time of the first driving tick (s).
    at_s: f64,
    /// Distance from the true position then to the new hold target (m).
    jump_m: f64,
}

/// Ticks until the controller drives again (at most until `until_s`).
fn resume(cl: &mut ClosedLoop, until_s: f64) -> Result<Option<Resume>, SimError> {
    while cl.time_s() < until_s {
        let d = cl.tick()?;
        if d.active() {
            let truth = cl.simulator().body().position_world_m;
            return Ok(Some(Resume {
                at_s: cl.last_tick_s(),
                jump_m: (truth - d.controller.hold_target.position).norm(),
            }));
        }
    }
    Ok(None)
}

fn seconds(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// RMS distance to the hold target over the samples in the windows `[from, to)`.
fn rms_hold_error(trace: &Trace, windows: &[(f64, f64)]) -> f64 {
    let inside = |s: &&Sample| windows.iter().any(|&(a, b)| s.t >= a && s.t < b);
    rms(trace
        .samples
        .iter()
        .filter(inside)
        .map(|s| (s.position - s.target_position).norm()))
}

/// "Within one tick" of `expected_s`, the tick being the control period.
fn one_tick_after(expected_s: f64, tick_s: f64) -> Threshold {
    Threshold::Between(expected_s, expected_s + tick_s)
}

/// Two odometry outages during a 40 s hold in the cross current.
pub(crate) fn dropout(setup: &Setup) -> Result<Outcome, SimError> {
    let timeout_s = seconds(setup.settings.supervisor.odom_timeout_ns);
    // The odometry-only vehicle: with an IMU the supervisor degrades instead (the
    // odometry-dropout scenario).
    let mut config = cross_current(setup.config);
    config.sensors.imu.enabled = false;
    let mut cl = setup.start_in(setup.params, &config)?;
    hold_when_driving(&mut cl, global(pose(Vector3::zeros(), 0.0, 0.0, 0.0)))?;
    let (mut delays, mut jumps, mut windows) = (Vec::new(), Vec::new(), Vec::new());
    for (start_s, length_s, next_s) in [(15.0, 1.0, 30.0), (30.0, 2.0, 40.0)] {
        cl.run_until(start_s, |_, _| {})?;
        cl.set_odometry_outage(true);
        let last_odometry_s = seconds(cl.odometry().received_ns);
        let off = first_thrust_off(&mut cl, start_s + length_s)?;
        delays.push(off.map_or(f64::INFINITY, |t| t - last_odometry_s));
        cl.set_odometry_outage(false);
        let back = resume(&mut cl, start_s + length_s + 1.0)?;
        jumps.push(back.as_ref().map_or(f64::INFINITY, |r| r.jump_m));
        windows.push((back.map_or(next_s, |r| r.at_s), next_s));
    }
    cl.run_until(40.0, |_, _| {})?;
    let trace = cl.into_trace("dropout");
    let metrics = vec![
        Metric::judged(
            "thrust_off_delay_s",
            max(delays.iter().copied()),
            one_tick_after(timeout_s, setup.tick_s()),
        ),
        Metric::reported("first_thrust_off_delay_s", delays[0]),
        Metric::judged(
            "resume_jump_m",
            max(jumps.iter().copied()),
            Threshold::AtMost(0.05),
        ),
        Metric::judged(
            "rms_position_error_m",
            rms_hold_error(&trace, &windows),
            Threshold::AtMost(0.05),
        ),
    ];
    Ok((metrics, vec![trace]))
}

/// Largest thrust allocated and largest throttle the board last received, over one tick.
fn largest_output(cl: &ClosedLoop, thrust: &[f64]) -> f64 {
    let throttles = &cl.simulator().thrusters().last_throttle;
    thrust
        .iter()
        .chain(throttles)
        .fold(0.0, |m, v| m.max(v.abs()))
}

/// The states run's TELEOP speed error (% of 0.3 m/s, mean over 18-20 s) and how long after
/// the last cmd_vel the vehicle was stopped (surge under 0.02 m/s, after `cmd_timeout`).
fn teleop_and_stop(trace: &Trace, last_cmd_s: f64, cmd_timeout_s: f64) -> (f64, f64) {
    let surge = trace
        .samples
        .iter()
        .filter(|s| (18.0..20.0).contains(&s.t))
        .map(|s| s.twist.x);
    let count = surge.clone().count().max(1) as f64;
    let teleop_error_pct = (surge.sum::<f64>() / count / 0.3 - 1.0).abs() * 100.0;
    let stopped_at = trace
        .samples
        .iter()
        .find(|s| s.t > last_cmd_s + cmd_timeout_s && s.twist.x.abs() < 0.02)
        .map_or(f64::INFINITY, |s| s.t - last_cmd_s);
    (teleop_error_pct, stopped_at)
}

/// DISABLED, HOLDING, TELEOP with a surge command, the cmd_vel publisher stops, DISABLED.
pub(crate) fn states(setup: &Setup) -> Result<Outcome, SimError> {
    let run = states_script(setup)?;
    let tick_s = setup.tick_s();
    let cmd_timeout_s = seconds(setup.settings.supervisor.cmd_timeout_ns);
    let trace = &run.trace;
    let (teleop_error_pct, stopped_at) = teleop_and_stop(trace, run.last_cmd_s, cmd_timeout_s);
    let metrics = vec![
        Metric::judged(
            "disabled_max_output",
            run.disabled_max,
            Threshold::AtMost(0.0),
        ),
        Metric::judged(
            "holding_rms_position_error_m",
            rms_hold_error(trace, &[(7.0, 15.0)]),
            Threshold::AtMost(0.03),
        ),
        // 3 to 5 s after the command: the state drives it (the steps scenario judges the
        // steady state itself, at 2 %).
        Metric::judged(
            "teleop_speed_error_pct",
            teleop_error_pct,
            Threshold::AtMost(5.0),
        ),
        Metric::judged(
            "cmd_stale_delay_s",
            run.stale_at.map_or(f64::INFINITY, |t| t - run.last_cmd_s),
            one_tick_after(cmd_timeout_s, tick_s),
        ),
        Metric::judged(
            "stop_time_s",
            stopped_at,
            Threshold::AtMost(cmd_timeout_s + 3.0),
        ),
        Metric::judged(
            "stopped_hold_rms_position_error_m",
            rms_hold_error(trace, &[(25.0, 30.0)]),
            Threshold::AtMost(0.03),
        ),
        Metric::judged(
            "disabled_thrust_off_delay_s",
            run.off_at.map_or(f64::INFINITY, |t| t - run.disabled_at),
            Threshold::Between(0.0, tick_s),
        ),
    ];
    Ok((metrics, vec![run.trace]))
}

/// What the states scenario's script saw: the largest output while DISABLED, when the last
/// cmd_vel arrived, went stale and when thrust went off after DISABLED (simulated s).
struct StatesRun {
    trace: Trace,
    disabled_max: f64,
    last_cmd_s: f64,
    stale_at: Option<f64>,
    disabled_at: f64,
    off_at: Option<f64>,
}

fn states_script(setup: &Setup) -> Result<StatesRun, SimError> {
    let mut cl = setup.start()?;
    let mut disabled_max = 0.0f64;
    cl.publish_state(VehicleState::Disabled);
    cl.run_until(5.0, |cl, d| {
        disabled_max = disabled_max.max(largest_output(cl, d.thrust()));
    })?;
    cl.publish_state(VehicleState::Holding);
    cl.run_until(15.0, |_, _| {})?;
    cl.publish_state(VehicleState::Teleop);
    cl.command[0] = 0.3;
    cl.run_until(20.0, |_, _| {})?;
    cl.set_cmd_vel_publisher(false);
    let last_cmd_s = seconds(cl.cmd_vel().received_ns);
    let mut stale_at = None;
    cl.run_until(30.0, |cl, d| {
        if stale_at.is_none() && !d.cmd_fresh {
            stale_at = Some(cl.last_tick_s());
        }
    })?;
    cl.publish_state(VehicleState::Disabled);
    let disabled_at = cl.time_s();
    let mut off_at = None;
    cl.run_until(35.0, |cl, d| {
        disabled_max = disabled_max.max(largest_output(cl, d.thrust()));
        if off_at.is_none() && cl.thrust_off(d) {
            off_at = Some(cl.last_tick_s());
        }
    })?;
    Ok(StatesRun {
        trace: cl.into_trace("states"),
        disabled_max,
        last_cmd_s,
        stale_at,
        disabled_at,
        off_at,
    })
}

/// The board's e-stop for 2 s at 10 s, then its heartbeat lost for 3 s at 20 s, during a hold.
pub(crate) fn estop(setup: &Setup) -> Result<Outcome, SimError> {
    let tick_s = setup.tick_s();
    let mut cl = setup.start()?;
    hold_when_driving(&mut cl, global(pose(Vector3::zeros(), 0.0, 0.0, 0.0)))?;
    cl.run_until(10.0, |_, _| {})?;
    cl.board().set_estop(true);
    let off = first_thrust_off(&mut cl, 12.0)?;
    let reported_s = cl.board_ref().estop_reported_ns().map(seconds);
    let estop_delay = match (off, reported_s) {
        (Some(off), Some(sent)) => off - sent,
        _ => f64::INFINITY,
    };
    cl.board().set_estop(false);
    let first = resume(&mut cl, 13.0)?;
    cl.run_until(20.0, |_, _| {})?;
    cl.board().set_heartbeat(false);
    let last_heartbeat_s = cl.board_ref().last_heartbeat_ns().map_or(f64::NAN, seconds);
    let off = first_thrust_off(&mut cl, 23.0)?;
    let heartbeat_delay = off.map_or(f64::INFINITY, |t| t - last_heartbeat_s);
    cl.board().set_heartbeat(true);
    let second = resume(&mut cl, 24.5)?;
    cl.run_until(30.0, |_, _| {})?;
    let trace = cl.into_trace("estop");
    let resumed = [(12.0, first), (23.0, second)];
    let resume_delay = max(resumed
        .iter()
        .map(|(released, r)| r.as_ref().map_or(f64::INFINITY, |r| r.at_s - released)));
    let windows: Vec<(f64, f64)> = resumed
        .iter()
        .zip([20.0, 30.0])
        .map(|((_, r), end)| (r.as_ref().map_or(end, |r| r.at_s), end))
        .collect();
    let heartbeat_threshold = setup
        .settings
        .can
        .heartbeat_timeout
        .map(|timeout| one_tick_after(timeout.as_secs_f64(), tick_s));
    let metrics = vec![
        Metric::judged(
            "estop_thrust_off_delay_s",
            estop_delay,
            Threshold::Between(0.0, tick_s),
        ),
        Metric {
            name: "heartbeat_thrust_off_delay_s".to_owned(),
            value: heartbeat_delay,
            threshold: heartbeat_threshold,
        },
        Metric::judged("resume_delay_s", resume_delay, Threshold::AtMost(0.05)),
        Metric::judged(
            "resumed_rms_position_error_m",
            rms_hold_error(&trace, &windows),
            Threshold::AtMost(0.05),
        ),
    ];
    Ok((metrics, vec![trace]))
}
