//! The ROS 2 parameter-map layer of the chassis controller's parameters: typed values
//! ([`ParamValue`], [`ParamMap`]), the reader and writer of any parameter table's fields
//! ([`read_field`], [`write_fields`]), the list of known names with "did you mean" for
//! unknown ones, the docs' Markdown table ([`markdown_table`]), and [`ParamMapExt`], which
//! reads a map into a validated [`ChassisControllerParams`] and writes one back, both through
//! the control crate's table ([`guppy_control::params::table::CONTROLLER`]).
//!
//! Parameter names and flat-list layouts are those of the team's params file (see [`names`]):
//! matrices are flattened row-major, motor poses 5 per motor. The motor geometry
//! (`motor_positions` or `motor_coefficients`, exactly one) and both bound lists are required;
//! every other parameter has a default, documented on its field of
//! [`ChassisControllerParams`].

mod docs;
mod error;
pub mod names;
mod read;
mod value;

use guppy_control::MAX_MOTORS;
use guppy_control::geometry::{MotorPose, motor_coefficients};
use guppy_control::params::table::CONTROLLER;
use guppy_control::params::{ChassisControllerParams, ParamError};
use nalgebra::{DVector, Matrix6xX};

pub use docs::{generated_table, markdown_table, table_begin, table_end, with_generated_table};
pub use error::{ParamReadError, ParamReadErrorKind, ReadWarning};
pub use read::{read_field, write_fields};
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
        write_fields(CONTROLLER, self)
    }
}

/// The parameters the geometry reader reads itself: the motor count comes from them.
const READ_FIRST: [&str; 4] = [
    names::MOTOR_POSITIONS,
    names::MOTOR_COEFFICIENTS,
    names::MOTOR_LOWER_BOUNDS,
    names::MOTOR_UPPER_BOUNDS,
];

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
    for spec in CONTROLLER {
        if !READ_FIRST.contains(&spec.name) {
            read_field(map, spec, motors, &mut params)?;
        }
    }
    Ok(params)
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

fn unknown_parameter_warnings(map: &ParamMap) -> Vec<ReadWarning> {
    map.names()
        .filter(|name| !names::is_expected(name))
        .map(|name| ReadWarning::UnknownParameter {
            name: name.to_owned(),
            did_you_mean: names::closest_known(name),
        })
        .collect()
}
