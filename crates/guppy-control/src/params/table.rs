//! The chassis controller's parameters, each declared once: [`CONTROLLER`]. The name
//! constants ([`names`]), the known-name list, the reader of a parameter map and its writer
//! (in the configuration crate), the value checks of [`ChassisControllerParams::validate`],
//! the node's `ros2 param describe` descriptors and the README's table all come from it.
//!
//! Entries are in validation order: a parameter's rule may rely on the entries above it
//! having passed (the centre of buoyancy is judged against the motors' extent).

use nalgebra::{DVector, Matrix6, Matrix6xX, Vector3, Vector6};

use super::limits::{self, IDENTITY6};
use super::spec::{Length, Limits, Rule, Value};
use super::{
    ChassisControllerParams as P, DEFAULT_DERIVATIVE_FILTER_S, DEFAULT_DT_US, DEFAULT_GRAVITY,
    DEFAULT_HOLD_CAPTURE_SPEED, DEFAULT_HOLD_CAPTURE_TIMEOUT_S, DEFAULT_INTEGRAL_LIMIT,
    DEFAULT_QP_EPSILON, DEFAULT_RESTORING_TORQUE_FRACTION, DEFAULT_SUPPLY_VOLTAGE,
    DEFAULT_THRUST_REGULARIZATION, DEFAULT_WATER_DENSITY, MAX_DT_US, PidGains, flatten_poses,
    row_major,
};
use crate::geometry::{MotorPose, motor_coefficients};
use crate::thruster::ThrusterModel;

const PER_AXIS: Length = Length::Fixed(6, "one value per axis Fx, Fy, Fz, Tx, Ty, Tz");
const MATRIX6: Length = Length::Fixed(
    36,
    "a 6 x 6 matrix flattened row-major (rows and columns Fx, Fy, Fz, Tx, Ty, Tz)",
);
const PID: Length = Length::Fixed(3, "three gains [P, I, D]");
const ZEROS6: &[f64] = &[0.0; 6];

fn poses_from(flat: &[f64]) -> Vec<MotorPose> {
    flat.chunks_exact(5)
        .map(|row| MotorPose::from_row([row[0], row[1], row[2], row[3], row[4]]))
        .collect()
}

fn set_poses(params: &mut P, flat: &[f64]) {
    let poses = poses_from(flat);
    params.motor_coefficients = motor_coefficients(&poses);
    params.motor_poses = Some(poses);
}

fn set_coefficients(params: &mut P, flat: &[f64]) {
    params.motor_coefficients = Matrix6xX::from_row_slice(flat);
    params.motor_poses = None;
}

fn gains(values: &[f64]) -> PidGains {
    PidGains::new(values[0], values[1], values[2])
}

fn vector6(values: &[f64]) -> Vector6<f64> {
    Vector6::from_column_slice(values)
}

fn set_thruster_model(params: &mut P, name: &str) -> bool {
    ThrusterModel::from_name(name)
        .map(|model| params.thruster_model = model)
        .is_some()
}

crate::parameter_table! {
    /// Every parameter the chassis controller reads, in validation order.
    pub const CONTROLLER: [Spec<P>];

    MOTOR_POSITIONS = "motor_positions" {
        description: "Motor poses, 5 per motor: x, y, z (m, body FLU, from the centre of mass), phi, theta (deg); this or motor_coefficients is required",
        unit: "m, deg",
        runtime: true,
        why: "motor poses must be finite",
        value: Value::Reals {
            get: |p| p.motor_poses.as_deref().map(flatten_poses),
            set: set_poses,
            length: Length::PerMotor(5, "5 x N: x, y, z (m), phi, theta (deg) per motor"),
            default: None,
            limits: Limits::ANY,
        },
        rule: Some(Rule { text: limits::MOTOR_POSE_RULE, check: limits::check_motor_poses }),
    },
    MOTOR_COEFFICIENTS = "motor_coefficients" {
        description: "Motor coefficient matrix A, 6 x N row-major (row = axis Fx..Tz, column = motor: its wrench per N of thrust); this or motor_positions is required",
        unit: "N/N, N m/N",
        runtime: true,
        why: "entries are a unit force direction and a torque arm within 10 m",
        value: Value::Reals {
            get: |p| p.motor_poses.is_none().then(|| row_major(&p.motor_coefficients)),
            set: set_coefficients,
            length: Length::PerMotor(
                6,
                "6 x N row-major: rows Fx, Fy, Fz, Tx, Ty, Tz, one column per motor",
            ),
            default: None,
            limits: Limits::magnitude(limits::MAX_COEFFICIENT),
        },
        rule: None,
    },
    MOTOR_LOWER_BOUNDS = "motor_lower_bounds" {
        description: "Lower thrust bound of each motor (negative = reverse thrust)",
        unit: "N",
        runtime: true,
        why: "no thruster of a small underwater vehicle comes near 1000 N (a T200 gives about 50 N)",
        value: Value::Reals {
            get: |p| Some(p.motor_lower_bounds.as_slice().to_vec()),
            set: |p, v| p.motor_lower_bounds = DVector::from_column_slice(v),
            length: Length::PerMotor(1, "one lower thrust bound in N per motor, in motor order"),
            default: None,
            limits: Limits::magnitude(limits::MAX_THRUST_N),
        },
        rule: None,
    },
    MOTOR_UPPER_BOUNDS = "motor_upper_bounds" {
        description: "Upper thrust bound of each motor",
        unit: "N",
        runtime: true,
        why: "no thruster of a small underwater vehicle comes near 1000 N (a T200 gives about 50 N)",
        value: Value::Reals {
            get: |p| Some(p.motor_upper_bounds.as_slice().to_vec()),
            set: |p, v| p.motor_upper_bounds = DVector::from_column_slice(v),
            length: Length::PerMotor(1, "one upper thrust bound in N per motor, in motor order"),
            default: None,
            limits: Limits::magnitude(limits::MAX_THRUST_N),
        },
        rule: Some(Rule { text: "each >= its lower bound", check: limits::check_bounds_order }),
    },
    AXIS_WEIGHT_MATRIX = "axis_weight_matrix" {
        description: "Allocation weights W of |A x - s|^2_W over Fx..Tz, 6 x 6 row-major",
        unit: "",
        runtime: true,
        why: "weights are relative; larger ones only risk overflow",
        value: Value::Reals {
            get: |p| Some(row_major(&p.axis_weight_matrix)),
            set: |p, v| p.axis_weight_matrix = Matrix6::from_row_slice(v),
            length: MATRIX6,
            default: Some(&IDENTITY6),
            limits: Limits::magnitude(limits::MAX_WEIGHT),
        },
        rule: Some(Rule { text: limits::WEIGHT_RULE, check: limits::check_weights }),
    },
    THRUST_REGULARIZATION = "thrust_regularization" {
        description: "lambda of the allocation Hessian H = A'WA + lambda I: keeps opposed thrusters from fighting, biases the delivered wrench",
        unit: "",
        runtime: true,
        why: "the lambda of H = A^T W A + lambda I must be >= 0 (the seed uses 0.1)",
        value: Value::Real {
            get: |p| p.thrust_regularization,
            set: |p, v| p.thrust_regularization = v,
            default: DEFAULT_THRUST_REGULARIZATION,
            limits: Limits::NON_NEGATIVE,
        },
        rule: Some(Rule { text: limits::LAMBDA_RULE, check: limits::check_lambda }),
    },
    PID_GAINS_VEL_LINEAR = "pid_gains_vel_linear" {
        description: "[P, I, D] of the linear velocity loop (all three axes)",
        unit: "N per m/s, per m, per m/s^2",
        runtime: true,
        why: limits::GAIN_WHY,
        value: Value::Reals {
            get: |p| Some(p.pid_gains_vel_linear.to_array().to_vec()),
            set: |p, v| p.pid_gains_vel_linear = gains(v),
            length: PID,
            default: Some(&[1.0, 0.0, 0.0]),
            limits: Limits::between(0.0, limits::MAX_GAIN),
        },
        rule: None,
    },
    PID_GAINS_VEL_ANGULAR = "pid_gains_vel_angular" {
        description: "[P, I, D] of the angular velocity loop (all three axes)",
        unit: "N m per rad/s, per rad, per rad/s^2",
        runtime: true,
        why: limits::GAIN_WHY,
        value: Value::Reals {
            get: |p| Some(p.pid_gains_vel_angular.to_array().to_vec()),
            set: |p, v| p.pid_gains_vel_angular = gains(v),
            length: PID,
            default: Some(&[1.0, 0.0, 0.0]),
            limits: Limits::between(0.0, limits::MAX_GAIN),
        },
        rule: None,
    },
    PID_GAINS_POSE_LINEAR = "pid_gains_pose_linear" {
        description: "[P, I, D] of the position-hold loop (station keeping)",
        unit: "N per m, per m s, per m/s",
        runtime: true,
        why: limits::GAIN_WHY,
        value: Value::Reals {
            get: |p| Some(p.pid_gains_pose_linear.to_array().to_vec()),
            set: |p, v| p.pid_gains_pose_linear = gains(v),
            length: PID,
            default: Some(&[1.0, 0.0, 0.0]),
            limits: Limits::between(0.0, limits::MAX_GAIN),
        },
        rule: None,
    },
    PID_GAINS_POSE_ANGULAR = "pid_gains_pose_angular" {
        description: "[P, I, D] of the orientation-hold loop (station keeping)",
        unit: "N m per rad, per rad s, per rad/s",
        runtime: true,
        why: limits::GAIN_WHY,
        value: Value::Reals {
            get: |p| Some(p.pid_gains_pose_angular.to_array().to_vec()),
            set: |p, v| p.pid_gains_pose_angular = gains(v),
            length: PID,
            default: Some(&[1.0, 0.0, 0.0]),
            limits: Limits::between(0.0, limits::MAX_GAIN),
        },
        rule: None,
    },
    POSE_LOCK_DEADBAND = "pose_lock_deadband" {
        description: "Per axis x..yaw: a commanded speed below this holds the axis in place with the pose loop",
        unit: "m/s, rad/s",
        runtime: true,
        why: limits::SPEED_WHY,
        value: Value::Reals {
            get: |p| Some(p.pose_lock_deadband.as_slice().to_vec()),
            set: |p, v| p.pose_lock_deadband = vector6(v),
            length: PER_AXIS,
            default: Some(ZEROS6),
            limits: Limits::between(0.0, limits::MAX_SPEED),
        },
        rule: None,
    },
    DRAG_COEFFICIENTS = "drag_coefficients" {
        description: "Drag coefficient per axis of the feed-forward 1/2 rho C A v|v| (0 = none on that axis)",
        unit: "",
        runtime: true,
        why: "drag opposes motion (0 turns it off) and a bluff body's coefficient is about 1 (a flat plate 1.2)",
        value: Value::Reals {
            get: |p| Some(p.drag_coefficients.as_slice().to_vec()),
            set: |p, v| p.drag_coefficients = vector6(v),
            length: PER_AXIS,
            default: Some(ZEROS6),
            limits: Limits::between(0.0, limits::MAX_DRAG_COEFFICIENT),
        },
        rule: None,
    },
    DRAG_AREAS = "drag_areas" {
        description: "Drag area per axis (linear: m^2; angular: the figure that makes 1/2 rho C A w|w| a torque in N m)",
        unit: "m^2, m^3",
        runtime: true,
        why: "a small underwater vehicle's frontal area is well under 1 m^2",
        value: Value::Reals {
            get: |p| Some(p.drag_areas.as_slice().to_vec()),
            set: |p, v| p.drag_areas = vector6(v),
            length: PER_AXIS,
            default: Some(&[1.0; 6]),
            limits: Limits::between(0.0, limits::MAX_DRAG_AREA),
        },
        rule: None,
    },
    DRAG_EFFECT_MATRIX = "drag_effect_matrix" {
        description: "6 x 6 row-major: column = axis whose drag causes an effect, row = axis where it appears",
        unit: "",
        runtime: true,
        why: "an entry turns one axis's drag into another's, a fraction or a lever arm of the vehicle's size",
        value: Value::Reals {
            get: |p| Some(row_major(&p.drag_effect_matrix)),
            set: |p, v| p.drag_effect_matrix = Matrix6::from_row_slice(v),
            length: MATRIX6,
            default: Some(&IDENTITY6),
            limits: Limits::magnitude(limits::MAX_DRAG_EFFECT),
        },
        rule: None,
    },
    WATER_DENSITY = "water_density" {
        description: "Water density (fresh 1000, sea about 1025)",
        unit: "kg/m^3",
        runtime: true,
        why: "fresh water is 1000, sea water about 1025, the densest brines about 1200",
        value: Value::Real {
            get: |p| p.water_density,
            set: |p, v| p.water_density = v,
            default: DEFAULT_WATER_DENSITY,
            limits: Limits::between(0.0, limits::MAX_WATER_DENSITY),
        },
        rule: None,
    },
    ROBOT_VOLUME = "robot_volume" {
        description: "Displaced volume: buoyancy = rho g V (0 = no buoyancy compensation)",
        unit: "m^3",
        runtime: true,
        why: "0 turns buoyancy compensation off; a small underwater vehicle displaces well under 1 m^3",
        value: Value::Real {
            get: |p| p.robot_volume,
            set: |p, v| p.robot_volume = v,
            default: 0.0,
            limits: Limits::between(0.0, limits::MAX_VOLUME_M3),
        },
        rule: None,
    },
    ROBOT_MASS = "robot_mass" {
        description: "Vehicle mass: weight = m g (0 = no weight compensation)",
        unit: "kg",
        runtime: true,
        why: "0 turns weight compensation off; a small underwater vehicle weighs tens of kilograms",
        value: Value::Real {
            get: |p| p.robot_mass,
            set: |p, v| p.robot_mass = v,
            default: 0.0,
            limits: Limits::between(0.0, limits::MAX_MASS_KG),
        },
        rule: None,
    },
    CENTER_OF_BUOYANCY = "center_of_buoyancy" {
        description: "Centre of buoyancy from the centre of mass, body FLU (z > 0: self-righting)",
        unit: "m",
        runtime: true,
        why: "x, y, z in metres from the centre of mass, body FLU",
        value: Value::Reals {
            get: |p| Some(p.center_of_buoyancy.as_slice().to_vec()),
            set: |p, v| p.center_of_buoyancy = Vector3::from_column_slice(v),
            length: Length::Fixed(3, "x, y, z in metres from the centre of mass, body FLU"),
            default: Some(&[0.0; 3]),
            limits: Limits::ANY,
        },
        rule: Some(Rule { text: limits::BUOYANCY_RULE, check: limits::check_center_of_buoyancy }),
    },
    QP_EPSILON = "qp_epsilon" {
        description: "The original QP solver's tolerance: accepted for the team's files, unused (the allocator is exact)",
        unit: "",
        runtime: true,
        why: "unused",
        value: Value::Real {
            get: |p| p.qp_epsilon,
            set: |p, v| p.qp_epsilon = v,
            default: DEFAULT_QP_EPSILON,
            limits: Limits::ANY,
        },
        rule: None,
    },
    DT_US = "dt_us" {
        description: "Control period: the loop runs at 1e6 / dt_us Hz",
        unit: "us",
        runtime: true,
        why: "a loop rate of 1 MHz down to 1 Hz",
        value: Value::Integer {
            get: |p| i64::from(p.dt_us),
            set: |p, v| p.dt_us = u32::try_from(v).unwrap_or(DEFAULT_DT_US),
            default: DEFAULT_DT_US as i64,
            min: 1,
            max: MAX_DT_US as i64,
        },
        rule: None,
    },
    GRAVITY = "gravity" {
        description: "Gravitational acceleration",
        unit: "m/s^2",
        runtime: true,
        why: "9.80665 on Earth",
        value: Value::Real {
            get: |p| p.gravity,
            set: |p, v| p.gravity = v,
            default: DEFAULT_GRAVITY,
            limits: Limits::between(0.0, limits::MAX_GRAVITY),
        },
        rule: None,
    },
    THRUSTER_MODEL = "thruster_model" {
        description: "Thrust to throttle: t200 (the measured curve) or linear (the original's F / |bound|)",
        unit: "",
        runtime: true,
        why: "the thruster model must be \"t200\" (the measured T200 curve) or \"linear\" (throttle = thrust / |bound|)",
        value: Value::Choice {
            get: |p| p.thruster_model.name(),
            set: set_thruster_model,
            default: "t200",
            choices: &["t200", "linear"],
            by_index: false,
        },
        rule: None,
    },
    SUPPLY_VOLTAGE = "supply_voltage" {
        description: "Thruster supply voltage: picks the T200 curve (measured at 10 to 20 V)",
        unit: "V",
        runtime: true,
        why: "thrusters of small vehicles run on 12 to 48 V",
        value: Value::Real {
            get: |p| p.supply_voltage,
            set: |p, v| p.supply_voltage = v,
            default: DEFAULT_SUPPLY_VOLTAGE,
            limits: Limits::positive_up_to(limits::MAX_SUPPLY_VOLTAGE),
        },
        rule: Some(Rule { text: "10 to 20 V with thruster_model t200", check: limits::check_supply_voltage }),
    },
    DISABLED_MOTORS = "disabled_motors" {
        description: "Motors held at 0 N (e.g. a failed thruster); the allocator uses the others",
        unit: "",
        runtime: true,
        why: "a motor index",
        value: Value::MotorIndices {
            get: |p| p.disabled_motors.clone(),
            set: |p, v| p.disabled_motors = v,
        },
        rule: Some(Rule { text: "motors that exist", check: limits::check_disabled_motors }),
    },
    VELOCITY_INTEGRAL_LIMIT = "velocity_integral_limit" {
        description: "Largest magnitude of each velocity PID's integral term Fx..Tz",
        unit: "N, N m",
        runtime: true,
        why: limits::INTEGRAL_WHY,
        value: Value::Reals {
            get: |p| Some(p.velocity_integral_limit.as_slice().to_vec()),
            set: |p, v| p.velocity_integral_limit = vector6(v),
            length: PER_AXIS,
            default: Some(&DEFAULT_INTEGRAL_LIMIT),
            limits: Limits::between(0.0, limits::MAX_INTEGRAL_LIMIT),
        },
        rule: None,
    },
    POSE_INTEGRAL_LIMIT = "pose_integral_limit" {
        description: "Largest magnitude of each pose PID's integral term x..yaw",
        unit: "N, N m",
        runtime: true,
        why: limits::INTEGRAL_WHY,
        value: Value::Reals {
            get: |p| Some(p.pose_integral_limit.as_slice().to_vec()),
            set: |p, v| p.pose_integral_limit = vector6(v),
            length: PER_AXIS,
            default: Some(&DEFAULT_INTEGRAL_LIMIT),
            limits: Limits::between(0.0, limits::MAX_INTEGRAL_LIMIT),
        },
        rule: None,
    },
    DERIVATIVE_FILTER_S = "derivative_filter_s" {
        description: "Time constant of the first-order filter on every PID's derivative (0 = none)",
        unit: "s",
        runtime: true,
        why: limits::TIME_WHY,
        value: Value::Real {
            get: |p| p.derivative_filter_s,
            set: |p, v| p.derivative_filter_s = v,
            default: DEFAULT_DERIVATIVE_FILTER_S,
            limits: Limits::between(0.0, limits::MAX_TIME_S),
        },
        rule: None,
    },
    VELOCITY_ACCELERATION_LIMIT = "velocity_acceleration_limit" {
        description: "Command shaping: largest rate of change of a tracking axis's velocity reference (0 = derived from the largest wrench and total_mass_inertia)",
        unit: "m/s^2, rad/s^2",
        runtime: true,
        why: "0 derives it; a small vehicle accelerates at well under 1 g",
        value: Value::Reals {
            get: |p| Some(p.velocity_acceleration_limit.as_slice().to_vec()),
            set: |p, v| p.velocity_acceleration_limit = vector6(v),
            length: PER_AXIS,
            default: Some(ZEROS6),
            limits: Limits::between(0.0, limits::MAX_ACCELERATION),
        },
        rule: None,
    },
    VELOCITY_JERK_LIMIT = "velocity_jerk_limit" {
        description: "Command shaping: largest rate of change of that rate (0 = the acceleration limit reached in 0.2 s)",
        unit: "m/s^3, rad/s^3",
        runtime: true,
        why: "0 derives it from the acceleration limit",
        value: Value::Reals {
            get: |p| Some(p.velocity_jerk_limit.as_slice().to_vec()),
            set: |p, v| p.velocity_jerk_limit = vector6(v),
            length: PER_AXIS,
            default: Some(ZEROS6),
            limits: Limits::between(0.0, limits::MAX_JERK),
        },
        rule: None,
    },
    TOTAL_MASS_INERTIA = "total_mass_inertia" {
        description: "Rigid body plus added mass and inertia per axis x..yaw: the acceleration feed-forward (0 = unknown)",
        unit: "kg, kg m^2",
        runtime: true,
        why: "0 = unknown; rigid body plus added mass is at most twice the heaviest vehicle",
        value: Value::Reals {
            get: |p| Some(p.total_mass_inertia.as_slice().to_vec()),
            set: |p, v| p.total_mass_inertia = vector6(v),
            length: PER_AXIS,
            default: Some(ZEROS6),
            limits: Limits::between(0.0, 2.0 * limits::MAX_MASS_KG),
        },
        rule: None,
    },
    HOLD_CAPTURE_SPEED = "hold_capture_speed" {
        description: "Per axis: a released axis slower than this is at rest and captures its hold target",
        unit: "m/s, rad/s",
        runtime: true,
        why: limits::SPEED_WHY,
        value: Value::Reals {
            get: |p| Some(p.hold_capture_speed.as_slice().to_vec()),
            set: |p, v| p.hold_capture_speed = vector6(v),
            length: PER_AXIS,
            default: Some(&DEFAULT_HOLD_CAPTURE_SPEED),
            limits: Limits::between(0.0, limits::MAX_SPEED),
        },
        rule: None,
    },
    HOLD_CAPTURE_TIMEOUT_S = "hold_capture_timeout_s" {
        description: "Longest a released axis waits to come to rest before capturing its target anyway",
        unit: "s",
        runtime: true,
        why: limits::TIME_WHY,
        value: Value::Real {
            get: |p| p.hold_capture_timeout_s,
            set: |p, v| p.hold_capture_timeout_s = v,
            default: DEFAULT_HOLD_CAPTURE_TIMEOUT_S,
            limits: Limits::between(0.0, limits::MAX_TIME_S),
        },
        rule: None,
    },
    RESTORING_TORQUE_FRACTION = "restoring_torque_fraction" {
        description: "Fraction of the modelled buoyancy torque the restoring feed-forward cancels (the force is cancelled whole)",
        unit: "",
        runtime: true,
        why: "a fraction of the buoyancy torque",
        value: Value::Real {
            get: |p| p.restoring_torque_fraction,
            set: |p, v| p.restoring_torque_fraction = v,
            default: DEFAULT_RESTORING_TORQUE_FRACTION,
            limits: Limits::between(0.0, 1.0),
        },
        rule: None,
    },
    POSE_ERROR_LIMIT = "pose_error_limit" {
        description: "Per axis, the largest pose error the pose PID acts on (0 = no limit)",
        unit: "m, rad",
        runtime: true,
        why: "0 = no limit; a pose error beyond 1 km is no error a hold loop can act on",
        value: Value::Reals {
            get: |p| Some(p.pose_error_limit.as_slice().to_vec()),
            set: |p, v| p.pose_error_limit = vector6(v),
            length: PER_AXIS,
            default: Some(ZEROS6),
            limits: Limits::between(0.0, limits::MAX_POSE_ERROR),
        },
        rule: None,
    },
}

/// Every parameter name of [`CONTROLLER`], in table order.
pub const KNOWN: [&str; CONTROLLER.len()] = super::spec::names_of(CONTROLLER);

/// The entry of parameter `name`, if the controller has one.
pub fn spec(name: &str) -> Option<&'static super::spec::Spec<P>> {
    CONTROLLER.iter().find(|spec| spec.name == name)
}
