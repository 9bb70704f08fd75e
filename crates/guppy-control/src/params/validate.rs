//! Value checks on a whole [`ChassisControllerParams`] and the warnings it deserves.

use nalgebra::{Matrix6, Matrix6xX, Vector6};

use super::error::SINGLE_AXIS_COSINE;
use super::spec::Value;
use super::{ChassisControllerParams, MAX_DT_US, ParamError, ParamWarning, limits, names, table};
use crate::geometry::motor_coefficients;
use crate::{AXIS_NAMES, MAX_MOTORS};

/// An eigenvalue of A A^T at or below this times the largest marks a wrench direction the
/// motors cannot produce (the left null space of A).
pub const RANK_TOLERANCE: f64 = 1e-9;
/// H = A^T W A + lambda I counts as positive definite only if its smallest eigenvalue exceeds
/// this times its largest (and its Cholesky factorisation succeeds).
pub const HESSIAN_PD_TOLERANCE: f64 = 1e-12;
/// `motor_coefficients` may differ from the matrix computed from `motor_poses` by this much.
const GEOMETRY_TOLERANCE: f64 = 1e-9;
/// Components of a unit direction this close in magnitude count as equally large.
const SIGN_TIE_TOLERANCE: f64 = 1e-9;

impl ChassisControllerParams {
    /// Checks every value; returns the warnings for what is usable but suspicious.
    /// Readers of parameter maps call it; call it yourself after building or changing the
    /// struct in code.
    ///
    /// The lengths first, then each parameter of [`table::CONTROLLER`] in table order (finite,
    /// within its limits, its further rule), then the geometry's consistency and the
    /// allocation Hessian.
    pub fn validate(&self) -> Result<Vec<ParamWarning>, ParamError> {
        self.check_shapes()?;
        for spec in table::CONTROLLER {
            spec.check(self)?;
        }
        self.check_geometry_consistency()?;
        self.check_hessian()?;

        let mut warnings = unreachable_wrench_warnings(&self.motor_coefficients);
        if self.center_of_buoyancy.z < 0.0 {
            warnings.push(ParamWarning::BuoyancyBelowMass {
                z: self.center_of_buoyancy.z,
            });
        }
        warnings.extend(limits::regularisation_warning(self));
        Ok(warnings)
    }

    fn check_shapes(&self) -> Result<(), ParamError> {
        let motors = self.motor_count();
        if motors == 0 || motors > MAX_MOTORS {
            return Err(ParamError::MotorCount {
                name: names::MOTOR_COEFFICIENTS,
                count: motors,
            });
        }
        for (name, which, bounds) in [
            (names::MOTOR_LOWER_BOUNDS, "lower", &self.motor_lower_bounds),
            (names::MOTOR_UPPER_BOUNDS, "upper", &self.motor_upper_bounds),
        ] {
            let layout = format!(
                "one {which} thrust bound in N per motor (N = {motors} columns of \
                 motor_coefficients)"
            );
            check_length(name, bounds.len(), motors, &layout)?;
        }
        if let Some(poses) = &self.motor_poses {
            let layout = format!(
                "5 x N: x, y, z, phi, theta per motor (N = {motors} columns of motor_coefficients)"
            );
            check_length(names::MOTOR_POSITIONS, 5 * poses.len(), 5 * motors, &layout)?;
        }
        Ok(())
    }

    fn check_geometry_consistency(&self) -> Result<(), ParamError> {
        let Some(poses) = &self.motor_poses else {
            return Ok(());
        };
        let expected = motor_coefficients(poses);
        for motor in 0..expected.ncols() {
            for axis in 0..6 {
                let found = self.motor_coefficients[(axis, motor)];
                let computed = expected[(axis, motor)];
                if (found - computed).abs() > GEOMETRY_TOLERANCE {
                    return Err(ParamError::InconsistentGeometry {
                        motor,
                        axis: AXIS_NAMES[axis],
                        found,
                        expected: computed,
                    });
                }
            }
        }
        Ok(())
    }

    /// H = A^T W A + lambda I must be positive definite for the allocator to be well posed.
    fn check_hessian(&self) -> Result<(), ParamError> {
        let a = &self.motor_coefficients;
        let motors = a.ncols();
        let (hessian, _) =
            crate::allocation::hessian(a, &self.axis_weight_matrix, self.thrust_regularization);
        let eigenvalues = hessian.clone().symmetric_eigenvalues();
        let smallest = eigenvalues.min();
        let largest = eigenvalues.max();
        let positive_definite =
            smallest > HESSIAN_PD_TOLERANCE * largest.abs() && hessian.cholesky().is_some();
        if positive_definite {
            return Ok(());
        }
        Err(ParamError::HessianNotPositiveDefinite {
            motors,
            thrust_regularization: self.thrust_regularization,
            smallest,
            largest,
        })
    }
}

/// `dt_us` as a `u32` if it is within the table's range (1 to [`MAX_DT_US`]).
pub fn dt_us_in_range(value: i64) -> Result<u32, ParamError> {
    let checked = match table::spec(names::DT_US).map(|spec| (spec, &spec.value)) {
        Some((spec, Value::Integer { min, max, .. })) => spec.check_integer(value, *min, *max)?,
        _ => value,
    };
    u32::try_from(checked)
        .ok()
        .filter(|dt_us| (1..=MAX_DT_US).contains(dt_us))
        .ok_or_else(|| ParamError::OutOfRange {
            name: names::DT_US,
            value,
            rule: format!("must be 1 to {MAX_DT_US} us"),
        })
}

/// One warning per independent wrench direction the motors cannot produce.
fn unreachable_wrench_warnings(coefficients: &Matrix6xX<f64>) -> Vec<ParamWarning> {
    let gram: Matrix6<f64> = coefficients * coefficients.transpose();
    let eigen = gram.symmetric_eigen();
    let largest = eigen.eigenvalues.max();
    let null_basis: Vec<Vector6<f64>> = (0..6)
        .filter(|&i| eigen.eigenvalues[i] <= RANK_TOLERANCE * largest)
        .map(|i| eigen.eigenvectors.column(i).into_owned())
        .collect();
    let rank = 6 - null_basis.len();
    readable_basis(&null_basis)
        .into_iter()
        .map(|direction| ParamWarning::UnreachableWrench { direction, rank })
        .collect()
}

/// An orthonormal basis of the span of `basis` (itself orthonormal) that uses the wrench axes
/// themselves wherever the span contains (nearly) a single axis, so that a warning can say
/// "cannot produce Fz" instead of an arbitrary mix the eigen-solver happened to return.
fn readable_basis(basis: &[Vector6<f64>]) -> Vec<Vector6<f64>> {
    let mut projector = basis
        .iter()
        .fold(Matrix6::zeros(), |sum, v| sum + v * v.transpose());
    let mut directions = Vec::new();
    for axis in 0..6 {
        // P e_axis is the null-space vector closest to the axis; P_aa is its squared cosine.
        if projector[(axis, axis)] >= SINGLE_AXIS_COSINE * SINGLE_AXIS_COSINE {
            let direction = projector.column(axis).normalize();
            projector -= direction * direction.transpose();
            directions.push(direction);
        }
    }
    let rest = projector.symmetric_eigen();
    for (i, &eigenvalue) in rest.eigenvalues.iter().enumerate() {
        // A projector's eigenvalues are 0 or 1.
        if eigenvalue > 0.5 {
            directions.push(rest.eigenvectors.column(i).into_owned());
        }
    }
    directions
        .into_iter()
        .map(|direction| largest_component_positive(direction.map(zero_round_off)))
        .collect()
}

/// Components of a unit direction below this are round-off from the eigen-solver.
const ROUND_OFF: f64 = 1e-12;

fn zero_round_off(value: f64) -> f64 {
    if value.abs() < ROUND_OFF { 0.0 } else { value }
}

/// Flips `direction` so that its largest component is positive; among components equal to
/// within round-off the first one counts, so that the sign does not depend on the last bit.
pub(super) fn largest_component_positive(direction: Vector6<f64>) -> Vector6<f64> {
    let largest = direction.amax();
    let leading = direction
        .iter()
        .find(|value| value.abs() >= largest - SIGN_TIE_TOLERANCE)
        .copied()
        .unwrap_or(0.0);
    if leading < 0.0 { -direction } else { direction }
}

/// Error unless a list parameter `name` has `expected` entries (`found` given); `layout`
/// explains the list's layout and where the expected length comes from.
pub fn check_length(
    name: &str,
    found: usize,
    expected: usize,
    layout: &str,
) -> Result<(), ParamError> {
    if found == expected {
        return Ok(());
    }
    Err(ParamError::WrongLength {
        name: name.to_owned(),
        found,
        expected: expected.to_string(),
        layout: layout.to_owned(),
    })
}
