//! Why a parameter set was rejected ([`ParamError`]) and what looks wrong but is accepted
//! ([`ParamWarning`]). Errors of reading a parameter map (a missing or mistyped parameter, an
//! unknown name) belong to the configuration crate.

use std::fmt;

use nalgebra::Vector6;

use crate::{AXIS_NAMES, MAX_MOTORS};

/// A parameter set that cannot be used. Every message names the parameter, the offending value
/// and the rule it breaks.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// A list parameter has the wrong number of entries.
    #[error("{name} has {found} entries, expected {expected}: {layout}")]
    WrongLength {
        /// Parameter name.
        name: String,
        /// Number of entries given.
        found: usize,
        /// Number of entries expected, in words (e.g. `8` or `a multiple of 5`).
        expected: String,
        /// The layout of the list and where the expected length comes from.
        layout: String,
    },

    /// The geometry describes no motors or more than [`MAX_MOTORS`].
    #[error(
        "{name} describes {count} motors: the number of motors must be 1 to {MAX_MOTORS} \
         (MAX_MOTORS)"
    )]
    MotorCount {
        /// Parameter the count comes from.
        name: &'static str,
        /// Number of motors described.
        count: usize,
    },

    /// A number is NaN or infinite.
    #[error("{} = {value:?} is not finite: every number must be finite", indexed(name, *index))]
    NonFinite {
        /// Parameter name.
        name: String,
        /// Index in the flat list as written in the params file (row-major for matrices).
        index: Option<usize>,
        /// The value given.
        value: f64,
    },

    /// A value breaks a rule that is not about its sign or type.
    #[error("{name} = {value} is invalid: {rule}")]
    Invalid {
        /// Parameter name.
        name: &'static str,
        /// The value given, rendered as in YAML.
        value: String,
        /// The rule it breaks.
        rule: String,
    },

    /// A number that must not be negative is negative.
    #[error("{} = {value:?} is negative: {rule}", indexed(name, *index))]
    Negative {
        /// Parameter name.
        name: &'static str,
        /// Index in the list, for list parameters.
        index: Option<usize>,
        /// The value given.
        value: f64,
        /// The rule, with what zero means.
        rule: String,
    },

    /// A finite number outside its parameter's limits (the table's).
    #[error("{} = {value:?} is out of range: {rule}", indexed(name, *index))]
    OutOfLimits {
        /// Parameter name.
        name: &'static str,
        /// Index in the list, for list parameters.
        index: Option<usize>,
        /// The value given.
        value: f64,
        /// The limits and why.
        rule: String,
    },

    /// An integer parameter is outside its range.
    #[error("{name} = {value} is out of range: {rule}")]
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: i64,
        /// The allowed range and why.
        rule: String,
    },

    /// A motor's lower thrust bound is above its upper bound.
    #[error(
        "motor_lower_bounds[{motor}] = {lower:?} is above motor_upper_bounds[{motor}] = {upper:?}: \
         each lower bound must be <= its upper bound (equal fixes the motor at that thrust)"
    )]
    BoundsCrossed {
        /// Motor index.
        motor: usize,
        /// Lower bound, N.
        lower: f64,
        /// Upper bound, N.
        upper: f64,
    },

    /// `motor_poses` and `motor_coefficients` disagree (after a programmatic change).
    #[error(
        "motor_coefficients column {motor} does not match motor_positions motor {motor} \
         (entry {axis} is {found:?}, the pose gives {expected:?}): the coefficients must be \
         those computed from the poses"
    )]
    InconsistentGeometry {
        /// Motor index.
        motor: usize,
        /// Axis name of the entry that differs.
        axis: &'static str,
        /// Coefficient stored.
        found: f64,
        /// Coefficient computed from the pose.
        expected: f64,
    },

    /// A matrix that must be symmetric is not.
    #[error(
        "{name} is not symmetric: entry ({row}, {col}) = {upper:?} but ({col}, {row}) = {lower:?} \
         (row-major indices {} and {}): it must be symmetric (relative tolerance {SYMMETRY_TOLERANCE:e})",
        row * 6 + col, col * 6 + row
    )]
    NotSymmetric {
        /// Parameter name.
        name: &'static str,
        /// Row of the first entry (0-based).
        row: usize,
        /// Column of the first entry (0-based).
        col: usize,
        /// Entry (row, col).
        upper: f64,
        /// Entry (col, row).
        lower: f64,
    },

    /// A matrix that must be positive semi-definite has a negative eigenvalue.
    #[error(
        "{name} is not positive semi-definite: its smallest eigenvalue is {smallest:.3e} \
         (largest {largest:.3e}): a weight matrix must have no negative eigenvalue \
         (tolerance {PSD_TOLERANCE:e} x largest)"
    )]
    NotPositiveSemidefinite {
        /// Parameter name.
        name: &'static str,
        /// Smallest eigenvalue.
        smallest: f64,
        /// Largest eigenvalue.
        largest: f64,
    },

    /// The allocation Hessian H = A^T W A + lambda I is not positive definite.
    #[error(
        "H = A^T W A + thrust_regularization I ({motors} x {motors}) is not positive definite \
         with thrust_regularization = {thrust_regularization:?}: its smallest eigenvalue is \
         {smallest:.3e} (largest {largest:.3e}); the allocator needs it positive definite: raise \
         thrust_regularization (0.1 is the seed's figure)"
    )]
    HessianNotPositiveDefinite {
        /// Number of motors N (H is N x N).
        motors: usize,
        /// The lambda used.
        thrust_regularization: f64,
        /// Smallest eigenvalue of H.
        smallest: f64,
        /// Largest eigenvalue of H.
        largest: f64,
    },
}

/// Relative tolerance for the symmetry test of the weight matrix.
pub const SYMMETRY_TOLERANCE: f64 = 1e-12;
/// A weight matrix eigenvalue below `-PSD_TOLERANCE * largest` makes it indefinite.
pub const PSD_TOLERANCE: f64 = 1e-12;

fn indexed(name: &str, index: Option<usize>) -> String {
    match index {
        Some(index) => format!("{name}[{index}]"),
        None => name.to_owned(),
    }
}

/// Something accepted but probably wrong. Returned, not logged: the caller decides.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ParamWarning {
    /// The motors cannot produce any wrench along this direction (it is in the left null space
    /// of the coefficient matrix A): that part of a requested wrench is always lost.
    UnreachableWrench {
        /// Unit vector over `[Fx, Fy, Fz, Tx, Ty, Tz]`, largest component positive (the first of
        /// equally large ones).
        direction: Vector6<f64>,
        /// Rank of A (less than 6 when this warning appears).
        rank: usize,
    },

    /// The centre of buoyancy is below the centre of mass.
    BuoyancyBelowMass {
        /// `center_of_buoyancy` z, m, body FLU (negative).
        z: f64,
    },

    /// `thrust_regularization` is above the smallest non-zero eigenvalue of A'WA: along that
    /// direction less than half of a commanded wrench is delivered (integral action removes
    /// the bias; a lower lambda lets opposed thrusters fight more).
    WeakAxisRegularization {
        /// The lambda given.
        lambda: f64,
        /// The smallest non-zero eigenvalue mu of A'WA.
        eigenvalue: f64,
        /// mu / (mu + lambda): the share of a wrench along `direction` that is delivered.
        delivered: f64,
        /// The weakest wrench direction, unit vector over `[Fx, Fy, Fz, Tx, Ty, Tz]`.
        direction: Vector6<f64>,
    },
}

/// A direction component below this magnitude is treated as zero when describing it.
const DIRECTION_PRINT_TOLERANCE: f64 = 1e-6;
/// A direction whose largest component exceeds this is called by that axis's name.
pub(crate) const SINGLE_AXIS_COSINE: f64 = 0.999;

impl ParamWarning {
    /// For [`ParamWarning::UnreachableWrench`]: the axis index (0..6, see [`AXIS_NAMES`]) when
    /// the direction is (within about 2.5 degrees) a single axis.
    pub fn single_axis(&self) -> Option<usize> {
        match self {
            Self::UnreachableWrench { direction, .. } => {
                let axis = direction.iamax();
                (direction[axis].abs() >= SINGLE_AXIS_COSINE).then_some(axis)
            }
            _ => None,
        }
    }
}

/// Plain-words meaning of each wrench axis, for messages.
const AXIS_MEANINGS: [&str; 6] = [
    "surge force",
    "sway force",
    "heave force",
    "roll torque",
    "pitch torque",
    "yaw torque",
];

impl fmt::Display for ParamWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnreachableWrench { direction, rank } => {
                match self.single_axis() {
                    Some(axis) => write!(
                        f,
                        "the motors cannot produce {} ({})",
                        AXIS_NAMES[axis], AXIS_MEANINGS[axis]
                    )?,
                    None => write!(
                        f,
                        "the motors cannot produce any wrench along {}",
                        describe_direction(direction)
                    )?,
                }
                write!(
                    f,
                    ": the motor coefficient matrix has rank {rank} of 6, so this part of any \
                     requested wrench is lost"
                )
            }
            Self::BuoyancyBelowMass { z } => write!(
                f,
                "center_of_buoyancy z = {z:?} m is below the centre of mass: with Z up (body FLU) \
                 buoyancy then rolls the vehicle over instead of righting it (statically \
                 unstable); the original's file used -0.08 only together with its torque sign \
                 flips, here the centre of buoyancy of a self-righting vehicle has z > 0"
            ),
            Self::WeakAxisRegularization {
                lambda,
                eigenvalue,
                delivered,
                direction,
            } => write!(
                f,
                "thrust_regularization = {lambda:?} is above {eigenvalue:.4e}, the smallest \
                 non-zero eigenvalue of A'WA: a wrench along {} is delivered at {:.1} % \
                 (mu / (mu + lambda)); integral action removes the bias, a lambda at most \
                 {eigenvalue:.4e} delivers half or more",
                describe_direction(direction),
                100.0 * delivered
            ),
        }
    }
}

/// `[+0.707 Fx, -0.707 Tz]`: the non-negligible components, each with its axis name.
fn describe_direction(direction: &Vector6<f64>) -> String {
    let terms: Vec<String> = direction
        .iter()
        .zip(AXIS_NAMES)
        .filter(|(value, _)| value.abs() > DIRECTION_PRINT_TOLERANCE)
        .map(|(value, axis)| format!("{value:+.3} {axis}"))
        .collect();
    format!("[{}]", terms.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_axis_direction_is_named() {
        let warning = ParamWarning::UnreachableWrench {
            direction: Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
            rank: 5,
        };
        assert_eq!(warning.single_axis(), Some(5));
        assert!(
            warning
                .to_string()
                .starts_with("the motors cannot produce Tz (yaw torque)")
        );
    }

    #[test]
    fn mixed_direction_lists_components() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let warning = ParamWarning::UnreachableWrench {
            direction: Vector6::new(h, 0.0, 0.0, 0.0, 0.0, -h),
            rank: 5,
        };
        assert_eq!(warning.single_axis(), None);
        assert!(
            warning.to_string().contains("[+0.707 Fx, -0.707 Tz]"),
            "{warning}"
        );
    }
}
