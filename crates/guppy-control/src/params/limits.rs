//! Physical plausibility: ranges outside which a parameter set cannot work on a small
//! underwater vehicle (every tick would fault, nothing would be delivered, a timer would
//! overflow), checked after finiteness and before the matrices are built from the values, so
//! that the error names the parameter at fault rather than a consequence (lambda, H).

use nalgebra::DMatrix;

use super::validate::RANK_TOLERANCE;
use super::{ChassisControllerParams, ParamError, names};

/// Largest distance of a motor from the centre of mass along any body axis, m.
pub const MAX_MOTOR_OFFSET_M: f64 = 10.0;
/// Largest magnitude of a `motor_coefficients` entry: a force row is a unit direction (<= 1)
/// and a torque row r x d has |r| <= sqrt(3) * [`MAX_MOTOR_OFFSET_M`] (< 20).
pub const MAX_COEFFICIENT: f64 = 20.0;
/// Heaviest vehicle, kg (small vehicles weigh tens of kilograms; 10 t is far beyond any).
pub const MAX_MASS_KG: f64 = 10_000.0;
/// Largest displaced volume, m^3 (matching [`MAX_MASS_KG`] at water's density).
pub const MAX_VOLUME_M3: f64 = 10.0;
/// Densest water, kg/m^3 (fresh 1000, sea about 1025, the densest brines about 1200).
pub const MAX_WATER_DENSITY: f64 = 1_500.0;
/// Largest gravitational acceleration, m/s^2 (Earth 9.81).
pub const MAX_GRAVITY: f64 = 30.0;
/// Longest time constant or timeout (`derivative_filter_s`, `hold_capture_timeout_s`), s: an
/// hour, far beyond any control use and far inside what a `Duration` holds.
pub const MAX_TIME_S: f64 = 3600.0;

impl ChassisControllerParams {
    /// The plausibility rules of this module's constants.
    pub(super) fn check_physical(&self) -> Result<(), ParamError> {
        self.check_motor_geometry()?;
        let ranges = [
            (names::ROBOT_MASS, self.robot_mass, MAX_MASS_KG, "kg"),
            (names::ROBOT_VOLUME, self.robot_volume, MAX_VOLUME_M3, "m^3"),
            (
                names::WATER_DENSITY,
                self.water_density,
                MAX_WATER_DENSITY,
                "kg/m^3",
            ),
            (names::GRAVITY, self.gravity, MAX_GRAVITY, "m/s^2"),
            (
                names::DERIVATIVE_FILTER_S,
                self.derivative_filter_s,
                MAX_TIME_S,
                "s",
            ),
            (
                names::HOLD_CAPTURE_TIMEOUT_S,
                self.hold_capture_timeout_s,
                MAX_TIME_S,
                "s",
            ),
        ];
        for (name, value, max, unit) in ranges {
            if value > max {
                return Err(ParamError::Invalid {
                    name,
                    value: format!("{value:?}"),
                    rule: format!("must be at most {max} {unit} for a small underwater vehicle"),
                });
            }
        }
        self.check_total_mass_inertia()?;
        for (name, gains) in self.pid_gains() {
            for (index, value) in gains.to_array().into_iter().enumerate() {
                if value < 0.0 {
                    return Err(ParamError::Negative {
                        name,
                        index: Some(index),
                        value,
                        rule: "PID gains (P, I, D) must be >= 0: a negative gain pushes away \
                               from the setpoint",
                    });
                }
            }
        }
        self.check_weights()
    }

    /// Rigid body plus added mass can be at most twice the heaviest vehicle; the same figure
    /// bounds the moments of inertia (a 10 t vehicle 1 m across has about 10^4 kg m^2).
    fn check_total_mass_inertia(&self) -> Result<(), ParamError> {
        let max = 2.0 * MAX_MASS_KG;
        match self.total_mass_inertia.iter().position(|&v| v > max) {
            Some(index) => Err(ParamError::Invalid {
                name: names::TOTAL_MASS_INERTIA,
                value: format!("{:?} (index {index})", self.total_mass_inertia[index]),
                rule: format!(
                    "rigid body plus added mass or inertia must be at most {max} kg or kg m^2 \
                     for a small underwater vehicle"
                ),
            }),
            None => Ok(()),
        }
    }

    fn check_motor_geometry(&self) -> Result<(), ParamError> {
        if let Some(poses) = &self.motor_poses {
            for (motor, pose) in poses.iter().enumerate() {
                if let Some(axis) = (0..3).find(|&a| pose.position_m[a].abs() > MAX_MOTOR_OFFSET_M)
                {
                    return Err(ParamError::Invalid {
                        name: names::MOTOR_POSITIONS,
                        value: format!(
                            "{:?} (motor {motor}, {})",
                            pose.position_m[axis],
                            ["x", "y", "z"][axis]
                        ),
                        rule: format!(
                            "a motor must be within {MAX_MOTOR_OFFSET_M} m of the centre of \
                             mass along each axis"
                        ),
                    });
                }
            }
        }
        let largest = self.motor_coefficients.amax();
        if largest > MAX_COEFFICIENT {
            return Err(ParamError::Invalid {
                name: names::MOTOR_COEFFICIENTS,
                value: format!("{largest:?}"),
                rule: format!(
                    "entries are a unit force direction and a torque arm within \
                     {MAX_MOTOR_OFFSET_M} m, so at most {MAX_COEFFICIENT} in magnitude"
                ),
            });
        }
        Ok(())
    }

    /// At least one positive force and one positive torque weight, and lambda no larger than
    /// the smallest non-zero eigenvalue of A'WA: along that direction a wrench is delivered
    /// by the fraction mu / (mu + lambda), so a larger lambda delivers less than half of it
    /// (lambda = 1e308 delivers nothing at all).
    fn check_weights(&self) -> Result<(), ParamError> {
        let w = &self.axis_weight_matrix;
        for (what, axes) in [("force (Fx, Fy, Fz)", 0..3), ("torque (Tx, Ty, Tz)", 3..6)] {
            if !axes.clone().any(|axis| w[(axis, axis)] > 0.0) {
                return Err(ParamError::Invalid {
                    name: names::AXIS_WEIGHT_MATRIX,
                    value: format!("diagonal {:?}", w.diagonal().as_slice()),
                    rule: format!(
                        "at least one {what} weight on the diagonal must be > 0, or the \
                         allocator is asked for no {} at all",
                        what.split(' ').next().unwrap_or(what)
                    ),
                });
            }
        }
        let a = &self.motor_coefficients;
        let gram: DMatrix<f64> = a.transpose() * w * a;
        let eigenvalues = gram.symmetric_eigenvalues();
        let largest = eigenvalues.max();
        let smallest_used = eigenvalues
            .iter()
            .copied()
            .filter(|&mu| mu > RANK_TOLERANCE * largest)
            .fold(f64::INFINITY, f64::min);
        if smallest_used.is_finite() && self.thrust_regularization > smallest_used {
            return Err(ParamError::Invalid {
                name: names::THRUST_REGULARIZATION,
                value: format!("{:?}", self.thrust_regularization),
                rule: format!(
                    "lambda must be at most {smallest_used:.4e}, the smallest non-zero \
                     eigenvalue of A'WA: a larger lambda delivers less than half of a wrench \
                     along that direction (the shipped files use 0.1)"
                ),
            });
        }
        Ok(())
    }
}
