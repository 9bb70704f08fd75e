//! Physical plausibility: ranges outside which a parameter set cannot work on a small
//! underwater vehicle (every tick would fault, nothing would be delivered, a timer would
//! overflow), and the rules that involve more than one parameter. The table
//! ([`super::table::CONTROLLER`]) names them per parameter; they are checked in table order,
//! before the matrices are built from the values, so that the error names the parameter at
//! fault rather than a consequence (lambda, H).

use nalgebra::{DMatrix, Matrix6, Vector6};

use super::validate::RANK_TOLERANCE;
use super::{
    ChassisControllerParams, PSD_TOLERANCE, ParamError, ParamWarning, SYMMETRY_TOLERANCE, names,
};
use crate::thruster::{T200Curve, ThrusterModel};

/// Largest distance of a motor from the centre of mass along any body axis, m.
pub const MAX_MOTOR_OFFSET_M: f64 = 10.0;
/// Largest magnitude of a motor angle (`phi`, `theta`), degrees: one turn.
pub const MAX_MOTOR_ANGLE_DEG: f64 = 360.0;
/// Largest magnitude of a `motor_coefficients` entry: a force row is a unit direction (<= 1)
/// and a torque row r x d has |r| <= sqrt(3) * [`MAX_MOTOR_OFFSET_M`] (< 20).
pub const MAX_COEFFICIENT: f64 = 20.0;
/// Largest thrust bound magnitude, N: a T200 gives about 50 N, the largest thrusters of small
/// vehicles a few hundred.
pub const MAX_THRUST_N: f64 = 1000.0;
/// Largest magnitude of an `axis_weight_matrix` entry (weights are relative; the shipped files
/// use 1 and 16).
pub const MAX_WEIGHT: f64 = 1e6;
/// Largest PID gain (any term, any loop): 50 times the team's velocity P of 20000 N per m/s.
pub const MAX_GAIN: f64 = 1e6;
/// Largest speed figure (deadband, capture speed), m/s or rad/s: small vehicles move at
/// under 3 m/s.
pub const MAX_SPEED: f64 = 10.0;
/// Largest drag coefficient: bluff bodies are about 1, a flat plate across the flow 1.2.
pub const MAX_DRAG_COEFFICIENT: f64 = 10.0;
/// Largest drag area, m^2 (m^3 for the angular figures): ten times the frontal area of a
/// vehicle a metre across.
pub const MAX_DRAG_AREA: f64 = 10.0;
/// Largest magnitude of a `drag_effect_matrix` entry (a fraction, or a lever arm in m).
pub const MAX_DRAG_EFFECT: f64 = 10.0;
/// Heaviest vehicle, kg (small vehicles weigh tens of kilograms; 10 t is far beyond any).
pub const MAX_MASS_KG: f64 = 10_000.0;
/// Largest displaced volume, m^3 (matching [`MAX_MASS_KG`] at water's density).
pub const MAX_VOLUME_M3: f64 = 10.0;
/// Densest water, kg/m^3 (fresh 1000, sea about 1025, the densest brines about 1200).
pub const MAX_WATER_DENSITY: f64 = 1_500.0;
/// Largest gravitational acceleration, m/s^2 (Earth 9.81).
pub const MAX_GRAVITY: f64 = 30.0;
/// Highest thruster supply voltage, V (small vehicles run 12 to 48 V).
pub const MAX_SUPPLY_VOLTAGE: f64 = 60.0;
/// Largest integral limit, N or N m: far beyond the thrust of every motor together.
pub const MAX_INTEGRAL_LIMIT: f64 = 1e5;
/// Largest shaping acceleration, m/s^2 or rad/s^2 (10 g).
pub const MAX_ACCELERATION: f64 = 100.0;
/// Largest shaping jerk, m/s^3 or rad/s^3.
pub const MAX_JERK: f64 = 10_000.0;
/// Largest pose error limit, m or rad.
pub const MAX_POSE_ERROR: f64 = 1000.0;
/// Longest time constant or timeout (`derivative_filter_s`, `hold_capture_timeout_s`), s: an
/// hour, far beyond any control use and far inside what a `Duration` holds.
pub const MAX_TIME_S: f64 = 3600.0;
/// How far the centre of buoyancy may lie beyond the farthest motor, m: it is the centroid of
/// the displaced volume, inside the hull, and the hull reaches about to the motors.
pub const BUOYANCY_MARGIN_M: f64 = 0.25;
/// Below this share of a wrench delivered along A'WA's strongest direction the allocation
/// delivers (next to) nothing: lambda is then an error, not a trade.
pub const MIN_DELIVERED_FRACTION: f64 = 0.01;

/// The 6 x 6 identity, row-major (the default weight and drag effect matrices).
pub const IDENTITY6: [f64; 36] = {
    let mut identity = [0.0; 36];
    let mut k = 0;
    while k < 6 {
        identity[7 * k] = 1.0;
        k += 1;
    }
    identity
};

/// Why gains are bounded.
pub const GAIN_WHY: &str =
    "PID gains (P, I, D) must be >= 0: a negative gain pushes away from the setpoint";
/// Why speed figures are bounded.
pub const SPEED_WHY: &str = "a speed magnitude; small vehicles move at under 3 m/s";
/// Why integral limits are bounded.
pub const INTEGRAL_WHY: &str = "an integral limit is a magnitude (N or N m)";
/// Why time constants are bounded.
pub const TIME_WHY: &str = "a time in seconds (0 = none), an hour at most";

/// [`check_motor_poses`] in words.
pub const MOTOR_POSE_RULE: &str =
    "x, y, z within 10 m of the centre of mass, angles within 360 deg";
/// [`check_weights`] in words.
pub const WEIGHT_RULE: &str =
    "symmetric positive semi-definite, with a positive force and a positive torque weight";
/// [`check_lambda`] in words.
pub const LAMBDA_RULE: &str = "delivers at least 1 % of a wrench along A'WA's strongest \
                               direction; above its smallest non-zero eigenvalue: a warning";
/// [`check_center_of_buoyancy`] in words.
pub const BUOYANCY_RULE: &str =
    "within the farthest motor's distance + 0.25 m of the centre of mass";

fn invalid(name: &'static str, value: String, rule: String) -> ParamError {
    ParamError::Invalid { name, value, rule }
}

/// Each motor within [`MAX_MOTOR_OFFSET_M`] of the centre of mass on each axis, its angles
/// within [`MAX_MOTOR_ANGLE_DEG`].
pub fn check_motor_poses(params: &ChassisControllerParams) -> Result<(), ParamError> {
    let Some(poses) = &params.motor_poses else {
        return Ok(());
    };
    for (motor, pose) in poses.iter().enumerate() {
        if let Some(axis) = (0..3).find(|&a| pose.position_m[a].abs() > MAX_MOTOR_OFFSET_M) {
            return Err(invalid(
                names::MOTOR_POSITIONS,
                format!(
                    "{:?} (motor {motor}, {})",
                    pose.position_m[axis],
                    ["x", "y", "z"][axis]
                ),
                format!(
                    "a motor must be within {MAX_MOTOR_OFFSET_M} m of the centre of mass along \
                     each axis"
                ),
            ));
        }
        for (what, angle) in [("phi", pose.phi_deg), ("theta", pose.theta_deg)] {
            if angle.abs() > MAX_MOTOR_ANGLE_DEG {
                return Err(invalid(
                    names::MOTOR_POSITIONS,
                    format!("{angle:?} (motor {motor}, {what})"),
                    format!("a motor angle must be within {MAX_MOTOR_ANGLE_DEG} deg"),
                ));
            }
        }
    }
    Ok(())
}

/// Each lower thrust bound at most its upper bound.
pub fn check_bounds_order(params: &ChassisControllerParams) -> Result<(), ParamError> {
    let pairs = params
        .motor_lower_bounds
        .iter()
        .zip(params.motor_upper_bounds.iter());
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

/// W symmetric positive semi-definite (the objective is |A x - s|^2_W), with at least one
/// positive force and one positive torque weight on its diagonal.
pub fn check_weights(params: &ChassisControllerParams) -> Result<(), ParamError> {
    let w = &params.axis_weight_matrix;
    check_weight_matrix(w)?;
    for (what, axes) in [("force", 0..3), ("torque", 3..6)] {
        if !axes.clone().any(|axis| w[(axis, axis)] > 0.0) {
            let which = if what == "force" {
                "(Fx, Fy, Fz)"
            } else {
                "(Tx, Ty, Tz)"
            };
            return Err(invalid(
                names::AXIS_WEIGHT_MATRIX,
                format!("diagonal {:?}", w.diagonal().as_slice()),
                format!(
                    "at least one {what} {which} weight on the diagonal must be > 0, or the \
                     allocator is asked for no {what} at all"
                ),
            ));
        }
    }
    Ok(())
}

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

/// The eigen-decomposition of A'WA (N x N, thrust space).
fn gram_eigen(params: &ChassisControllerParams) -> nalgebra::SymmetricEigen<f64, nalgebra::Dyn> {
    let a = &params.motor_coefficients;
    let gram: DMatrix<f64> = a.transpose() * params.axis_weight_matrix * a;
    gram.symmetric_eigen()
}

/// lambda small enough that the allocation delivers something: along A'WA's strongest
/// direction (eigenvalue mu) a wrench is delivered by mu / (mu + lambda), which must be at
/// least [`MIN_DELIVERED_FRACTION`] (lambda = 1e308 delivers nothing at all).
pub fn check_lambda(params: &ChassisControllerParams) -> Result<(), ParamError> {
    let largest = gram_eigen(params).eigenvalues.max();
    let lambda = params.thrust_regularization;
    if largest <= 0.0 || largest / (largest + lambda) >= MIN_DELIVERED_FRACTION {
        return Ok(());
    }
    Err(invalid(
        names::THRUST_REGULARIZATION,
        format!("{lambda:?}"),
        format!(
            "lambda must be at most {:.4e} (99 x {largest:.4e}, the largest eigenvalue of A'WA): \
             a larger lambda delivers less than 1 % of any wrench (the shipped files use 0.1)",
            99.0 * largest
        ),
    ))
}

/// The warning for a lambda above the smallest non-zero eigenvalue mu of A'WA: along that
/// direction only mu / (mu + lambda), less than half, of a wrench is delivered. A legitimate
/// trade (integral action removes the bias), so a warning, not an error.
pub fn regularisation_warning(params: &ChassisControllerParams) -> Option<ParamWarning> {
    let eigen = gram_eigen(params);
    let largest = eigen.eigenvalues.max();
    let (index, smallest) = eigen
        .eigenvalues
        .iter()
        .copied()
        .enumerate()
        .filter(|&(_, mu)| mu > RANK_TOLERANCE * largest)
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let lambda = params.thrust_regularization;
    if lambda <= smallest {
        return None;
    }
    let wrench: Vector6<f64> = &params.motor_coefficients * eigen.eigenvectors.column(index);
    let norm = wrench.norm();
    let direction = if norm > 0.0 { wrench / norm } else { wrench };
    Some(ParamWarning::WeakAxisRegularization {
        lambda,
        eigenvalue: smallest,
        delivered: smallest / (smallest + lambda),
        direction: super::validate::largest_component_positive(direction),
    })
}

/// The vehicle's size as the motors give it: the farthest motor's distance from the centre of
/// mass, m (with `motor_coefficients` only, the largest torque arm |r x d|, which is at most
/// that distance).
pub fn motor_extent_m(params: &ChassisControllerParams) -> f64 {
    match &params.motor_poses {
        Some(poses) => poses
            .iter()
            .map(|pose| pose.position_m.norm())
            .fold(0.0, f64::max),
        None => params
            .motor_coefficients
            .column_iter()
            .map(|column| column.fixed_rows::<3>(3).norm())
            .fold(0.0, f64::max),
    }
}

/// The centre of buoyancy within the farthest motor's distance plus [`BUOYANCY_MARGIN_M`] of
/// the centre of mass: it is the centroid of the displaced volume, inside the hull.
pub fn check_center_of_buoyancy(params: &ChassisControllerParams) -> Result<(), ParamError> {
    let extent = motor_extent_m(params);
    let reach = extent + BUOYANCY_MARGIN_M;
    let distance = params.center_of_buoyancy.norm();
    if distance <= reach {
        return Ok(());
    }
    // |c| of a vector of 1e308s overflows; its largest component still says how far it is.
    let distance = if distance.is_finite() {
        distance
    } else {
        params.center_of_buoyancy.amax()
    };
    Err(invalid(
        names::CENTER_OF_BUOYANCY,
        format!("{:?}", params.center_of_buoyancy.as_slice()),
        format!(
            "the centre of buoyancy lies inside the hull: it must be within {reach:.3} m of the \
             centre of mass (the farthest motor, {extent:.3} m, + {BUOYANCY_MARGIN_M} m), not \
             {distance:.3e} m away"
        ),
    ))
}

/// With the `t200` model, the supply voltage within the measured curves.
pub fn check_supply_voltage(params: &ChassisControllerParams) -> Result<(), ParamError> {
    if params.thruster_model == ThrusterModel::T200
        && let Err(error) = T200Curve::at_voltage(params.supply_voltage)
    {
        return Err(invalid(
            names::SUPPLY_VOLTAGE,
            format!("{:?}", params.supply_voltage),
            format!("with thruster_model t200, {error}"),
        ));
    }
    Ok(())
}

/// Every disabled motor exists.
pub fn check_disabled_motors(params: &ChassisControllerParams) -> Result<(), ParamError> {
    let motors = params.motor_count();
    match params.disabled_motors.iter().find(|&&m| m >= motors) {
        Some(&index) => Err(invalid(
            names::DISABLED_MOTORS,
            index.to_string(),
            format!(
                "a motor index must be 0 to {} (there are {motors} motors)",
                motors.saturating_sub(1)
            ),
        )),
        None => Ok(()),
    }
}
