//! The `excite` scenario: the identification run a team makes in the pool, through the same
//! closed loop as every other scenario. The vehicle holds its start pose, then plays the
//! vehicle's default [`Excitation`] (derived from its params: steps and a chirp on each axis in
//! turn) as a cmd_vel publisher at [`CMD_VEL_HZ`] would (each command held until the next), then
//! holds at a zero command and is DISABLED, as the operator ends the run. The loop runs
//! with [`identification_params`] (the shaping limits raised to the thrusters' maximum, as
//! `guppy excite` tells the operator to set them on the node): the shipped limits would cut
//! the chirps far below their amplitude.
//!
//! Metrics: how far the vehicle strayed from its start (position and tilt, judged against the
//! excitation's own excursion limits with room for the vehicle coasting after each step), the
//! command at the end (judged zero), the speed after the closing hold and the thrust after
//! DISABLED (judged at rest and off); per axis the tracking error of the steps (once settled)
//! and of the chirp, and the saturated fraction, reported. The chirp's error is large by
//! design: it sweeps past the loop's bandwidth.

use guppy_control::VehicleState;
use guppy_design::excitation::{
    AXIS_LABELS, Excitation, ExcitationLimits, ExcitationSettings, SegmentKind,
    identification_params,
};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

use crate::SimError;
use crate::closed_loop::CMD_VEL_HZ;
use crate::scenario::{
    Metric, Outcome, SETTLE_S, Setup, Threshold, Trace, global, hold_when_driving, max, pose, rms,
};

/// The closing hold at a zero command before DISABLED (s).
const CLOSING_HOLD_S: f64 = 5.0;
/// DISABLED at the end (s).
const DISABLED_S: f64 = 1.0;
/// Room over the nominal excursion limits for the vehicle coasting after a step.
const ENVELOPE_MARGIN: f64 = 1.5;

/// The vehicle's default excitation (the one `guppy excite` plays without options).
pub fn default_excitation(
    params: &guppy_control::params::ChassisControllerParams,
) -> Result<(Excitation, ExcitationLimits), SimError> {
    let limits = ExcitationLimits::for_vehicle(params);
    let settings = ExcitationSettings::for_vehicle(&limits);
    let excitation =
        Excitation::new(&settings, &limits).map_err(|e| SimError::InvalidParameter {
            name: "excitation".to_owned(),
            value: "the vehicle's defaults".to_owned(),
            rule: e.to_string(),
        })?;
    Ok((excitation, limits))
}

/// What the run measured while the sequence played.
struct Played {
    start_s: f64,
    end_s: f64,
    saturated_ticks: usize,
    ticks: usize,
}

pub(crate) fn excite(setup: &Setup) -> Result<Outcome, SimError> {
    let (excitation, limits) = default_excitation(setup.params)?;
    // As the team runs it on the node: shaping raised for the run, or it cuts the chirps.
    let run_params = identification_params(setup.params);
    let mut cl = setup.start_in(&run_params, setup.config)?;
    hold_when_driving(&mut cl, global(pose(Vector3::zeros(), 0.0, 0.0, 0.0)))?;
    cl.run_until(SETTLE_S, |_, _| {})?;
    let start_s = cl.time_s();
    let end_s = start_s + excitation.duration_s();
    let (mut ticks, mut saturated_ticks) = (0, 0);
    while cl.time_s() < end_s - 1e-12 {
        // A publisher at CMD_VEL_HZ: the command of the period's start, held.
        let period = ((cl.time_s() - start_s) * CMD_VEL_HZ).floor() / CMD_VEL_HZ;
        cl.command = excitation.command(period);
        let decision = cl.tick()?;
        ticks += 1;
        saturated_ticks += usize::from(decision.controller.allocation.any_saturated());
    }
    cl.command = Vector6::zeros();
    cl.run_until(end_s + CLOSING_HOLD_S, |_, _| {})?;
    let end_speed = cl.simulator().body().twist_body.fixed_rows::<3>(0).norm();
    cl.publish_state(VehicleState::Disabled);
    cl.run_until(end_s + CLOSING_HOLD_S + DISABLED_S, |_, _| {})?;
    let thrust_off = cl.last_decision().is_some_and(|d| cl.thrust_off(d));
    let trace = cl.into_trace("excite");
    let played = Played {
        start_s,
        end_s,
        saturated_ticks,
        ticks,
    };
    let mut metrics = envelope_metrics(&trace, &limits, &played);
    metrics.push(Metric::judged(
        "end_speed_m_s",
        end_speed,
        Threshold::AtMost(0.05),
    ));
    metrics.push(Metric::judged(
        "thrust_off_after_disable",
        f64::from(u8::from(thrust_off)),
        Threshold::AtLeast(1.0),
    ));
    metrics.extend(tracking_metrics(&trace, &excitation, start_s));
    metrics.push(Metric::reported("sequence_s", excitation.duration_s()));
    Ok((metrics, vec![trace]))
}

/// Excursion from the start while the sequence played (judged against the excitation's limits
/// with [`ENVELOPE_MARGIN`]), and the command at its end (judged zero).
fn envelope_metrics(trace: &Trace, limits: &ExcitationLimits, played: &Played) -> Vec<Metric> {
    let during = || {
        trace
            .samples
            .iter()
            .filter(|s| s.t >= played.start_s && s.t < played.end_s + CLOSING_HOLD_S)
    };
    let position = max(during().map(|s| s.position.norm()));
    let tilt = max(during().map(|s| {
        let q = UnitQuaternion::from_euler_angles(
            s.rpy_deg.x.to_radians(),
            s.rpy_deg.y.to_radians(),
            0.0,
        );
        q.angle().to_degrees()
    }));
    let linear_limit = limits.excursion[..3].iter().copied().fold(0.0, f64::max);
    let tilt_limit = limits.excursion[3].max(limits.excursion[4]).to_degrees();
    let end_command = max(trace
        .samples
        .iter()
        .filter(|s| s.t >= played.end_s)
        .map(|s| s.command.amax()));
    vec![
        Metric::judged(
            "max_position_excursion_m",
            position,
            Threshold::AtMost(ENVELOPE_MARGIN * linear_limit),
        ),
        Metric::judged(
            "max_tilt_deg",
            tilt,
            Threshold::AtMost((ENVELOPE_MARGIN * tilt_limit).round()),
        ),
        Metric::judged("end_command", end_command, Threshold::AtMost(0.0)),
        Metric::reported(
            "saturated_fraction",
            played.saturated_ticks as f64 / played.ticks.max(1) as f64,
        ),
    ]
}

/// Per axis: the steady tracking error of its steps (RMS of true body velocity - command over
/// the second half of each step, % of the amplitude) and the RMS error over its chirp (%).
fn tracking_metrics(trace: &Trace, excitation: &Excitation, start_s: f64) -> Vec<Metric> {
    let mut metrics = Vec::new();
    for (k, label) in AXIS_LABELS.iter().enumerate() {
        let segments = || excitation.segments().iter().filter(move |s| s.axis == k);
        let Some(amplitude) = segments().find_map(|s| match s.kind {
            SegmentKind::Chirp { amplitude, .. } => Some(amplitude),
            SegmentKind::Step { .. } => None,
        }) else {
            continue;
        };
        let errors = |steps: bool| {
            trace.samples.iter().filter_map(move |s| {
                let tau = s.t - start_s;
                let segment = excitation.segment_at(tau)?;
                let counted = match segment.kind {
                    SegmentKind::Step { .. } => {
                        steps && tau >= segment.start_s + 0.5 * segment.duration_s
                    }
                    SegmentKind::Chirp { .. } => !steps,
                };
                (segment.axis == k && counted).then(|| s.twist[k] - s.command[k])
            })
        };
        metrics.push(Metric::reported(
            format!("{label}_step_tracking_rms_pct"),
            100.0 * rms(errors(true)) / amplitude,
        ));
        metrics.push(Metric::reported(
            format!("{label}_chirp_tracking_rms_pct"),
            100.0 * rms(errors(false)) / amplitude,
        ));
    }
    metrics
}
