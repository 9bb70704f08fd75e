//! Value checks on a whole [`ChassisControllerParams`] and the warnings it deserves.

use nalgebra::{Matrix6, Matrix6xX, Vector6};

use super::error::SINGLE_AXIS_COSINE;
use super::{
    ChassisControllerParams, MAX_DT_US, PSD_TOLERANCE, ParamError, ParamWarning,
    SYMMETRY_TOLERANCE, flatten_poses, names, row_major,
};
use crate::geometry::motor_coefficients;
use crate::thruster::{T200Curve, ThrusterModel};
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
    pub fn validate(&self) -> Result<Vec<ParamWarning>, ParamError> {
        self.check_shapes()?;
        self.check_finite()?;
        self.check_non_negative()?;
        self.check_physical()?;
        self.check_geometry_consistency()?;
        self.check_bounds_order()?;
        dt_us_in_range(i64::from(self.dt_us))?;
        self.check_control_settings()?;
        check_weight_matrix(&self.axis_weight_matrix)?;
        self.check_hessian()?;

        let mut warnings = unreachable_wrench_warnings(&self.motor_coefficients);
        if self.center_of_buoyancy.z < 0.0 {
            warnings.push(ParamWarning::BuoyancyBelowMass {
                z: self.center_of_buoyancy.z,
            });
        }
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

    fn check_finite(&self) -> Result<(), ParamError> {
        if let Some(poses) = &self.motor_poses {
            finite_list(names::MOTOR_POSITIONS, &flatten_poses(poses))?;
        }
        finite_list(
            names::MOTOR_COEFFICIENTS,
            &row_major(&self.motor_coefficients),
        )?;
        finite_list(
            names::MOTOR_LOWER_BOUNDS,
            self.motor_lower_bounds.as_slice(),
        )?;
        finite_list(
            names::MOTOR_UPPER_BOUNDS,
            self.motor_upper_bounds.as_slice(),
        )?;
        finite_list(
            names::AXIS_WEIGHT_MATRIX,
            &row_major(&self.axis_weight_matrix),
        )?;
        for (name, gains) in self.pid_gains() {
            finite_list(name, &gains.to_array())?;
        }
        finite_list(
            names::POSE_LOCK_DEADBAND,
            self.pose_lock_deadband.as_slice(),
        )?;
        finite_list(names::DRAG_COEFFICIENTS, self.drag_coefficients.as_slice())?;
        finite_list(names::DRAG_AREAS, self.drag_areas.as_slice())?;
        finite_list(
            names::DRAG_EFFECT_MATRIX,
            &row_major(&self.drag_effect_matrix),
        )?;
        finite_list(
            names::CENTER_OF_BUOYANCY,
            self.center_of_buoyancy.as_slice(),
        )?;
        for (name, value) in [
            (names::WATER_DENSITY, self.water_density),
            (names::ROBOT_VOLUME, self.robot_volume),
            (names::ROBOT_MASS, self.robot_mass),
            (names::QP_EPSILON, self.qp_epsilon),
            (names::THRUST_REGULARIZATION, self.thrust_regularization),
        ] {
            if !value.is_finite() {
                return Err(non_finite(name, None, value));
            }
        }
        Ok(())
    }

    /// The settings added beyond the seed's struct: thruster model, faults, PID limits, hold.
    fn check_control_settings(&self) -> Result<(), ParamError> {
        for (name, value) in [
            (names::GRAVITY, self.gravity),
            (names::SUPPLY_VOLTAGE, self.supply_voltage),
            (names::DERIVATIVE_FILTER_S, self.derivative_filter_s),
            (names::HOLD_CAPTURE_TIMEOUT_S, self.hold_capture_timeout_s),
            (
                names::RESTORING_TORQUE_FRACTION,
                self.restoring_torque_fraction,
            ),
        ] {
            if !value.is_finite() {
                return Err(non_finite(name, None, value));
            }
        }
        let vectors = [
            (
                names::VELOCITY_INTEGRAL_LIMIT,
                &self.velocity_integral_limit,
                "an integral limit is a magnitude (N or N m) and must be >= 0",
            ),
            (
                names::POSE_INTEGRAL_LIMIT,
                &self.pose_integral_limit,
                "an integral limit is a magnitude (N or N m) and must be >= 0",
            ),
            (
                names::HOLD_CAPTURE_SPEED,
                &self.hold_capture_speed,
                "a capture speed is a magnitude (m/s or rad/s) and must be >= 0",
            ),
            (
                names::POSE_ERROR_LIMIT,
                &self.pose_error_limit,
                "a pose error limit is a magnitude (m or rad) and must be >= 0 (0 = no limit)",
            ),
            (
                names::VELOCITY_ACCELERATION_LIMIT,
                &self.velocity_acceleration_limit,
                "an acceleration limit is a magnitude (m/s^2 or rad/s^2) and must be >= 0 \
                 (0 = derived from the largest wrench and total_mass_inertia)",
            ),
            (
                names::VELOCITY_JERK_LIMIT,
                &self.velocity_jerk_limit,
                "a jerk limit is a magnitude (m/s^3 or rad/s^3) and must be >= 0 \
                 (0 = derived from the acceleration limit)",
            ),
            (
                names::TOTAL_MASS_INERTIA,
                &self.total_mass_inertia,
                "a mass (kg) or moment of inertia (kg m^2) must be >= 0 (0 = unknown)",
            ),
        ];
        for (name, values, rule) in vectors {
            finite_list(name, values.as_slice())?;
            for (index, &value) in values.iter().enumerate() {
                non_negative(name, Some(index), value, rule)?;
            }
        }
        let scalars = [
            (
                names::GRAVITY,
                self.gravity,
                "gravitational acceleration must be >= 0 m/s^2 (9.80665 on Earth)",
            ),
            (
                names::DERIVATIVE_FILTER_S,
                self.derivative_filter_s,
                "a filter time constant must be >= 0 s (0 = unfiltered)",
            ),
            (
                names::HOLD_CAPTURE_TIMEOUT_S,
                self.hold_capture_timeout_s,
                "a timeout must be >= 0 s",
            ),
            (
                names::RESTORING_TORQUE_FRACTION,
                self.restoring_torque_fraction,
                "a fraction of the buoyancy torque must be in [0, 1]",
            ),
        ];
        for (name, value, rule) in scalars {
            non_negative(name, None, value, rule)?;
        }
        if self.restoring_torque_fraction > 1.0 {
            return Err(ParamError::Invalid {
                name: names::RESTORING_TORQUE_FRACTION,
                value: format!("{:?}", self.restoring_torque_fraction),
                rule: "a fraction of the buoyancy torque must be in [0, 1]".to_owned(),
            });
        }
        self.check_thruster_and_faults()
    }

    /// The T200 curve exists at the supply voltage; every disabled motor exists.
    fn check_thruster_and_faults(&self) -> Result<(), ParamError> {
        if self.thruster_model == ThrusterModel::T200
            && let Err(error) = T200Curve::at_voltage(self.supply_voltage)
        {
            return Err(ParamError::Invalid {
                name: names::SUPPLY_VOLTAGE,
                value: format!("{:?}", self.supply_voltage),
                rule: format!("with thruster_model t200, {error}"),
            });
        }
        let motors = self.motor_count();
        if let Some(&index) = self.disabled_motors.iter().find(|&&m| m >= motors) {
            return Err(ParamError::Invalid {
                name: names::DISABLED_MOTORS,
                value: index.to_string(),
                rule: format!(
                    "a motor index must be 0 to {} (there are {motors} motors)",
                    motors - 1
                ),
            });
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

    fn check_bounds_order(&self) -> Result<(), ParamError> {
        let pairs = self
            .motor_lower_bounds
            .iter()
            .zip(self.motor_upper_bounds.iter());
        for (motor, (&lower, &upper)) in pairs.enumerate() {
            if lower > upper {
                return Err(ParamError::BoundsCrossed {
                    motor,
                    lower,
                    upper,
                });
            }
        }
        Ok(())
    }

    fn check_non_negative(&self) -> Result<(), ParamError> {
        let scalars = [
            (
                names::WATER_DENSITY,
                self.water_density,
                "a density must be >= 0 kg/m^3 (fresh water is 1000, sea water about 1025)",
            ),
            (
                names::ROBOT_VOLUME,
                self.robot_volume,
                "a displaced volume must be >= 0 m^3 (0 turns buoyancy compensation off)",
            ),
            (
                names::ROBOT_MASS,
                self.robot_mass,
                "a mass must be >= 0 kg (0 turns weight compensation off)",
            ),
            (
                names::THRUST_REGULARIZATION,
                self.thrust_regularization,
                "the lambda of H = A^T W A + lambda I must be >= 0 (the seed uses 0.1)",
            ),
        ];
        for (name, value, rule) in scalars {
            non_negative(name, None, value, rule)?;
        }
        let vectors = [
            (
                names::POSE_LOCK_DEADBAND,
                &self.pose_lock_deadband,
                "a deadband is a velocity magnitude and must be >= 0",
            ),
            (
                names::DRAG_COEFFICIENTS,
                &self.drag_coefficients,
                "a drag coefficient must be >= 0 (drag opposes motion; 0 turns it off)",
            ),
            (
                names::DRAG_AREAS,
                &self.drag_areas,
                "a drag area must be >= 0",
            ),
        ];
        for (name, values, rule) in vectors {
            for (index, &value) in values.iter().enumerate() {
                non_negative(name, Some(index), value, rule)?;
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

/// `dt_us` as a `u32` if it is 1 to [`MAX_DT_US`].
pub fn dt_us_in_range(value: i64) -> Result<u32, ParamError> {
    u32::try_from(value)
        .ok()
        .filter(|dt_us| (1..=MAX_DT_US).contains(dt_us))
        .ok_or_else(|| ParamError::OutOfRange {
            name: names::DT_US,
            value,
            rule: format!(
                "the control period must be 1 to {MAX_DT_US} microseconds (a loop rate of \
                 1 MHz down to 1 Hz)"
            ),
        })
}

fn non_finite(name: &str, index: Option<usize>, value: f64) -> ParamError {
    ParamError::NonFinite {
        name: name.to_owned(),
        index,
        value,
    }
}

fn finite_list(name: &str, values: &[f64]) -> Result<(), ParamError> {
    match values.iter().position(|value| !value.is_finite()) {
        Some(index) => Err(non_finite(name, Some(index), values[index])),
        None => Ok(()),
    }
}

fn non_negative(
    name: &'static str,
    index: Option<usize>,
    value: f64,
    rule: &'static str,
) -> Result<(), ParamError> {
    if value < 0.0 {
        return Err(ParamError::Negative {
            name,
            index,
            value,
            rule,
        });
    }
    Ok(())
}

/// W must be symmetric positive semi-definite (the allocation objective is |A x - s|^2_W).
fn check_weight_matrix(weights: &Matrix6<f64>) -> Result<(), ParamError> {
    let name = names::AXIS_WEIGHT_MATRIX;
    let scale = weights.amax();
    for row in 0..6 {
        for col in row + 1..6 {
            let (upper, lower) = (weights[(row, col)], weights[(col, row)]);
            if (upper - lower).abs() > SYMMETRY_TOLERANCE * scale {
                return Err(ParamError::NotSymmetric {
                    name,
                    row,
                    col,
                    upper,
                    lower,
                });
            }
        }
    }
    let eigenvalues = weights.symmetric_eigenvalues();
    let smallest = eigenvalues.min();
    let largest = eigenvalues.max();
    if smallest < -PSD_TOLERANCE * eigenvalues.amax() {
        return Err(ParamError::NotPositiveSemidefinite {
            name,
            smallest,
            largest,
        });
    }
    Ok(())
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
fn largest_component_positive(direction: Vector6<f64>) -> Vector6<f64> {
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
