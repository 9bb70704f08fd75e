//! What a validated parameter set lets the vehicle do (`guppy check`'s figures): the largest
//! pure wrench per axis within the thrust box (a linear program), the conditioning of
//! `H = A'WA + lambda I`, the fraction of a wrench the regularisation lets through when nothing
//! saturates, and motor bounds beyond what the T200 curve delivers.
//!
//! Wrenches are body FLU `[Fx, Fy, Fz, Tx, Ty, Tz]` in N and N m, about the body origin.

use std::fmt;

use guppy_control::AXIS_NAMES;
use guppy_control::allocation::hessian;
use guppy_control::capability::{Direction, pure_axis_extreme};
use guppy_control::params::ChassisControllerParams;
use guppy_control::thruster::{T200Curve, ThrusterModel};

/// Unit of each wrench axis.
pub const AXIS_UNITS: [&str; 6] = ["N", "N", "N", "N m", "N m", "N m"];

/// Fraction of a unit wrench on each axis that the unconstrained allocation delivers on that
/// axis: `(A (A'WA + lambda I)^-1 A'W e_k)_k`. Below 1 because lambda trades wrench for thrust.
pub fn regularisation_pass_through(params: &ChassisControllerParams) -> Option<[f64; 6]> {
    let a = &params.motor_coefficients;
    let (h, a_t_w) = hessian(a, &params.axis_weight_matrix, params.thrust_regularization);
    let gain = h.cholesky()?.solve(&a_t_w);
    let through = a * gain;
    Some(std::array::from_fn(|k| through[(k, k)]))
}

/// The conditioning of H: its condition number and extreme eigenvalues.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditioning {
    /// Largest over smallest eigenvalue.
    pub condition: f64,
    /// Smallest eigenvalue.
    pub min_eigenvalue: f64,
    /// Largest eigenvalue.
    pub max_eigenvalue: f64,
}

/// Condition number of H and its extreme eigenvalues.
pub fn hessian_conditioning(params: &ChassisControllerParams) -> Conditioning {
    let (h, _) = hessian(
        &params.motor_coefficients,
        &params.axis_weight_matrix,
        params.thrust_regularization,
    );
    let eigenvalues = h.symmetric_eigenvalues();
    let min = eigenvalues.min();
    let max = eigenvalues.max();
    Conditioning {
        condition: max / min,
        min_eigenvalue: min,
        max_eigenvalue: max,
    }
}

/// Motor bounds beyond what a T200 delivers at the supply voltage: the allocator would count on
/// thrust the thrusters cannot produce.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveExcess {
    /// Supply voltage (V).
    pub supply_voltage: f64,
    /// What the curve delivers at that voltage: reverse (negative) and forward thrust (N).
    pub curve_range_n: (f64, f64),
    /// The motors beyond it, with their bounds (N).
    pub motors: Vec<(usize, f64, f64)>,
}

impl fmt::Display for CurveExcess {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let beyond: Vec<String> = self
            .motors
            .iter()
            .map(|(motor, lower, upper)| format!("m{motor} [{lower}, {upper}] N"))
            .collect();
        write!(
            f,
            "motor bounds exceed what a T200 delivers at supply_voltage {} V ([{:.3}, {:.3}] N): \
             {}; the allocator would count on thrust the thrusters cannot produce: lower the \
             bounds or raise the voltage",
            self.supply_voltage,
            self.curve_range_n.0,
            self.curve_range_n.1,
            beyond.join(", ")
        )
    }
}

/// The motors whose bounds exceed the T200 curve at the supply voltage, if any (only for the
/// `t200` thruster model).
pub fn thruster_curve_excess(params: &ChassisControllerParams) -> Option<CurveExcess> {
    if params.thruster_model != ThrusterModel::T200 {
        return None;
    }
    // Validation has already rejected a voltage the curve does not cover.
    let curve = T200Curve::at_voltage(params.supply_voltage).ok()?;
    let motors: Vec<(usize, f64, f64)> = (0..params.motor_count())
        .map(|m| {
            (
                m,
                params.motor_lower_bounds[m],
                params.motor_upper_bounds[m],
            )
        })
        .filter(|&(_, lower, upper)| upper > curve.max_forward_n() || lower < curve.max_reverse_n())
        .collect();
    (!motors.is_empty()).then(|| CurveExcess {
        supply_voltage: params.supply_voltage,
        curve_range_n: (curve.max_reverse_n(), curve.max_forward_n()),
        motors,
    })
}

/// The parameters' description as `guppy check` prints it: the coefficient matrix, the bounds,
/// the thruster model, then (after [`Report::extra`], e.g. the CAN bus budget) the largest pure
/// wrench per axis, H's conditioning and the regularisation bias.
pub struct Report<'a> {
    /// The validated parameters.
    pub params: &'a ChassisControllerParams,
    /// Lines printed after the thruster model (the CAN bus budget).
    pub extra: &'a [String],
}

impl Report<'_> {
    fn matrix_and_bounds(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let params = self.params;
        let a = &params.motor_coefficients;
        let n = a.ncols();
        writeln!(
            f,
            "{n} motors; control loop {:.1} Hz (dt_us {}); thrust regularisation lambda {}",
            1e6 / f64::from(params.dt_us),
            params.dt_us,
            params.thrust_regularization
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "Motor coefficient matrix A (column j = body wrench of 1 N on motor j, torque = r x F):"
        )?;
        write!(f, "{:>4}", "")?;
        for j in 0..n {
            write!(f, " {:>9}", format!("m{j}"))?;
        }
        writeln!(f)?;
        for (row, name) in AXIS_NAMES.iter().enumerate() {
            write!(f, "{name:>4}")?;
            for j in 0..n {
                // + 0.0 prints -0 as 0.
                write!(f, " {:>9.5}", a[(row, j)] + 0.0)?;
            }
            writeln!(f)?;
        }
        writeln!(f)?;
        writeln!(f, "Motor bounds (N):")?;
        writeln!(f, "{:>6} {:>11} {:>11}", "motor", "lower", "upper")?;
        for j in 0..n {
            let (lower, upper) = (params.motor_lower_bounds[j], params.motor_upper_bounds[j]);
            writeln!(f, "{:>6} {lower:>11.5} {upper:>11.5}", format!("m{j}"))?;
        }
        Ok(())
    }

    fn thrusters(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let params = self.params;
        if params.thruster_model == ThrusterModel::T200
            && let Ok(curve) = T200Curve::at_voltage(params.supply_voltage)
        {
            let (low, high) = curve.dead_band_us();
            writeln!(
                f,
                "Thruster model t200 at {} V: {:.3} to {:.3} N, dead band {low}..{high} us",
                params.supply_voltage,
                curve.max_reverse_n(),
                curve.max_forward_n()
            )?;
        } else {
            writeln!(f, "Thruster model {}", params.thruster_model.name())?;
        }
        if !params.disabled_motors.is_empty() {
            let disabled = &params.disabled_motors;
            writeln!(f, "Disabled motors (held at 0 N): {disabled:?}")?;
        }
        Ok(())
    }

    fn authority(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let params = self.params;
        let (a, lower, upper) = (
            &params.motor_coefficients,
            params.motor_lower_bounds.as_slice(),
            params.motor_upper_bounds.as_slice(),
        );
        writeln!(f)?;
        writeln!(
            f,
            "Largest pure wrench along each axis (other five axes zero, thrusts within bounds):"
        )?;
        writeln!(f, "{:>4} {:>12} {:>12}", "axis", "positive", "negative")?;
        for (axis, name) in AXIS_NAMES.iter().enumerate() {
            let show = |direction| match pure_axis_extreme(a, lower, upper, axis, direction) {
                Some(value) => format!("{value:.3} {}", AXIS_UNITS[axis]),
                None => "none".to_string(),
            };
            let (positive, negative) = (show(Direction::Positive), show(Direction::Negative));
            writeln!(f, "{name:>4} {positive:>12} {negative:>12}")?;
        }
        writeln!(f)?;
        let c = hessian_conditioning(params);
        writeln!(
            f,
            "H = A'WA + lambda I: condition number {:.4e} (eigenvalues {:.4e} .. {:.4e})",
            c.condition, c.min_eigenvalue, c.max_eigenvalue
        )?;
        if let Some(fractions) = regularisation_pass_through(params) {
            writeln!(
                f,
                "Regularisation bias: fraction of a unit wrench delivered on its own axis when \
                 nothing saturates (the rest is lambda's trade of wrench for thrust; integral \
                 action removes it):"
            )?;
            let cells: Vec<String> = AXIS_NAMES
                .iter()
                .zip(fractions)
                .map(|(name, f)| format!("{name} {:.2} %", f * 100.0))
                .collect();
            writeln!(f, "  {}", cells.join("   "))?;
        }
        Ok(())
    }
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.matrix_and_bounds(f)?;
        self.thrusters(f)?;
        for line in self.extra {
            writeln!(f, "{line}")?;
        }
        self.authority(f)
    }
}
