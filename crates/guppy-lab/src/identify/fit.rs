//! The regression: the body-frame equations of motion, linear in the unknown figures, filtered
//! on both sides with one zero-phase low-pass, solved by weighted least squares with
//! non-negativity by an active set, and the covariance inflated for the residuals' correlation.

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};

use super::signal::{Biquad, derivative};

/// Number of unknowns: 6 masses or inertias (rigid + added), 6 linear and 6 quadratic damping
/// coefficients, the net buoyancy and the buoyancy moment arm product B z_b.
pub const P: usize = 20;
/// Index of the first linear damping coefficient in the unknowns.
pub const LINEAR: usize = 6;
/// Index of the first quadratic damping coefficient.
pub const QUADRATIC: usize = 12;
/// Index of the net buoyancy B - W (N).
pub const NET_BUOYANCY: usize = 18;
/// Index of B z_b (N m): buoyancy times the centre of buoyancy's height above the origin.
pub const BUOYANCY_MOMENT: usize = 19;

/// One segment's filtered regressors: for each sample and equation (axis), the coefficient of
/// each unknown, and the known part of the right-hand side.
#[derive(Clone, Debug)]
pub struct Design {
    /// Filtered regressors, `phi[n][axis][unknown]`.
    pub phi: Vec<[[f64; P]; 6]>,
    /// Filtered known wrench (gravity about a centre of gravity off the origin), per sample.
    pub known: Vec<[f64; 6]>,
}

/// The raw (unfiltered) regressors of one sample with body twist `nu` and attitude `q`.
fn raw_row(nu: &Vector6<f64>, q: &UnitQuaternion<f64>) -> [[f64; P]; 6] {
    let (u, v, w, p, qr, r) = (nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]);
    let d = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -1.0));
    let mut row = [[0.0; P]; 6];
    // Coriolis-centripetal C(M nu) nu for diagonal M (Fossen's Theorem 3.2), by mass.
    row[0][2] += qr * w;
    row[0][1] -= r * v;
    row[1][0] += r * u;
    row[1][2] -= p * w;
    row[2][1] += p * v;
    row[2][0] -= qr * u;
    row[3][2] += v * w;
    row[3][1] -= v * w;
    row[3][5] += qr * r;
    row[3][4] -= qr * r;
    row[4][0] += u * w;
    row[4][2] -= u * w;
    row[4][3] += r * p;
    row[4][5] -= r * p;
    row[5][1] += u * v;
    row[5][0] -= u * v;
    row[5][4] += p * qr;
    row[5][3] -= p * qr;
    for axis in 0..6 {
        row[axis][LINEAR + axis] = nu[axis];
        row[axis][QUADRATIC + axis] = nu[axis].abs() * nu[axis];
    }
    // Restoring: the net force -(B - W) along down, and -B r_b x down with r_b = (0, 0, z_b).
    for axis in 0..3 {
        row[axis][NET_BUOYANCY] = d[axis];
    }
    row[3][BUOYANCY_MOMENT] = -d.y;
    row[4][BUOYANCY_MOMENT] = d.x;
    row
}

/// Builds one segment's design from its samples: raw regressors and the acceleration term,
/// every channel through `filter` (zero phase). `known_raw` is the known wrench per sample.
pub fn design(
    t: &[f64],
    nu: &[Vector6<f64>],
    q: &[UnitQuaternion<f64>],
    known_raw: &[Vector6<f64>],
    filter: &Biquad,
) -> Design {
    let n = t.len();
    let raw: Vec<[[f64; P]; 6]> = nu.iter().zip(q).map(|(nu, q)| raw_row(nu, q)).collect();
    let mut phi = vec![[[0.0; P]; 6]; n];
    let mut channel = vec![0.0; n];
    for axis in 0..6 {
        for unknown in 0..P {
            if raw.iter().all(|r| r[axis][unknown] == 0.0) {
                continue;
            }
            for (c, r) in channel.iter_mut().zip(&raw) {
                *c = r[axis][unknown];
            }
            filter.zero_phase(&mut channel);
            for (row, c) in phi.iter_mut().zip(&channel) {
                row[axis][unknown] = *c;
            }
        }
        // M_ii nu_dot_i: the derivative of the filtered velocity.
        for (c, nu) in channel.iter_mut().zip(nu) {
            *c = nu[axis];
        }
        filter.zero_phase(&mut channel);
        for (row, a) in phi.iter_mut().zip(derivative(t, &channel)) {
            row[axis][axis] += a;
        }
    }
    let known = filter_wrenches(known_raw, filter);
    Design { phi, known }
}

/// Each of the six components of `wrenches` through `filter`.
pub fn filter_wrenches(wrenches: &[Vector6<f64>], filter: &Biquad) -> Vec<[f64; 6]> {
    let mut out = vec![[0.0; 6]; wrenches.len()];
    let mut channel = vec![0.0; wrenches.len()];
    for axis in 0..6 {
        for (c, w) in channel.iter_mut().zip(wrenches) {
            *c = w[axis];
        }
        filter.zero_phase(&mut channel);
        for (o, c) in out.iter_mut().zip(&channel) {
            o[axis] = *c;
        }
    }
    out
}

/// What is solved for: which unknowns are held at a value, which must be >= 0, the weight of
/// each equation, and which samples of each segment count.
#[derive(Clone, Debug)]
pub struct Problem {
    /// A held unknown's value (a prior kept), `None` for a free one.
    pub fixed: [Option<f64>; P],
    /// Unknowns that must be >= 0.
    pub nonneg: [bool; P],
    /// Weight of each axis's equation (1 / its residual's spread).
    pub weights: [f64; 6],
}

/// A least-squares solution.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The unknowns (held ones at their value).
    pub theta: [f64; P],
    /// 1-sigma uncertainty of each (0 for held ones), inflated for correlated residuals.
    pub sigma: [f64; P],
    /// Weighted sum of squared residuals.
    pub ssr: f64,
    /// Equations used (samples x 6).
    pub equations: usize,
    /// RMS residual per axis (N or N m).
    pub residual_rms: [f64; 6],
    /// The factor the residuals' correlation multiplies the variance by.
    pub inflation: f64,
}

/// One segment's samples to use: the design, the thrust wrench (filtered, per sample) and the
/// sample range.
pub struct Part<'a> {
    /// The segment's design.
    pub design: &'a Design,
    /// Its filtered thrust wrench per sample.
    pub wrench: &'a [[f64; 6]],
    /// The samples that count.
    pub range: std::ops::Range<usize>,
}

/// The weighted normal equations of all samples with every unknown free: A = sum w^2 phi
/// phi^T, b = sum w^2 phi y, c = sum w^2 y^2 (y the thrust plus known wrench). A held unknown
/// is then solved for by algebra, without another pass over the samples.
#[derive(Clone, Debug)]
pub struct Moments {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: f64,
    equations: usize,
}

/// The moments of `parts` with `weights`.
pub fn moments(parts: &[Part<'_>], weights: &[f64; 6]) -> Moments {
    let mut a = DMatrix::<f64>::zeros(P, P);
    let mut b = DVector::<f64>::zeros(P);
    let mut c = 0.0;
    let mut equations = 0;
    for part in parts {
        for n in part.range.clone() {
            for (axis, weight) in weights.iter().enumerate() {
                let w2 = weight.powi(2);
                let row = &part.design.phi[n][axis];
                let y = part.wrench[n][axis] + part.design.known[n][axis];
                c += w2 * y * y;
                for i in (0..P).filter(|&i| row[i] != 0.0) {
                    b[i] += w2 * row[i] * y;
                    for j in (0..P).filter(|&j| row[j] != 0.0) {
                        a[(i, j)] += w2 * row[i] * row[j];
                    }
                }
            }
            equations += 6;
        }
    }
    Moments { a, b, c, equations }
}

/// A solution from the moments: the unknowns, the weighted residual sum, and the inverse of
/// the free unknowns' normal matrix (for their covariance).
pub struct Quick {
    /// The unknowns.
    pub theta: [f64; P],
    /// Weighted residual sum of squares.
    pub ssr: f64,
    /// Free unknowns and the inverse normal matrix over them.
    free: Vec<usize>,
    inverse: DMatrix<f64>,
}

/// Solves with held unknowns `fixed` and non-negativity (active set: the most negative is
/// held at 0 and the rest solved again); `None` when the free unknowns are not determined.
pub fn solve_moments(m: &Moments, problem: &Problem) -> Option<Quick> {
    let mut fixed = problem.fixed;
    for _ in 0..P {
        let quick = solve_fixed(m, &fixed)?;
        let worst = (0..P)
            .filter(|&j| problem.nonneg[j] && fixed[j].is_none() && quick.theta[j] < 0.0)
            .min_by(|&a, &b| quick.theta[a].total_cmp(&quick.theta[b]));
        match worst {
            Some(j) => fixed[j] = Some(0.0),
            None => return Some(quick),
        }
    }
    None
}

fn solve_fixed(m: &Moments, fixed: &[Option<f64>; P]) -> Option<Quick> {
    let free: Vec<usize> = (0..P).filter(|&j| fixed[j].is_none()).collect();
    let k = free.len();
    let mut theta = [0.0; P];
    for j in 0..P {
        theta[j] = fixed[j].unwrap_or(0.0);
    }
    let held = DVector::from_fn(P, |j, _| theta[j]);
    let rhs_all = &m.b - &m.a * &held;
    // Scaled to unit diagonal so that the conditioning test means something across units.
    let scale: Vec<f64> = free
        .iter()
        .map(|&j| m.a[(j, j)].sqrt().max(1e-300))
        .collect();
    let scaled = DMatrix::from_fn(k, k, |i, j| m.a[(free[i], free[j])] / (scale[i] * scale[j]));
    let smallest = scaled
        .clone()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    if k > 0 && smallest.partial_cmp(&1e-10) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let inverse_scaled = scaled.cholesky()?.inverse();
    let inverse = DMatrix::from_fn(k, k, |i, j| inverse_scaled[(i, j)] / (scale[i] * scale[j]));
    let rhs = DVector::from_fn(k, |i, _| rhs_all[free[i]]);
    let x = &inverse * rhs;
    for (i, &j) in free.iter().enumerate() {
        theta[j] = x[i];
    }
    let t = DVector::from_fn(P, |j, _| theta[j]);
    let ssr = (m.c - 2.0 * t.dot(&m.b) + t.dot(&(&m.a * &t))).max(0.0);
    Some(Quick {
        theta,
        ssr,
        free,
        inverse,
    })
}

/// Solves `problem` over `parts` with the uncertainties (a pass over the residuals);
/// `None` when the free unknowns are not determined.
pub fn solve(parts: &[Part<'_>], problem: &Problem) -> Option<Solution> {
    let m = moments(parts, &problem.weights);
    let quick = solve_moments(&m, problem)?;
    let stats = residual_stats(parts, &quick.theta);
    let dof = (m.equations as f64 - quick.free.len() as f64).max(1.0);
    let variance = quick.ssr / dof * stats.inflation;
    let mut sigma = [0.0; P];
    for (i, &j) in quick.free.iter().enumerate() {
        sigma[j] = (quick.inverse[(i, i)] * variance).max(0.0).sqrt();
    }
    Some(Solution {
        theta: quick.theta,
        sigma,
        ssr: quick.ssr,
        equations: m.equations,
        residual_rms: stats.rms,
        inflation: stats.inflation,
    })
}

struct Stats {
    rms: [f64; 6],
    inflation: f64,
}

/// Residual sums, and the variance inflation 1 + 2 sum of the residuals' autocorrelation
/// (summed while positive, up to 200 lags), averaged over the axes.
fn residual_stats(parts: &[Part<'_>], theta: &[f64; P]) -> Stats {
    let mut count = 0;
    let mut sums = [0.0; 6];
    let mut inflation = 0.0;
    for (axis, sum) in sums.iter_mut().enumerate() {
        let mut residuals = Vec::new();
        for part in parts {
            for n in part.range.clone() {
                let row = &part.design.phi[n][axis];
                let model: f64 = (0..P).map(|j| row[j] * theta[j]).sum();
                let y = part.wrench[n][axis] + part.design.known[n][axis];
                residuals.push(y - model);
            }
        }
        let sq: f64 = residuals.iter().map(|r| r * r).sum();
        *sum = sq;
        count += residuals.len();
        inflation += correlation_inflation(&residuals);
    }
    let per_axis = (count / 6).max(1) as f64;
    Stats {
        rms: sums.map(|s| (s / per_axis).sqrt()),
        inflation: inflation / 6.0,
    }
}

fn correlation_inflation(r: &[f64]) -> f64 {
    let n = r.len();
    let c0: f64 = r.iter().map(|x| x * x).sum();
    if n < 3 || c0 <= 0.0 {
        return 1.0;
    }
    let mut total = 1.0;
    for lag in 1..200.min(n / 2) {
        let c: f64 = r[lag..].iter().zip(r).map(|(a, b)| a * b).sum();
        let rho = c / c0;
        if rho <= 0.0 {
            break;
        }
        total += 2.0 * rho;
    }
    total
}
