//! The held-out test: the identified model, run with the simulator's own equations
//! ([`guppy_sim::Dynamics`]) from the measured state at the start of each held-out piece, driven by
//! the recorded thrusts through the identified lag, against the measured body velocities.

use nalgebra::{Vector3, Vector6};

use super::{IdentData, IdentifyError, Setup};
use guppy_sim::SimConfig;
use guppy_sim::dynamics::{Dynamics, RigidBodyState};

/// Prediction error on one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisError {
    /// RMS of predicted minus measured velocity (m/s or rad/s).
    pub rms_error: f64,
    /// RMS of the measured velocity.
    pub rms_measured: f64,
    /// The measurement noise's spread, estimated from the measured velocity's second
    /// differences (white noise: their variance is 6 sigma^2).
    pub noise: f64,
}

impl AxisError {
    /// `rms_error / rms_measured`, the measurement noise included in both.
    pub fn relative_raw(&self) -> f64 {
        self.rms_error / self.rms_measured.max(1e-12)
    }

    /// The same with the measurement noise taken out of both in quadrature: the measured
    /// velocity is the true one plus white noise independent of the prediction, so the mean
    /// square error is the model's plus the noise's.
    pub fn relative(&self) -> f64 {
        let noise = self.noise * self.noise;
        let error = (self.rms_error.powi(2) - noise).max(0.0);
        let power = (self.rms_measured.powi(2) - noise).max(1e-24);
        (error / power).sqrt()
    }
}

/// The held-out prediction.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Holdout {
    /// Span predicted (s).
    pub seconds: f64,
    /// Per axis `[u, v, w, p, q, r]`; empty without a held-out part.
    pub axes: Vec<AxisError>,
    /// Over u, v, w: RMS error / RMS measured, the measurement noise taken out of both
    /// ([`AxisError::relative`]).
    pub linear_relative: f64,
    /// Over p, q, r.
    pub angular_relative: f64,
    /// Over u, v, w, the noise left in ([`AxisError::relative_raw`]).
    pub linear_relative_raw: f64,
    /// Over p, q, r, the noise left in.
    pub angular_relative_raw: f64,
}

/// Predicts the whole of `data` (each piece between odometry gaps over 0.1 s from its first
/// measured state) with `config`, the recorded thrusts delayed by `delay` s (the dead time
/// [`super::Identified::thrust_delay_s`]) and lagged by the model's time constant.
pub fn predict(
    config: &SimConfig,
    data: &IdentData,
    setup: &Setup,
    delay: f64,
) -> Result<Holdout, IdentifyError> {
    let ranges: Vec<_> = super::segments(&data.odometry, super::MAX_GAP_S)
        .into_iter()
        .filter(|r| r.len() > 25)
        .collect();
    holdout(config, data, setup, delay, &ranges)
}

/// Predicts each of `ranges` (odometry index ranges of `data`) with `config`.
pub(crate) fn holdout(
    config: &SimConfig,
    data: &IdentData,
    setup: &Setup,
    delay: f64,
    ranges: &[std::ops::Range<usize>],
) -> Result<Holdout, IdentifyError> {
    let dynamics = Dynamics::new(&config.vehicle)?;
    let tau = config.thrusters.time_constant_s;
    let mut predicted = Vec::new();
    let mut measured = Vec::new();
    let mut seconds = 0.0;
    for range in ranges {
        let samples = &data.odometry[range.clone()];
        let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
            continue;
        };
        seconds += last.t_s - first.t_s;
        let run = simulate(&dynamics, data, setup, tau, delay, samples)?;
        predicted.extend(run);
        measured.extend(samples.iter().map(|o| o.twist));
    }
    Ok(summarise(&predicted, &measured, seconds))
}

const STEP_S: f64 = 0.001;

/// The body twist at each sample's time, from the first sample's measured attitude and twist.
fn simulate(
    dynamics: &Dynamics,
    data: &IdentData,
    setup: &Setup,
    tau: f64,
    delay: f64,
    samples: &[super::OdometrySample],
) -> Result<Vec<Vector6<f64>>, IdentifyError> {
    let start = samples[0].t_s;
    let end = samples[samples.len() - 1].t_s;
    let steps = ((end - start) / STEP_S).ceil() as usize;
    let midpoints: Vec<f64> = (0..steps)
        .map(|k| start + (k as f64 + 0.5) * STEP_S)
        .collect();
    let wrench = super::thrust_wrench(data, setup, tau, delay, &midpoints);
    let mut state = RigidBodyState {
        position_world_m: Vector3::zeros(),
        orientation: samples[0].orientation,
        twist_body: samples[0].twist,
    };
    let mut out = Vec::with_capacity(samples.len());
    let mut next = 0;
    for (k, w) in wrench.iter().enumerate() {
        let t = start + k as f64 * STEP_S;
        while next < samples.len() && samples[next].t_s <= t + 0.5 * STEP_S {
            out.push(state.twist_body);
            next += 1;
        }
        dynamics
            .rk4_step(&mut state, w, &Vector3::zeros(), STEP_S)
            .map_err(|e| match e {
                guppy_sim::SimError::NonFiniteState { what, .. } => {
                    guppy_sim::SimError::NonFiniteState { time_s: t, what }
                }
                other => other,
            })?;
    }
    while out.len() < samples.len() {
        out.push(state.twist_body);
    }
    Ok(out)
}

fn summarise(predicted: &[Vector6<f64>], measured: &[Vector6<f64>], seconds: f64) -> Holdout {
    if measured.len() < 3 {
        return Holdout::default();
    }
    let n = measured.len() as f64;
    let axes: Vec<AxisError> = (0..6)
        .map(|i| {
            let error: f64 = predicted
                .iter()
                .zip(measured)
                .map(|(p, m)| (p[i] - m[i]).powi(2))
                .sum();
            let power: f64 = measured.iter().map(|m| m[i] * m[i]).sum();
            let second: f64 = measured
                .windows(3)
                .map(|w| (w[2][i] - 2.0 * w[1][i] + w[0][i]).powi(2))
                .sum::<f64>()
                / (n - 2.0);
            AxisError {
                rms_error: (error / n).sqrt(),
                rms_measured: (power / n).sqrt(),
                noise: (second / 6.0).sqrt(),
            }
        })
        .collect();
    let group = |range: std::ops::Range<usize>, noise_out: bool| {
        let noise = |a: &AxisError| if noise_out { a.noise.powi(2) } else { 0.0 };
        let error: f64 = axes[range.clone()]
            .iter()
            .map(|a| (a.rms_error.powi(2) - noise(a)).max(0.0))
            .sum();
        let power: f64 = axes[range]
            .iter()
            .map(|a| (a.rms_measured.powi(2) - noise(a)).max(0.0))
            .sum();
        (error / power.max(1e-24)).sqrt()
    };
    Holdout {
        seconds,
        linear_relative: group(0..3, true),
        angular_relative: group(3..6, true),
        linear_relative_raw: group(0..3, false),
        angular_relative_raw: group(3..6, false),
        axes,
    }
}
