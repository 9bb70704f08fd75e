//! The ROS 2 parameter-map layer of the chassis controller's parameters: typed values
//! ([`ParamValue`], [`ParamMap`]), the flat-list readers, the list of known names with "did
//! you mean" for unknown ones, and [`ParamMapExt`], which reads a map into a validated
//! [`ChassisControllerParams`] and writes one back.
//!
//! Parameter names and flat-list layouts are those of the team's params file (see [`names`]):
//! matrices are flattened row-major, motor poses 5 per motor. The motor geometry
//! (`motor_positions` or `motor_coefficients`, exactly one) and both bound lists are required;
//! every other parameter has a default, documented on its field of
//! [`ChassisControllerParams`].

mod error;
pub mod names;
mod read;
mod value;

use guppy_control::MAX_MOTORS;
use guppy_control::geometry::{MotorPose, motor_coefficients};
use guppy_control::params::{
    ChassisControllerParams, DEFAULT_DERIVATIVE_FILTER_S, DEFAULT_DT_US, DEFAULT_GRAVITY,
    DEFAULT_HOLD_CAPTURE_SPEED, DEFAULT_HOLD_CAPTURE_TIMEOUT_S, DEFAULT_INTEGRAL_LIMIT,
    DEFAULT_QP_EPSILON, DEFAULT_RESTORING_TORQUE_FRACTION, DEFAULT_SUPPLY_VOLTAGE,
    DEFAULT_THRUST_REGULARIZATION, DEFAULT_WATER_DENSITY, ParamError, dt_us_in_range,
    flatten_poses, row_major,
};
use nalgebra::{DVector, Matrix6, Matrix6xX, Vector3, Vector6};

pub use error::{ParamReadError, ParamReadErrorKind, ReadWarning};
pub use value::{ParamMap, ParamValue};

/// Reading [`ChassisControllerParams`] from a ROS 2 parameter map and writing them back.
pub trait ParamMapExt: Sized {
    /// Reads and validates the parameters. Unknown names are warnings, not errors.
    fn from_param_map(map: &ParamMap) -> Result<(Self, Vec<ReadWarning>), ParamReadError>;

    /// These parameters with `updates` applied (as a runtime `ros2 param set` would), read and
    /// validated as a whole. Giving either geometry parameter replaces the geometry.
    fn with_updates(&self, updates: &ParamMap) -> Result<(Self, Vec<ReadWarning>), ParamReadError>;

    /// The parameters in the params-file layout; [`Self::from_param_map`] reads it back to an
    /// equal value. The geometry is written as `motor_positions` when the poses are known,
    /// else as `motor_coefficients`.
    fn to_param_map(&self) -> ParamMap;
}

impl ParamMapExt for ChassisControllerParams {
    fn from_param_map(map: &ParamMap) -> Result<(Self, Vec<ReadWarning>), ParamReadError> {
        let mut warnings = unknown_parameter_warnings(map);
        let params = read_params(map)?;
        warnings.extend(params.validate()?.into_iter().map(ReadWarning::from));
        Ok((params, warnings))
    }

    fn with_updates(&self, updates: &ParamMap) -> Result<(Self, Vec<ReadWarning>), ParamReadError> {
        let mut map = self.to_param_map();
        if updates.contains(names::MOTOR_POSITIONS) || updates.contains(names::MOTOR_COEFFICIENTS) {
            map.remove(names::MOTOR_POSITIONS);
            map.remove(names::MOTOR_COEFFICIENTS);
        }
        map.merge(updates.clone());
        Self::from_param_map(&map)
    }

    fn to_param_map(&self) -> ParamMap {
        let mut map = ParamMap::new();
        match &self.motor_poses {
            Some(poses) => map.insert(names::MOTOR_POSITIONS, flatten_poses(poses)),
            None => map.insert(
                names::MOTOR_COEFFICIENTS,
                row_major(&self.motor_coefficients),
            ),
        };
        map.insert(
            names::MOTOR_LOWER_BOUNDS,
            self.motor_lower_bounds.as_slice(),
        );
        map.insert(
            names::MOTOR_UPPER_BOUNDS,
            self.motor_upper_bounds.as_slice(),
        );
        map.insert(
            names::AXIS_WEIGHT_MATRIX,
            row_major(&self.axis_weight_matrix),
        );
        for (name, gains) in self.pid_gains() {
            map.insert(name, gains.to_array().to_vec());
        }
        map.insert(
            names::POSE_LOCK_DEADBAND,
            self.pose_lock_deadband.as_slice(),
        );
        map.insert(names::DRAG_COEFFICIENTS, self.drag_coefficients.as_slice());
        map.insert(names::DRAG_AREAS, self.drag_areas.as_slice());
        map.insert(
            names::DRAG_EFFECT_MATRIX,
            row_major(&self.drag_effect_matrix),
        );
        map.insert(names::WATER_DENSITY, self.water_density);
        map.insert(names::ROBOT_VOLUME, self.robot_volume);
        map.insert(names::ROBOT_MASS, self.robot_mass);
        map.insert(
            names::CENTER_OF_BUOYANCY,
            self.center_of_buoyancy.as_slice(),
        );
        map.insert(names::QP_EPSILON, self.qp_epsilon);
        map.insert(names::THRUST_REGULARIZATION, self.thrust_regularization);
        map.insert(names::DT_US, i64::from(self.dt_us));
        map.insert(names::GRAVITY, self.gravity);
        map.insert(names::SUPPLY_VOLTAGE, self.supply_voltage);
        map.insert(
            names::THRUSTER_MODEL,
            ParamValue::String(self.thruster_model.name().to_owned()),
        );
        map.insert(
            names::DISABLED_MOTORS,
            ParamValue::IntegerArray(self.disabled_motors.iter().map(|&m| m as i64).collect()),
        );
        map.insert(
            names::VELOCITY_INTEGRAL_LIMIT,
            self.velocity_integral_limit.as_slice(),
        );
        map.insert(
            names::POSE_INTEGRAL_LIMIT,
            self.pose_integral_limit.as_slice(),
        );
        map.insert(names::DERIVATIVE_FILTER_S, self.derivative_filter_s);
        for (name, values) in [
            (
                names::VELOCITY_ACCELERATION_LIMIT,
                &self.velocity_acceleration_limit,
            ),
            (names::VELOCITY_JERK_LIMIT, &self.velocity_jerk_limit),
            (names::TOTAL_MASS_INERTIA, &self.total_mass_inertia),
        ] {
            map.insert(name, values.as_slice());
        }
        map.insert(
            names::HOLD_CAPTURE_SPEED,
            self.hold_capture_speed.as_slice(),
        );
        map.insert(names::HOLD_CAPTURE_TIMEOUT_S, self.hold_capture_timeout_s);
        map.insert(names::POSE_ERROR_LIMIT, self.pose_error_limit.as_slice());
        map.insert(
            names::RESTORING_TORQUE_FRACTION,
            self.restoring_torque_fraction,
        );
        map
    }
}

/// Shapes the map into the struct: types, lengths, defaults. No value checks.
fn read_params(map: &ParamMap) -> Result<ChassisControllerParams, ParamReadError> {
    let geometry = read_geometry(map)?;
    let motors = geometry.coefficients.ncols();
    let lower = read_bounds(
        map,
        names::MOTOR_LOWER_BOUNDS,
        "lower",
        motors,
        geometry.source,
    )?;
    let upper = read_bounds(
        map,
        names::MOTOR_UPPER_BOUNDS,
        "upper",
        motors,
        geometry.source,
    )?;
    let mut params = ChassisControllerParams::new(geometry.coefficients, lower, upper);
    params.motor_poses = geometry.poses;

    params.axis_weight_matrix = read::matrix6(map, names::AXIS_WEIGHT_MATRIX, Matrix6::identity())?;
    params.pid_gains_vel_linear = read::pid_gains(map, names::PID_GAINS_VEL_LINEAR)?;
    params.pid_gains_vel_angular = read::pid_gains(map, names::PID_GAINS_VEL_ANGULAR)?;
    params.pid_gains_pose_linear = read::pid_gains(map, names::PID_GAINS_POSE_LINEAR)?;
    params.pid_gains_pose_angular = read::pid_gains(map, names::PID_GAINS_POSE_ANGULAR)?;
    let per_axis = "one value per axis Fx, Fy, Fz, Tx, Ty, Tz";
    params.pose_lock_deadband =
        read::vector6(map, names::POSE_LOCK_DEADBAND, Vector6::zeros(), per_axis)?;
    params.drag_coefficients =
        read::vector6(map, names::DRAG_COEFFICIENTS, Vector6::zeros(), per_axis)?;
    params.drag_areas = read::vector6(map, names::DRAG_AREAS, Vector6::repeat(1.0), per_axis)?;
    params.drag_effect_matrix = read::matrix6(map, names::DRAG_EFFECT_MATRIX, Matrix6::identity())?;
    params.water_density = read::double(map, names::WATER_DENSITY, DEFAULT_WATER_DENSITY)?;
    params.robot_volume = read::double(map, names::ROBOT_VOLUME, 0.0)?;
    params.robot_mass = read::double(map, names::ROBOT_MASS, 0.0)?;
    params.center_of_buoyancy = read::vector3(
        map,
        names::CENTER_OF_BUOYANCY,
        Vector3::zeros(),
        "x, y, z in metres from the centre of mass, body FLU",
    )?;
    params.qp_epsilon = read::double(map, names::QP_EPSILON, DEFAULT_QP_EPSILON)?;
    params.thrust_regularization = read::double(
        map,
        names::THRUST_REGULARIZATION,
        DEFAULT_THRUST_REGULARIZATION,
    )?;
    params.dt_us = read_dt_us(map)?;
    params.gravity = read::double(map, names::GRAVITY, DEFAULT_GRAVITY)?;
    params.supply_voltage = read::double(map, names::SUPPLY_VOLTAGE, DEFAULT_SUPPLY_VOLTAGE)?;
    params.thruster_model = read::thruster_model(map)?;
    params.disabled_motors = read::motor_indices(map, names::DISABLED_MOTORS, motors)?;
    read_loop_settings(map, &mut params)?;
    Ok(params)
}

/// The settings added beyond the seed's struct: PID limits, command shaping, hold capture.
fn read_loop_settings(
    map: &ParamMap,
    params: &mut ChassisControllerParams,
) -> Result<(), ParamReadError> {
    let per_axis = "one value per axis Fx, Fy, Fz, Tx, Ty, Tz";
    params.velocity_integral_limit = read::vector6(
        map,
        names::VELOCITY_INTEGRAL_LIMIT,
        Vector6::from(DEFAULT_INTEGRAL_LIMIT),
        per_axis,
    )?;
    params.pose_integral_limit = read::vector6(
        map,
        names::POSE_INTEGRAL_LIMIT,
        Vector6::from(DEFAULT_INTEGRAL_LIMIT),
        per_axis,
    )?;
    params.derivative_filter_s =
        read::double(map, names::DERIVATIVE_FILTER_S, DEFAULT_DERIVATIVE_FILTER_S)?;
    for (name, field) in [
        (
            names::VELOCITY_ACCELERATION_LIMIT,
            &mut params.velocity_acceleration_limit,
        ),
        (names::VELOCITY_JERK_LIMIT, &mut params.velocity_jerk_limit),
        (names::TOTAL_MASS_INERTIA, &mut params.total_mass_inertia),
    ] {
        *field = read::vector6(map, name, Vector6::zeros(), per_axis)?;
    }
    params.hold_capture_speed = read::vector6(
        map,
        names::HOLD_CAPTURE_SPEED,
        Vector6::from(DEFAULT_HOLD_CAPTURE_SPEED),
        per_axis,
    )?;
    params.hold_capture_timeout_s = read::double(
        map,
        names::HOLD_CAPTURE_TIMEOUT_S,
        DEFAULT_HOLD_CAPTURE_TIMEOUT_S,
    )?;
    params.pose_error_limit =
        read::vector6(map, names::POSE_ERROR_LIMIT, Vector6::zeros(), per_axis)?;
    params.restoring_torque_fraction = read::double(
        map,
        names::RESTORING_TORQUE_FRACTION,
        DEFAULT_RESTORING_TORQUE_FRACTION,
    )?;
    Ok(())
}

/// The motor geometry as read: the coefficient matrix, the poses if given, and which
/// parameter it came from.
struct Geometry {
    coefficients: Matrix6xX<f64>,
    poses: Option<Vec<MotorPose>>,
    source: &'static str,
}

/// Values per motor in `motor_positions`.
const POSE_VALUES: usize = 5;
const POSITIONS_LAYOUT: &str = "5 x N: x, y, z (m), phi, theta (deg) per motor";
const COEFFICIENTS_LAYOUT: &str =
    "6 x N row-major: rows Fx, Fy, Fz, Tx, Ty, Tz, one column per motor";

fn read_geometry(map: &ParamMap) -> Result<Geometry, ParamReadError> {
    let has_positions = map.contains(names::MOTOR_POSITIONS);
    let has_coefficients = map.contains(names::MOTOR_COEFFICIENTS);
    match (has_positions, has_coefficients) {
        (true, true) => Err(ParamReadError::ConflictingGeometry),
        (false, false) => Err(ParamReadError::MissingGeometry),
        (true, false) => {
            let flat = required_list(map, names::MOTOR_POSITIONS)?;
            let motors = motor_count_of(
                names::MOTOR_POSITIONS,
                flat.len(),
                POSE_VALUES,
                POSITIONS_LAYOUT,
            )?;
            let poses: Vec<MotorPose> = flat
                .chunks_exact(POSE_VALUES)
                .map(|row| MotorPose::from_row([row[0], row[1], row[2], row[3], row[4]]))
                .collect();
            debug_assert_eq!(poses.len(), motors);
            Ok(Geometry {
                coefficients: motor_coefficients(&poses),
                poses: Some(poses),
                source: names::MOTOR_POSITIONS,
            })
        }
        (false, true) => {
            let flat = required_list(map, names::MOTOR_COEFFICIENTS)?;
            motor_count_of(
                names::MOTOR_COEFFICIENTS,
                flat.len(),
                6,
                COEFFICIENTS_LAYOUT,
            )?;
            Ok(Geometry {
                // Row-major, 6 rows: the column count is flat.len() / 6.
                coefficients: Matrix6xX::from_row_slice(&flat),
                poses: None,
                source: names::MOTOR_COEFFICIENTS,
            })
        }
    }
}

/// A list parameter known to be present.
fn required_list(map: &ParamMap, name: &'static str) -> Result<Vec<f64>, ParamReadError> {
    read::double_list(map, name)?.ok_or(ParamReadError::Missing {
        name,
        meaning: "the motor geometry",
    })
}

/// N from a flat per-motor list of `length` entries, `per_motor` entries per motor.
fn motor_count_of(
    name: &'static str,
    length: usize,
    per_motor: usize,
    layout: &str,
) -> Result<usize, ParamReadError> {
    if !length.is_multiple_of(per_motor) {
        return Err(ParamError::WrongLength {
            name: name.to_owned(),
            found: length,
            expected: format!("a multiple of {per_motor}"),
            layout: layout.to_owned(),
        }
        .into());
    }
    let count = length / per_motor;
    if count == 0 || count > MAX_MOTORS {
        return Err(ParamError::MotorCount { name, count }.into());
    }
    Ok(count)
}

fn read_bounds(
    map: &ParamMap,
    name: &'static str,
    which: &str,
    motors: usize,
    geometry_source: &str,
) -> Result<DVector<f64>, ParamReadError> {
    let layout = format!(
        "one {which} thrust bound in N per motor, in motor order (N = {motors} motors, from \
         {geometry_source})"
    );
    let meaning = if which == "lower" {
        "the lower thrust bound of each motor, in newtons"
    } else {
        "the upper thrust bound of each motor, in newtons"
    };
    let values = read::sized_list(map, name, motors, &layout)?
        .ok_or(ParamReadError::Missing { name, meaning })?;
    Ok(DVector::from_vec(values))
}

fn read_dt_us(map: &ParamMap) -> Result<u32, ParamReadError> {
    let value = read::integer(map, names::DT_US, i64::from(DEFAULT_DT_US))?;
    Ok(dt_us_in_range(value)?)
}

fn unknown_parameter_warnings(map: &ParamMap) -> Vec<ReadWarning> {
    map.names()
        .filter(|name| !names::is_expected(name))
        .map(|name| ReadWarning::UnknownParameter {
            name: name.to_owned(),
            did_you_mean: names::closest_known(name),
        })
        .collect()
}
