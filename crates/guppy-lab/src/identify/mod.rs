//! `guppy identify`: the simulator's vehicle model fitted to a recording of odometry and
//! allocated thrusts. docs/identify.md gives the method, its assumptions and limits.
//!
//! In short: per sample, the body-frame equations of motion of [`guppy_sim::dynamics`] with
//! diagonal mass and damping are linear in 20 unknowns (per axis the total mass or inertia,
//! linear and quadratic damping; the net buoyancy B - W; B z_b), given the thrust wrench. Both
//! sides are filtered with one zero-phase low-pass (the acceleration is the derivative of the
//! filtered velocity), so noise is cut without biasing the fit. For each candidate thruster
//! time constant the recorded thrusts go through that lag (after the board's mean
//! sample-and-hold delay) and the weighted least-squares problem is solved; the time constant
//! with the smallest residual wins. An axis the recording does not excite keeps the prior
//! figure. Every fourth of twenty blocks of the record is held out of the fit and predicted
//! with the simulator's own equations from its first measured state.

mod data;
mod fit;
mod output;
mod predict;
mod prior;
pub mod signal;

pub use data::{IdentData, OdometrySample, from_recording, segments};
pub use output::{model_yaml, report_json, report_markdown, uncertainty};
pub use predict::{AxisError, Holdout, predict};
pub use prior::prior_from_params;

use nalgebra::{Matrix6, Matrix6xX, Vector3, Vector6};

use fit::{BUOYANCY_MOMENT, LINEAR, NET_BUOYANCY, P, Part, Problem, QUADRATIC, Solution};
use guppy_sim::{SimConfig, SimError};
use signal::Biquad;

/// Why a model could not be identified.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// The odometry topic is missing or empty.
    #[error("no nav_msgs/Odometry messages on {topic} (topics decoded: {topics:?})")]
    NoOdometry {
        /// The topic looked for.
        topic: String,
        /// The topics the recording has.
        topics: Vec<String>,
    },
    /// A motor's thrust topic is missing or empty.
    #[error("no std_msgs/Float32 messages on {topic} (the allocated thrust of that motor)")]
    NoThrust {
        /// The topic looked for.
        topic: String,
    },
    /// Too little usable data.
    #[error("{what}: need at least {needed}, have {have}")]
    TooLittleData {
        /// What is short.
        what: &'static str,
        /// How much is needed.
        needed: String,
        /// How much there is.
        have: String,
    },
    /// The params and the prior do not describe the same vehicle.
    #[error("the params have {params} motors, the prior model {prior}")]
    MotorCount {
        /// Motors in the params.
        params: usize,
        /// Motors in the prior model.
        prior: usize,
    },
    /// An option is out of range.
    #[error("{name} = {value}: {rule}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: String,
        /// The rule.
        rule: &'static str,
    },
    /// The data do not determine the unknowns (the least-squares matrix is singular).
    #[error("the recording does not determine the model: {0}")]
    Undetermined(String),
    /// The identified model is not a valid simulator model.
    #[error("the identified model: {0}")]
    Model(#[from] SimError),
}

/// Settings of an identification.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// Fraction of the record held out for the prediction test, in [0.05, 0.5]: the record
    /// is cut into 20 blocks of equal time and every n-th (n = 1 / fraction, rounded) is held
    /// out, so that an excitation played axis by axis is in both parts.
    pub holdout_fraction: f64,
    /// Cutoff of the zero-phase low-pass on both sides of the equations (Hz).
    pub cutoff_hz: f64,
    /// Largest thruster time constant searched (s); the grid step is 5 ms.
    pub max_time_constant_s: f64,
    /// An axis whose total mass or inertia has a relative 1-sigma uncertainty above this keeps
    /// its prior figures.
    pub max_relative_sigma: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            holdout_fraction: 0.25,
            cutoff_hz: 2.0,
            max_time_constant_s: 0.4,
            max_relative_sigma: 0.1,
        }
    }
}

/// The vehicle being identified: its geometry and rigid mass (from the controller's params)
/// and the prior model (everything not identified, and the figures for unexcited axes).
#[derive(Clone, Debug)]
pub struct Setup {
    /// Body wrench per newton of each motor (6 x N, body FLU about the origin).
    pub motor_coefficients: Matrix6xX<f64>,
    /// Rigid mass m (kg), the params' robot_mass.
    pub mass_kg: f64,
    /// The prior simulated-vehicle model.
    pub prior: SimConfig,
}

/// Where a figure came from.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// Fitted to the recording.
    Fitted,
    /// The prior kept, and why.
    Prior(String),
}

/// One identified figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Its name (`mass_u`, `inertia_r`, `linear_damping_w`, `net_buoyancy`, ...).
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// The value.
    pub value: f64,
    /// 1-sigma uncertainty (0 when the prior is kept).
    pub sigma: f64,
    /// The prior's value.
    pub prior: f64,
    /// Fitted or kept.
    pub source: Source,
}

/// The result of an identification.
#[derive(Clone, Debug)]
pub struct Identified {
    /// The identified simulated vehicle (the prior with the figures replaced).
    pub config: SimConfig,
    /// Every figure, with its uncertainty.
    pub figures: Vec<Figure>,
    /// The dead time between a recorded thrust and the start of its lag (s), searched with
    /// the time constant; not a model-file figure (the simulator's board makes its own).
    pub thrust_delay_s: f64,
    /// The time-constant search: (time constant in s, weighted residual sum).
    pub lag_curve: Vec<(f64, f64)>,
    /// The prediction of the held-out part.
    pub holdout: Holdout,
    /// Fit span (s) and samples.
    pub fit_seconds: f64,
    /// Odometry samples in the fit.
    pub fit_samples: usize,
    /// What was dropped, kept or adjusted, in words.
    pub notes: Vec<String>,
}

/// Axis names, in `[u, v, w, p, q, r]` order.
pub const AXES: [&str; 6] = ["u", "v", "w", "p", "q", "r"];

/// Samples trimmed at each end of a segment, where the filter has no data on one side.
const EDGE_S: f64 = 1.0;
/// A gap in the odometry longer than this starts a new segment (s).
pub(crate) const MAX_GAP_S: f64 = 0.1;

/// Identifies the model of `setup` from `data` (see the module docs).
pub fn identify(
    data: &IdentData,
    setup: &Setup,
    options: &IdentifyOptions,
) -> Result<Identified, IdentifyError> {
    check_options(options)?;
    if setup.motor_coefficients.ncols() != setup.prior.vehicle.motor_count()
        || data.motors.len() != setup.motor_coefficients.ncols()
    {
        return Err(IdentifyError::MotorCount {
            params: setup.motor_coefficients.ncols(),
            prior: setup.prior.vehicle.motor_count(),
        });
    }
    let prepared = prepare(data, setup, options)?;
    let search = search_lag(&prepared, data, setup, options)?;
    let mut notes = data.notes.clone();
    let (config, figures) = build_model(setup, &search, &mut notes)?;
    let holdout = predict::holdout(
        &config,
        data,
        setup,
        search.delay_s,
        &prepared.holdout_ranges,
    )?;
    Ok(Identified {
        config,
        figures,
        thrust_delay_s: search.delay_s,
        lag_curve: search.curve,
        holdout,
        fit_seconds: prepared.fit_seconds,
        fit_samples: prepared.fit_samples,
        notes,
    })
}

fn check_options(options: &IdentifyOptions) -> Result<(), IdentifyError> {
    let checks: [(&'static str, f64, f64, f64, &'static str); 4] = [
        (
            "holdout_fraction",
            options.holdout_fraction,
            0.05,
            0.5,
            "must be in [0.05, 0.5]",
        ),
        (
            "cutoff_hz",
            options.cutoff_hz,
            0.2,
            10.0,
            "must be in [0.2, 10] Hz",
        ),
        (
            "max_time_constant_s",
            options.max_time_constant_s,
            0.0,
            2.0,
            "must be in [0, 2] s",
        ),
        (
            "max_relative_sigma",
            options.max_relative_sigma,
            0.001,
            1.0,
            "must be in [0.001, 1]",
        ),
    ];
    for (name, value, low, high, rule) in checks {
        if !(low..=high).contains(&value) {
            return Err(IdentifyError::InvalidOption {
                name,
                value: value.to_string(),
                rule,
            });
        }
    }
    Ok(())
}

/// The segments' designs and the fit and held-out sample ranges.
struct Prepared {
    designs: Vec<fit::Design>,
    /// Per design: its odometry range in the data.
    ranges: Vec<std::ops::Range<usize>>,
    /// Per design: the sample ranges (indices into the design) in the fit.
    fit: Vec<Vec<std::ops::Range<usize>>>,
    holdout_ranges: Vec<std::ops::Range<usize>>,
    filter: Biquad,
    fit_seconds: f64,
    fit_samples: usize,
}

/// The record is cut into this many blocks of equal time; every n-th is held out (n =
/// 1 / holdout fraction), so that each part of an excitation played axis by axis is in both.
const BLOCKS: usize = 20;

/// How the record is split: blocks of `block_s` from `t0`, every `every`-th held out, and
/// `edge` samples cut at the ends of a piece and next to a held-out block.
struct Split {
    t0: f64,
    block_s: f64,
    every: usize,
    edge: usize,
}

impl Split {
    /// Whether the block of `t` (s) is held out.
    fn held_out(&self, t: f64) -> bool {
        let block = ((t - self.t0) / self.block_s).floor().max(0.0) as usize;
        block % self.every == self.every - 1
    }
}

fn prepare(
    data: &IdentData,
    setup: &Setup,
    options: &IdentifyOptions,
) -> Result<Prepared, IdentifyError> {
    let odometry = &data.odometry;
    if odometry.len() < 500 {
        return Err(IdentifyError::TooLittleData {
            what: "odometry samples",
            needed: "500 (10 s at 50 Hz)".to_owned(),
            have: odometry.len().to_string(),
        });
    }
    let t0 = odometry[0].t_s;
    let rate = median_rate(odometry);
    let split = Split {
        t0,
        block_s: (odometry[odometry.len() - 1].t_s - t0) / BLOCKS as f64,
        every: (1.0 / options.holdout_fraction).round().max(2.0) as usize,
        // The filter reaches about a second either way: that much is cut at the ends of a
        // piece and kept apart from the held-out blocks.
        edge: (EDGE_S * rate).ceil() as usize,
    };
    let mut prepared = Prepared {
        designs: Vec::new(),
        ranges: Vec::new(),
        fit: Vec::new(),
        holdout_ranges: Vec::new(),
        filter: Biquad::low_pass(options.cutoff_hz, rate),
        fit_seconds: 0.0,
        fit_samples: 0,
    };
    for range in segments(odometry, MAX_GAP_S) {
        if range.len() >= 2 * split.edge + 10 {
            prepared.add_piece(odometry, range, &split, setup);
        }
    }
    if prepared.fit_samples < 250 {
        return Err(IdentifyError::TooLittleData {
            what: "odometry samples in the fit part (gaps over 0.1 s split it, 1 s is cut at \
                   each end of a piece and next to each held-out block)",
            needed: "250".to_owned(),
            have: prepared.fit_samples.to_string(),
        });
    }
    Ok(prepared)
}

impl Prepared {
    /// Adds the gap-free piece `range` of `odometry`: its held-out blocks and, when some of it
    /// is left to fit, its fit ranges and its design.
    fn add_piece(
        &mut self,
        odometry: &[OdometrySample],
        range: std::ops::Range<usize>,
        split: &Split,
        setup: &Setup,
    ) {
        let samples = &odometry[range.clone()];
        let out: Vec<bool> = samples.iter().map(|o| split.held_out(o.t_s)).collect();
        for r in runs(&out, true) {
            self.holdout_ranges
                .push(range.start + r.start..range.start + r.end);
        }
        let fit = fit_ranges(&out, split.edge);
        if fit.is_empty() {
            return;
        }
        for r in &fit {
            self.fit_samples += r.len();
            self.fit_seconds += samples[r.end - 1].t_s - samples[r.start].t_s;
        }
        let known = known_wrench(samples, setup);
        self.designs.push(fit::design(
            &samples.iter().map(|o| o.t_s).collect::<Vec<_>>(),
            &samples.iter().map(|o| o.twist).collect::<Vec<_>>(),
            &samples.iter().map(|o| o.orientation).collect::<Vec<_>>(),
            &known,
            &self.filter,
        ));
        self.fit.push(fit);
        self.ranges.push(range);
    }
}

/// Maximal runs of samples whose flag is `value`.
fn runs(flags: &[bool], value: bool) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &f) in flags.iter().chain(std::iter::once(&!value)).enumerate() {
        match (f == value, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push(s..i);
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// The fit's runs: the samples not held out, `edge` cut off each end of each run.
fn fit_ranges(out: &[bool], edge: usize) -> Vec<std::ops::Range<usize>> {
    runs(out, false)
        .into_iter()
        .filter(|r| r.len() > 2 * edge + 10)
        .map(|r| r.start + edge..r.end - edge)
        .collect()
}

fn median_rate(odometry: &[OdometrySample]) -> f64 {
    let mut dt: Vec<f64> = odometry.windows(2).map(|w| w[1].t_s - w[0].t_s).collect();
    dt.sort_by(f64::total_cmp);
    let median = dt.get(dt.len() / 2).copied().unwrap_or(0.02);
    if median > 0.0 { 1.0 / median } else { 50.0 }
}

/// Gravity's torque about the origin when the prior's centre of gravity is off it (known).
fn known_wrench(samples: &[OdometrySample], setup: &Setup) -> Vec<Vector6<f64>> {
    let vehicle = &setup.prior.vehicle;
    let weight = setup.mass_kg * vehicle.gravity_m_s2;
    samples
        .iter()
        .map(|o| {
            let down = o
                .orientation
                .inverse_transform_vector(&Vector3::new(0.0, 0.0, -1.0));
            let torque = vehicle.center_of_gravity_m.cross(&(down * weight));
            Vector6::new(0.0, 0.0, 0.0, torque.x, torque.y, torque.z)
        })
        .collect()
}

/// The filtered thrust wrench of every design for time constant `tau_s` and dead time
/// `delay_s`.
fn wrenches(
    prepared: &Prepared,
    data: &IdentData,
    setup: &Setup,
    tau_s: f64,
    delay_s: f64,
) -> Vec<Vec<[f64; 6]>> {
    prepared
        .ranges
        .iter()
        .map(|range| {
            let times: Vec<f64> = data.odometry[range.clone()].iter().map(|o| o.t_s).collect();
            let raw = thrust_wrench(data, setup, tau_s, delay_s, &times);
            fit::filter_wrenches(&raw, &prepared.filter)
        })
        .collect()
}

/// The body wrench of the lagged thrusts at `times` (s).
pub(crate) fn thrust_wrench(
    data: &IdentData,
    setup: &Setup,
    tau_s: f64,
    delay_s: f64,
    times: &[f64],
) -> Vec<Vector6<f64>> {
    let mut out = vec![Vector6::zeros(); times.len()];
    for (motor, series) in data.motors.iter().enumerate() {
        let column: Vector6<f64> = setup.motor_coefficients.column(motor).into_owned();
        for (o, f) in out
            .iter_mut()
            .zip(signal::lagged(series, tau_s, delay_s, times))
        {
            *o += column * f;
        }
    }
    out
}

fn base_problem() -> Problem {
    let mut nonneg = [true; P];
    nonneg[NET_BUOYANCY] = false;
    nonneg[BUOYANCY_MOMENT] = false;
    Problem {
        fixed: [None; P],
        nonneg,
        weights: [1.0; 6],
    }
}

fn parts<'a>(prepared: &'a Prepared, wrenches: &'a [Vec<[f64; 6]>]) -> Vec<Part<'a>> {
    let mut out = Vec::new();
    for ((design, wrench), ranges) in prepared.designs.iter().zip(wrenches).zip(&prepared.fit) {
        for range in ranges {
            out.push(Part {
                design,
                wrench,
                range: range.clone(),
            });
        }
    }
    out
}

fn solve_at(
    prepared: &Prepared,
    wrenches: &[Vec<[f64; 6]>],
    problem: &Problem,
) -> Option<Solution> {
    fit::solve(&parts(prepared, wrenches), problem)
}

/// The best solution, its time constant and that one's 1-sigma, the dead time, the search
/// curve, and the problem solved (which unknowns were held at the prior).
struct LagSearch {
    solution: Solution,
    tau: f64,
    tau_sigma: f64,
    delay_s: f64,
    curve: Vec<(f64, f64)>,
    problem: Problem,
}

/// Largest dead time searched between a recorded thrust and its effect (s).
const MAX_DELAY_S: f64 = 0.04;

/// Weights from a first fit at the prior's lag, the unexcited axes held at the prior; then in
/// turn the time constant (5 ms grid) and the dead time (2 ms grid) with the smallest
/// weighted residual, each refined by a parabola, twice over.
fn search_lag(
    prepared: &Prepared,
    data: &IdentData,
    setup: &Setup,
    options: &IdentifyOptions,
) -> Result<LagSearch, IdentifyError> {
    let prior_tau = setup.prior.thrusters.time_constant_s;
    // The board samples the latest command every PWM period at an unknown phase.
    let mut delay = 0.5 / setup.prior.thrusters.pwm_rate_hz;
    let problem = weighted_problem(prepared, data, setup, options, prior_tau, delay)?;
    let tau_grid: Vec<f64> = (0..=(options.max_time_constant_s / 0.005).round() as usize)
        .map(|k| k as f64 * 0.005)
        .collect();
    let delay_grid: Vec<f64> = (0..=(MAX_DELAY_S / 0.002).round() as usize)
        .map(|k| k as f64 * 0.002)
        .collect();
    let ssr = |tau: f64, delay: f64| {
        let w = wrenches(prepared, data, setup, tau, delay);
        let m = fit::moments(&parts(prepared, &w), &problem.weights);
        fit::solve_moments(&m, &problem).map(|q| q.ssr)
    };
    let mut curve = Vec::new();
    let mut tau = prior_tau;
    let mut curvature = 0.0;
    for _ in 0..2 {
        curve = tau_grid
            .iter()
            .filter_map(|&t| ssr(t, delay).map(|v| (t, v)))
            .collect();
        (tau, curvature) = minimum(&curve)?;
        let delays: Vec<(f64, f64)> = delay_grid
            .iter()
            .filter_map(|&d| ssr(tau, d).map(|v| (d, v)))
            .collect();
        delay = minimum(&delays)?.0;
    }
    let w = wrenches(prepared, data, setup, tau, delay);
    let solution = solve_at(prepared, &w, &problem)
        .ok_or_else(|| IdentifyError::Undetermined("at the best time constant".into()))?;
    // chi^2 = ssr / variance changes by 1 at one sigma: sigma^2 = 2 variance / ssr''.
    let variance = solution.ssr / solution.equations.max(1) as f64 * solution.inflation;
    let tau_sigma = if curvature > 0.0 {
        (2.0 * variance / curvature).sqrt()
    } else {
        f64::NAN
    };
    Ok(LagSearch {
        solution,
        tau,
        tau_sigma,
        delay_s: delay,
        curve,
        problem,
    })
}

/// The grid's minimum refined by a parabola, and the parabola's second derivative.
fn minimum(curve: &[(f64, f64)]) -> Result<(f64, f64), IdentifyError> {
    let best = curve
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .map(|(i, _)| i)
        .ok_or_else(|| IdentifyError::Undetermined("no thruster lag gives a solution".into()))?;
    Ok(refine(curve, best))
}

/// The minimum of the parabola through the best grid point and its neighbours, and the
/// parabola's second derivative.
fn refine(curve: &[(f64, f64)], best: usize) -> (f64, f64) {
    if best == 0 || best + 1 >= curve.len() {
        return (curve[best].0, 0.0);
    }
    let (x0, y0) = curve[best - 1];
    let (x1, y1) = curve[best];
    let (x2, y2) = curve[best + 1];
    let h = x1 - x0;
    let second = (y0 - 2.0 * y1 + y2) / (h * h);
    if second.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || (x2 - x1 - h).abs() > 1e-9 {
        return (x1, 0.0);
    }
    let offset = (y0 - y2) / (2.0 * (y0 - 2.0 * y1 + y2)) * h;
    (x1 + offset.clamp(-h, h), second)
}

/// The problem with per-axis weights from an unweighted fit, and every axis whose total mass
/// or inertia is not determined held at the prior (masses, damping; the restoring terms too
/// when they are not determined).
fn weighted_problem(
    prepared: &Prepared,
    data: &IdentData,
    setup: &Setup,
    options: &IdentifyOptions,
    tau: f64,
    delay: f64,
) -> Result<Problem, IdentifyError> {
    let w = wrenches(prepared, data, setup, tau, delay);
    let mut problem = base_problem();
    let prior = prior_theta(setup);
    for _ in 0..3 {
        let first = solve_at(prepared, &w, &problem).ok_or_else(|| {
            IdentifyError::Undetermined("the least-squares matrix is singular".into())
        })?;
        problem.weights = first.residual_rms.map(|r| 1.0 / r.max(1e-6));
        let weighted = solve_at(prepared, &w, &problem)
            .ok_or_else(|| IdentifyError::Undetermined("the weighted problem".into()))?;
        let mut changed = false;
        for axis in 0..6 {
            let (m, s) = (weighted.theta[axis], weighted.sigma[axis]);
            if problem.fixed[axis].is_none() && !(m > 0.0 && s / m <= options.max_relative_sigma) {
                for j in [axis, LINEAR + axis, QUADRATIC + axis] {
                    problem.fixed[j] = Some(prior[j]);
                }
                changed = true;
            }
        }
        for j in [NET_BUOYANCY, BUOYANCY_MOMENT] {
            let (v, s) = (weighted.theta[j], weighted.sigma[j]);
            let scale = prior[j].abs().max(v.abs()).max(1e-3);
            if problem.fixed[j].is_none() && s / scale > options.max_relative_sigma {
                problem.fixed[j] = Some(prior[j]);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    Ok(problem)
}

/// The prior's figures as the unknowns.
fn prior_theta(setup: &Setup) -> [f64; P] {
    let vehicle = &setup.prior.vehicle;
    let mass = vehicle.rigid_body_mass_matrix() + vehicle.added_mass;
    let mut theta = [0.0; P];
    for axis in 0..6 {
        theta[axis] = mass[(axis, axis)];
        theta[LINEAR + axis] = vehicle.linear_damping[(axis, axis)];
        theta[QUADRATIC + axis] = vehicle.quadratic_damping[axis];
    }
    let buoyancy = vehicle.buoyancy_n();
    theta[NET_BUOYANCY] = buoyancy - setup.mass_kg * vehicle.gravity_m_s2;
    theta[BUOYANCY_MOMENT] = buoyancy * vehicle.center_of_buoyancy_m.z;
    theta
}

/// The prior with the identified figures put in, and the figures' table.
fn build_model(
    setup: &Setup,
    search: &LagSearch,
    notes: &mut Vec<String>,
) -> Result<(SimConfig, Vec<Figure>), IdentifyError> {
    let (solution, tau) = (&search.solution, search.tau);
    let prior = prior_theta(setup);
    let theta = &solution.theta;
    let mut config = setup.prior.clone();
    let vehicle = &mut config.vehicle;
    let m = setup.mass_kg;
    vehicle.mass_kg = m;
    let mut added = Vector6::zeros();
    for axis in 0..3 {
        if theta[axis] < m {
            notes.push(format!(
                "total mass on {} ({:.2} kg) below the rigid mass {m} kg: added mass set to 0",
                AXES[axis], theta[axis]
            ));
        }
        added[axis] = (theta[axis] - m).max(0.0);
    }
    let rigid = vehicle.inertia_cg_kg_m2;
    let scale = (0..3)
        .map(|i| theta[3 + i] / rigid[(i, i)])
        .fold(1.0_f64, f64::min);
    if scale < 1.0 {
        notes.push(format!(
            "an identified inertia is below the prior's rigid inertia: the rigid tensor is \
             scaled by {scale:.3}, the rest is added inertia"
        ));
    }
    vehicle.inertia_cg_kg_m2 = rigid * scale.max(1e-6);
    for i in 0..3 {
        added[3 + i] = (theta[3 + i] - vehicle.inertia_cg_kg_m2[(i, i)]).max(0.0);
    }
    if vehicle.added_mass != Matrix6::from_diagonal(&vehicle.added_mass.diagonal())
        || vehicle.linear_damping != Matrix6::from_diagonal(&vehicle.linear_damping.diagonal())
    {
        notes.push(
            "the prior's off-diagonal added mass and damping are dropped (diagonal fit)".into(),
        );
    }
    vehicle.added_mass = Matrix6::from_diagonal(&added);
    vehicle.linear_damping = Matrix6::from_diagonal(&Vector6::from_fn(|i, _| theta[LINEAR + i]));
    vehicle.quadratic_damping = Vector6::from_fn(|i, _| theta[QUADRATIC + i]);
    let weight = m * vehicle.gravity_m_s2;
    let buoyancy = weight + theta[NET_BUOYANCY];
    vehicle.volume_m3 = (buoyancy / (vehicle.water_density_kg_m3 * vehicle.gravity_m_s2)).max(0.0);
    vehicle.center_of_buoyancy_m.z = theta[BUOYANCY_MOMENT] / buoyancy.max(1e-9);
    config.thrusters.time_constant_s = tau;
    config.validate()?;
    let figures = figures(setup, search, &prior, buoyancy);
    Ok((config, figures))
}

fn figures(setup: &Setup, search: &LagSearch, prior: &[f64; P], buoyancy: f64) -> Vec<Figure> {
    let solution = &search.solution;
    let theta = &solution.theta;
    let kept = "not excited: relative uncertainty over the limit, or no motion on the axis";
    let figure = |name: String, unit, j: usize| Figure {
        name,
        unit,
        value: theta[j],
        sigma: solution.sigma[j],
        prior: prior[j],
        source: if search.problem.fixed[j].is_some() {
            Source::Prior(kept.to_owned())
        } else {
            Source::Fitted
        },
    };
    let mut out = Vec::new();
    for (axis, name) in AXES.iter().enumerate() {
        let (kind, unit) = if axis < 3 {
            ("mass", "kg")
        } else {
            ("inertia", "kg m^2")
        };
        out.push(figure(format!("{kind}_{name}"), unit, axis));
    }
    for (axis, name) in AXES.iter().enumerate() {
        let unit = if axis < 3 { "N s/m" } else { "N m s/rad" };
        out.push(figure(
            format!("linear_damping_{name}"),
            unit,
            LINEAR + axis,
        ));
    }
    for (axis, name) in AXES.iter().enumerate() {
        let unit = if axis < 3 {
            "N s^2/m^2"
        } else {
            "N m s^2/rad^2"
        };
        out.push(figure(
            format!("quadratic_damping_{name}"),
            unit,
            QUADRATIC + axis,
        ));
    }
    out.push(figure("net_buoyancy".to_owned(), "N", NET_BUOYANCY));
    let mut height = figure("center_of_buoyancy_z".to_owned(), "m", BUOYANCY_MOMENT);
    height.value = theta[BUOYANCY_MOMENT] / buoyancy.max(1e-9);
    height.sigma = solution.sigma[BUOYANCY_MOMENT] / buoyancy.max(1e-9);
    height.prior = setup.prior.vehicle.center_of_buoyancy_m.z;
    out.push(height);
    out.push(Figure {
        name: "thruster_time_constant".to_owned(),
        unit: "s",
        value: search.tau,
        sigma: search.tau_sigma,
        prior: setup.prior.thrusters.time_constant_s,
        source: Source::Fitted,
    });
    out
}
