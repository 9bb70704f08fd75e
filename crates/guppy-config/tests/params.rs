//! Reading a `ParamMap` into `guppy_control::params::ChassisControllerParams` (every
//! validation rule, through the reader), the warnings and the round trip back to a `ParamMap`.

use guppy_config::{ParamMap, ParamMapExt, ParamReadError, ParamValue, ReadWarning, names};
use guppy_control::MAX_MOTORS;
use guppy_control::geometry::MotorPose;
use guppy_control::params::{ChassisControllerParams, ParamError, ParamWarning, PidGains};
use nalgebra::{DVector, Matrix6, Vector3, Vector6};

/// Guppy's eight motors (the team's controller_params.yaml), flattened 5 x 8.
const GUPPY_POSITIONS: [f64; 40] = [
    0.2789, 0.2461, -0.0191, 0.0, -45.0, //
    0.2789, -0.2461, -0.0191, 0.0, 45.0, //
    -0.2789, -0.2461, -0.0191, 0.0, 135.0, //
    -0.2789, 0.2461, -0.0191, 0.0, -135.0, //
    0.290, 0.0, -0.0243, -90.0, 0.0, //
    0.0, -0.2649, -0.0243, -90.0, 0.0, //
    -0.290, 0.0, -0.0243, -90.0, 0.0, //
    0.0, 0.2649, -0.0243, -90.0, 0.0,
];

const TOL: f64 = 1e-12;

/// Only the required parameters: Guppy's geometry and bounds.
fn minimal_guppy_map() -> ParamMap {
    let mut map = ParamMap::new();
    map.insert(names::MOTOR_POSITIONS, GUPPY_POSITIONS.to_vec());
    map.insert(names::MOTOR_LOWER_BOUNDS, vec![-49.42552; 8]);
    map.insert(names::MOTOR_UPPER_BOUNDS, vec![64.23356; 8]);
    map
}

/// Every parameter, with Guppy's figures.
fn full_guppy_map() -> ParamMap {
    let mut map = minimal_guppy_map();
    let identity: Vec<f64> = Matrix6::<f64>::identity().as_slice().to_vec();
    map.insert(names::AXIS_WEIGHT_MATRIX, identity.clone());
    map.insert(names::PID_GAINS_VEL_LINEAR, vec![20000.0, 0.0, 0.0]);
    map.insert(names::PID_GAINS_VEL_ANGULAR, vec![1000.0, 0.0, 0.0]);
    map.insert(names::PID_GAINS_POSE_LINEAR, vec![300.0, 0.0, 12.0]);
    map.insert(names::PID_GAINS_POSE_ANGULAR, vec![100.0, 0.0, 10.0]);
    map.insert(names::POSE_LOCK_DEADBAND, vec![0.1; 6]);
    map.insert(names::DRAG_COEFFICIENTS, vec![0.0; 6]);
    map.insert(names::DRAG_AREAS, vec![1.0; 6]);
    map.insert(names::DRAG_EFFECT_MATRIX, identity);
    map.insert(names::WATER_DENSITY, 1000.0);
    map.insert(names::ROBOT_VOLUME, 0.03963);
    map.insert(names::ROBOT_MASS, 35.0);
    map.insert(names::CENTER_OF_BUOYANCY, vec![0.0, 0.0, 0.08]);
    map.insert(names::QP_EPSILON, 0.001);
    map.insert(names::THRUST_REGULARIZATION, 0.1);
    map.insert(names::DT_US, 1000_i64);
    map
}

fn load(map: &ParamMap) -> (ChassisControllerParams, Vec<ReadWarning>) {
    ChassisControllerParams::from_param_map(map).expect("parameters should be accepted")
}

/// Rejects `map` and checks the message mentions every one of `needles`.
fn assert_rejected(map: &ParamMap, needles: &[&str]) -> ParamReadError {
    let error =
        ChassisControllerParams::from_param_map(map).expect_err("parameters should be rejected");
    let message = error.to_string();
    for needle in needles {
        assert!(
            message.contains(needle),
            "message lacks {needle:?}: {message}"
        );
    }
    error
}

fn with(mut map: ParamMap, name: &str, value: impl Into<ParamValue>) -> ParamMap {
    map.insert(name, value);
    map
}

fn assert_column(params: &ChassisControllerParams, motor: usize, expected: [f64; 6]) {
    for (axis, value) in expected.iter().enumerate() {
        let found = params.motor_coefficients[(axis, motor)];
        assert!(
            (found - value).abs() < TOL,
            "motor {motor} axis {axis}: {found} != {value}"
        );
    }
}

/// Motor coefficients flattened 6 x N row-major: entry [row * N + motor].
fn row_major_coefficients(columns: &[[f64; 6]]) -> Vec<f64> {
    (0..6)
        .flat_map(|row| columns.iter().map(move |column| column[row]))
        .collect()
}

fn coefficient_map(columns: &[[f64; 6]]) -> ParamMap {
    let motors = columns.len();
    let mut map = ParamMap::new();
    map.insert(names::MOTOR_COEFFICIENTS, row_major_coefficients(columns));
    map.insert(names::MOTOR_LOWER_BOUNDS, vec![-10.0; motors]);
    map.insert(names::MOTOR_UPPER_BOUNDS, vec![10.0; motors]);
    map
}

/// `count` motors, each a column with a distinct, full-rank-overall pattern.
fn distinct_columns(count: usize) -> Vec<[f64; 6]> {
    (0..count)
        .map(|motor| {
            let mut column = [0.0; 6];
            column[motor % 6] = 1.0 + motor as f64;
            column[(motor + 1) % 6] = 0.25;
            column
        })
        .collect()
}

// ---------------------------------------------------------------- accepted inputs

#[test]
fn full_guppy_parameters_load_without_warnings() {
    let (params, warnings) = load(&full_guppy_map());
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(params.motor_count(), 8);
    assert_eq!(
        params.pid_gains_vel_linear,
        PidGains::new(20000.0, 0.0, 0.0)
    );
    assert_eq!(
        params.pid_gains_pose_angular,
        PidGains::new(100.0, 0.0, 10.0)
    );
    assert_eq!(params.center_of_buoyancy, Vector3::new(0.0, 0.0, 0.08));
    assert_eq!(params.robot_volume, 0.03963);
    assert_eq!(params.qp_epsilon, 0.001);
    // m0 (front-left, theta -45): d = (h, -h, 0), torque = r x d, worked out in geometry.rs.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert_column(
        &params,
        0,
        [h, -h, 0.0, -0.0191 * h, -0.0191 * h, -(0.2789 + 0.2461) * h],
    );
    // m4 (front vertical, phi -90): thrust along -z at x = 0.29 pitches the nose down (+Ty).
    assert_column(&params, 4, [0.0, 0.0, -1.0, 0.0, 0.29, 0.0]);
    let poses = params.motor_poses.as_ref().expect("poses kept");
    assert_eq!(
        poses[4],
        MotorPose::from_row([0.290, 0.0, -0.0243, -90.0, 0.0])
    );
}

#[test]
fn optional_parameters_take_the_documented_defaults() {
    let (params, warnings) = load(&minimal_guppy_map());
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(params.axis_weight_matrix, Matrix6::identity());
    assert_eq!(params.drag_effect_matrix, Matrix6::identity());
    for gains in [
        params.pid_gains_vel_linear,
        params.pid_gains_vel_angular,
        params.pid_gains_pose_linear,
        params.pid_gains_pose_angular,
    ] {
        assert_eq!(gains, PidGains::new(1.0, 0.0, 0.0));
    }
    assert_eq!(params.pose_lock_deadband, Vector6::zeros());
    assert_eq!(params.drag_coefficients, Vector6::zeros());
    assert_eq!(params.drag_areas, Vector6::repeat(1.0));
    assert_eq!(params.water_density, 1000.0);
    assert_eq!(params.robot_volume, 0.0);
    assert_eq!(params.robot_mass, 0.0);
    assert_eq!(params.center_of_buoyancy, Vector3::zeros());
    assert_eq!(params.qp_epsilon, 1e-2);
    assert_eq!(params.thrust_regularization, 0.1);
    assert_eq!(params.dt_us, 1000);
    assert_eq!(params.loop_rate_hz(), 1000.0);
}

#[test]
fn integers_are_accepted_where_doubles_are_expected() {
    let mut map = minimal_guppy_map();
    map.insert(names::ROBOT_MASS, 35_i64);
    map.insert(names::WATER_DENSITY, 1000_i64);
    map.insert(names::PID_GAINS_VEL_LINEAR, vec![20000_i64, 0, 0]);
    map.insert(names::MOTOR_UPPER_BOUNDS, vec![64_i64; 8]);
    let (params, _) = load(&map);
    assert_eq!(params.robot_mass, 35.0);
    assert_eq!(params.water_density, 1000.0);
    assert_eq!(params.pid_gains_vel_linear.p, 20000.0);
    assert_eq!(params.motor_upper_bounds, DVector::repeat(8, 64.0));
}

#[test]
fn zero_mass_volume_and_density_are_allowed() {
    let mut map = minimal_guppy_map();
    map.insert(names::ROBOT_MASS, 0.0);
    map.insert(names::ROBOT_VOLUME, 0.0);
    map.insert(names::WATER_DENSITY, 0.0);
    let (params, _) = load(&map);
    assert_eq!((params.robot_mass, params.robot_volume), (0.0, 0.0));
}

#[test]
fn equal_lower_and_upper_bounds_fix_a_motor() {
    let mut lower = vec![-49.42552; 8];
    let mut upper = vec![64.23356; 8];
    lower[2] = 5.0;
    upper[2] = 5.0;
    let mut map = minimal_guppy_map();
    map.insert(names::MOTOR_LOWER_BOUNDS, lower);
    map.insert(names::MOTOR_UPPER_BOUNDS, upper);
    let (params, _) = load(&map);
    assert_eq!(params.motor_lower_bounds[2], params.motor_upper_bounds[2]);
}

#[test]
fn dt_us_sets_the_loop_rate() {
    let (params, _) = load(&with(minimal_guppy_map(), names::DT_US, 500_i64));
    assert_eq!(params.dt_us, 500);
    assert_eq!(params.loop_rate_hz(), 2000.0);
}

#[test]
fn psd_weights_with_a_zero_axis_are_allowed() {
    let mut weights = Matrix6::<f64>::identity();
    weights[(5, 5)] = 0.0;
    let map = with(
        minimal_guppy_map(),
        names::AXIS_WEIGHT_MATRIX,
        weights.as_slice().to_vec(),
    );
    let (params, _) = load(&map);
    assert_eq!(params.axis_weight_matrix, weights);
}

#[test]
fn zero_regularization_is_allowed_with_six_independent_motors() {
    let mut map = coefficient_map(&distinct_columns(6));
    map.insert(names::THRUST_REGULARIZATION, 0.0);
    let (params, warnings) = load(&map);
    assert_eq!(params.thrust_regularization, 0.0);
    assert!(warnings.is_empty(), "{warnings:?}");
}

// ---------------------------------------------------------------- motor_coefficients path

#[test]
fn motor_coefficients_are_read_row_major() {
    // Two motors; every entry distinct so a transposed read cannot pass.
    let columns = [
        [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        [-7.0, 8.0, -9.0, 10.0, -11.0, 12.0],
    ];
    let flat = row_major_coefficients(&columns);
    assert_eq!(
        &flat[..4],
        &[1.0, -7.0, 2.0, 8.0],
        "entries [0..N) are the Fx row"
    );
    let (params, _) = load(&coefficient_map(&columns));
    assert_eq!(params.motor_count(), 2);
    assert!(params.motor_poses.is_none());
    assert_column(&params, 0, columns[0]);
    assert_column(&params, 1, columns[1]);
}

#[test]
fn motor_coefficients_with_one_motor_load() {
    let (params, warnings) = load(&coefficient_map(&[[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]]));
    assert_eq!(params.motor_count(), 1);
    // Only Fx can be produced: five unreachable axes, each named.
    let axes: Vec<usize> = warnings
        .iter()
        .filter_map(ReadWarning::params)
        .filter_map(ParamWarning::single_axis)
        .collect();
    assert_eq!(axes, [1, 2, 3, 4, 5]);
}

#[test]
fn motor_coefficients_with_sixteen_motors_load() {
    let (params, warnings) = load(&coefficient_map(&distinct_columns(MAX_MOTORS)));
    assert_eq!(params.motor_count(), 16);
    assert!(warnings.is_empty(), "{warnings:?}");
}

#[test]
fn seventeen_motors_are_rejected() {
    let error = assert_rejected(
        &coefficient_map(&distinct_columns(17)),
        &["motor_coefficients", "17 motors", "1 to 16"],
    );
    assert!(matches!(
        error,
        ParamReadError::Invalid(ParamError::MotorCount { count: 17, .. })
    ));

    let mut map = minimal_guppy_map();
    map.insert(names::MOTOR_POSITIONS, [0.0, 0.0, 0.0, 0.0, 0.0].repeat(17));
    assert_rejected(&map, &["motor_positions", "17 motors"]);
}

#[test]
fn empty_geometry_is_rejected() {
    let map = with(
        minimal_guppy_map(),
        names::MOTOR_POSITIONS,
        Vec::<f64>::new(),
    );
    assert_rejected(&map, &["motor_positions", "0 motors", "1 to 16"]);
}

#[test]
fn motor_coefficients_length_not_a_multiple_of_six_is_rejected() {
    let mut map = coefficient_map(&distinct_columns(2));
    map.insert(names::MOTOR_COEFFICIENTS, vec![1.0; 13]);
    assert_rejected(
        &map,
        &[
            "motor_coefficients has 13 entries",
            "multiple of 6",
            "row-major",
        ],
    );
}

// ---------------------------------------------------------------- rejected inputs

#[test]
fn both_geometry_parameters_are_rejected() {
    let map = with(
        minimal_guppy_map(),
        names::MOTOR_COEFFICIENTS,
        vec![0.0; 48],
    );
    let error = assert_rejected(
        &map,
        &["motor_positions", "motor_coefficients", "exactly one"],
    );
    assert_eq!(error, ParamReadError::ConflictingGeometry);
}

#[test]
fn missing_geometry_is_rejected() {
    let mut map = minimal_guppy_map();
    map.remove(names::MOTOR_POSITIONS);
    let error = assert_rejected(&map, &["motor_positions", "motor_coefficients", "required"]);
    assert_eq!(error, ParamReadError::MissingGeometry);
}

#[test]
fn missing_bounds_are_rejected() {
    let mut map = minimal_guppy_map();
    map.remove(names::MOTOR_UPPER_BOUNDS);
    assert_rejected(&map, &["motor_upper_bounds is missing", "required"]);
}

#[test]
fn motor_positions_length_not_a_multiple_of_five_is_rejected() {
    let map = with(
        minimal_guppy_map(),
        names::MOTOR_POSITIONS,
        GUPPY_POSITIONS[..38].to_vec(),
    );
    assert_rejected(
        &map,
        &[
            "motor_positions has 38 entries",
            "a multiple of 5",
            "x, y, z (m), phi, theta (deg) per motor",
        ],
    );
}

#[test]
fn bounds_of_the_wrong_length_are_rejected() {
    let map = with(
        minimal_guppy_map(),
        names::MOTOR_UPPER_BOUNDS,
        vec![64.0; 7],
    );
    assert_rejected(
        &map,
        &[
            "motor_upper_bounds has 7 entries, expected 8",
            "per motor",
            "from motor_positions",
        ],
    );
}

#[test]
fn wrong_scalar_type_is_rejected() {
    let error = assert_rejected(
        &with(minimal_guppy_map(), names::ROBOT_MASS, "heavy"),
        &["robot_mass", "\"heavy\"", "string", "double"],
    );
    assert!(matches!(error, ParamReadError::WrongType { .. }));
}

#[test]
fn scalar_given_for_a_list_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::PID_GAINS_VEL_LINEAR, 5.0),
        &["pid_gains_vel_linear = 5.0", "double", "list of doubles"],
    );
}

#[test]
fn bool_list_given_for_doubles_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::DRAG_AREAS, vec![true; 6]),
        &["drag_areas", "bool_array", "list of doubles"],
    );
}

#[test]
fn pid_gains_of_the_wrong_length_are_rejected() {
    assert_rejected(
        &with(
            minimal_guppy_map(),
            names::PID_GAINS_POSE_LINEAR,
            vec![1.0, 2.0],
        ),
        &[
            "pid_gains_pose_linear has 2 entries, expected 3",
            "[P, I, D]",
        ],
    );
}

#[test]
fn weight_matrix_of_the_wrong_length_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::AXIS_WEIGHT_MATRIX, vec![1.0; 6]),
        &[
            "axis_weight_matrix has 6 entries, expected 36",
            "6 x 6",
            "row-major",
        ],
    );
}

#[test]
fn center_of_buoyancy_of_the_wrong_length_is_rejected() {
    assert_rejected(
        &with(
            minimal_guppy_map(),
            names::CENTER_OF_BUOYANCY,
            vec![0.0, 0.1],
        ),
        &["center_of_buoyancy has 2 entries, expected 3"],
    );
}

#[test]
fn nan_in_a_list_is_rejected_with_its_index() {
    let mut areas = vec![1.0; 6];
    areas[2] = f64::NAN;
    let error = assert_rejected(
        &with(minimal_guppy_map(), names::DRAG_AREAS, areas),
        &["drag_areas[2] = NaN", "finite"],
    );
    assert!(matches!(
        error,
        ParamReadError::Invalid(ParamError::NonFinite { index: Some(2), .. })
    ));
}

#[test]
fn infinite_motor_position_is_rejected_with_its_index() {
    let mut positions = GUPPY_POSITIONS.to_vec();
    positions[7] = f64::INFINITY;
    assert_rejected(
        &with(minimal_guppy_map(), names::MOTOR_POSITIONS, positions),
        &["motor_positions[7] = inf", "finite"],
    );
}

#[test]
fn infinite_scalar_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::WATER_DENSITY, f64::NEG_INFINITY),
        &["water_density = -inf", "finite"],
    );
}

#[test]
fn lower_bound_above_upper_bound_is_rejected() {
    let mut lower = vec![-10.0; 8];
    lower[3] = 12.0;
    let mut map = minimal_guppy_map();
    map.insert(names::MOTOR_LOWER_BOUNDS, lower);
    map.insert(names::MOTOR_UPPER_BOUNDS, vec![10.0; 8]);
    let error = assert_rejected(&map, &[]);
    assert!(
        error.to_string().starts_with(
            "motor_lower_bounds[3] = 12.0 is above motor_upper_bounds[3] = 10.0: each lower \
             bound must be <= its upper bound"
        ),
        "{error}"
    );
}

#[test]
fn negative_mass_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::ROBOT_MASS, -35.0),
        &["robot_mass = -35.0 is negative", "must be in [0, 10000] kg"],
    );
}

#[test]
fn negative_volume_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::ROBOT_VOLUME, -0.03963),
        &[
            "robot_volume = -0.03963 is negative",
            "must be in [0, 10] m^3",
        ],
    );
}

#[test]
fn negative_water_density_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::WATER_DENSITY, -1000.0),
        &[
            "water_density = -1000.0 is negative",
            "must be in [0, 1500] kg/m^3",
        ],
    );
}

#[test]
fn negative_thrust_regularization_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::THRUST_REGULARIZATION, -0.1),
        &["thrust_regularization = -0.1 is negative", ">= 0"],
    );
}

#[test]
fn negative_deadband_is_rejected() {
    let map = with(
        minimal_guppy_map(),
        names::POSE_LOCK_DEADBAND,
        vec![0.1, 0.1, 0.1, 0.1, -0.1, 0.1],
    );
    assert_rejected(
        &map,
        &[
            "pose_lock_deadband[4] = -0.1 is negative",
            "must be in [0, 10]",
        ],
    );
}

#[test]
fn negative_drag_coefficient_is_rejected() {
    let map = with(
        minimal_guppy_map(),
        names::DRAG_COEFFICIENTS,
        vec![-0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    assert_rejected(
        &map,
        &[
            "drag_coefficients[0] = -0.5 is negative",
            "must be in [0, 10]",
        ],
    );
}

#[test]
fn negative_drag_area_is_rejected() {
    let map = with(
        minimal_guppy_map(),
        names::DRAG_AREAS,
        vec![1.0, 1.0, 1.0, 1.0, 1.0, -2.0],
    );
    assert_rejected(
        &map,
        &["drag_areas[5] = -2.0 is negative", "must be in [0, 10]"],
    );
}

#[test]
fn zero_dt_us_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::DT_US, 0_i64),
        &["dt_us = 0 is out of range", "1 to 1000000"],
    );
}

#[test]
fn too_long_dt_us_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::DT_US, 2_000_000_i64),
        &["dt_us = 2000000 is out of range"],
    );
}

#[test]
fn dt_us_as_a_double_is_rejected() {
    assert_rejected(
        &with(minimal_guppy_map(), names::DT_US, 1000.0),
        &["dt_us = 1000.0", "double", "integer"],
    );
}

#[test]
fn asymmetric_weights_are_rejected() {
    let mut weights = Matrix6::<f64>::identity();
    weights[(0, 5)] = 0.5; // row 0, column 5: row-major index 5
    let error = assert_rejected(
        &with(
            minimal_guppy_map(),
            names::AXIS_WEIGHT_MATRIX,
            weights.transpose().as_slice().to_vec(),
        ),
        &[
            "axis_weight_matrix is not symmetric",
            "(0, 5) = 0.5",
            "(5, 0) = 0.0",
            "indices 5 and 30",
        ],
    );
    assert!(matches!(
        error,
        ParamReadError::Invalid(ParamError::NotSymmetric { row: 0, col: 5, .. })
    ));
}

#[test]
fn indefinite_weights_are_rejected() {
    let mut weights = Matrix6::<f64>::identity();
    weights[(2, 2)] = -2.0;
    let error = assert_rejected(
        &with(
            minimal_guppy_map(),
            names::AXIS_WEIGHT_MATRIX,
            weights.as_slice().to_vec(),
        ),
        &[
            "axis_weight_matrix is not positive semi-definite",
            "smallest eigenvalue is -2.000e0",
        ],
    );
    assert!(matches!(
        error,
        ParamReadError::Invalid(ParamError::NotPositiveSemidefinite { .. })
    ));
}

#[test]
fn symmetric_but_indefinite_weights_are_rejected() {
    // Positive diagonal, but the (Fx, Fy) block [[1, 2], [2, 1]] has eigenvalue -1.
    let mut weights = Matrix6::<f64>::identity();
    weights[(0, 1)] = 2.0;
    weights[(1, 0)] = 2.0;
    let error = assert_rejected(
        &with(
            minimal_guppy_map(),
            names::AXIS_WEIGHT_MATRIX,
            weights.as_slice().to_vec(),
        ),
        &["axis_weight_matrix is not positive semi-definite"],
    );
    let ParamReadError::Invalid(ParamError::NotPositiveSemidefinite { smallest, .. }) = error
    else {
        panic!("wrong error {error:?}");
    };
    assert!((smallest + 1.0).abs() < 1e-12, "{smallest}");
}

#[test]
fn singular_hessian_is_rejected() {
    // Eight motors, lambda 0: A^T W A is 8 x 8 of rank 6, so singular.
    let error = assert_rejected(
        &with(minimal_guppy_map(), names::THRUST_REGULARIZATION, 0.0),
        &[
            "not positive definite",
            "thrust_regularization = 0.0",
            "smallest eigenvalue",
            "raise thrust_regularization",
        ],
    );
    assert!(matches!(
        error,
        ParamReadError::Invalid(ParamError::HessianNotPositiveDefinite { motors: 8, .. })
    ));
}

// ---------------------------------------------------------------- warnings

#[test]
fn unknown_parameter_is_a_warning_with_a_suggestion() {
    let mut map = minimal_guppy_map();
    map.insert("robot_mas", 35.0);
    map.insert("camera.exposure", 3_i64);
    map.insert("use_sim_time", true);
    let (params, warnings) = load(&map);
    assert_eq!(params.robot_mass, 0.0, "the typo must not set robot_mass");
    assert_eq!(
        warnings,
        [
            ReadWarning::UnknownParameter {
                name: "camera.exposure".into(),
                did_you_mean: None,
            },
            ReadWarning::UnknownParameter {
                name: "robot_mas".into(),
                did_you_mean: Some("robot_mass"),
            },
        ]
    );
    assert_eq!(
        warnings[1].to_string(),
        "unknown parameter robot_mas is ignored (did you mean robot_mass?)"
    );
}

#[test]
fn coplanar_horizontal_motors_cannot_produce_fz_tx_ty() {
    let mut map = ParamMap::new();
    map.insert(names::MOTOR_POSITIONS, GUPPY_POSITIONS[..20].to_vec());
    map.insert(names::MOTOR_LOWER_BOUNDS, vec![-49.0; 4]);
    map.insert(names::MOTOR_UPPER_BOUNDS, vec![64.0; 4]);
    let (_, warnings) = load(&map);
    let axes: Vec<usize> = warnings
        .iter()
        .filter_map(ReadWarning::params)
        .filter_map(ParamWarning::single_axis)
        .collect();
    assert_eq!(axes, [2, 3, 4], "{warnings:?}");
    let messages: Vec<String> = warnings.iter().map(ToString::to_string).collect();
    assert!(messages[0].starts_with("the motors cannot produce Fz (heave force)"));
    assert!(messages[1].starts_with("the motors cannot produce Tx (roll torque)"));
    assert!(messages[2].starts_with("the motors cannot produce Ty (pitch torque)"));
    assert!(messages[0].contains("rank 3 of 6"), "{}", messages[0]);
    for warning in &warnings {
        let Some(ParamWarning::UnreachableWrench { direction, rank }) = warning.params() else {
            panic!("unexpected warning {warning}");
        };
        assert_eq!(*rank, 3);
        assert!((direction.norm() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn mixed_unreachable_direction_is_described_by_components() {
    // Two motors that both produce Fx + Tz together: Fx - Tz (and four axes) are lost; the
    // rank-1 span leaves a null space holding Fy, Fz, Tx, Ty and (Fx - Tz) / sqrt 2.
    let (_, warnings) = load(&coefficient_map(&[
        [1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [2.0, 0.0, 0.0, 0.0, 0.0, 2.0],
    ]));
    assert_eq!(warnings.len(), 5, "{warnings:?}");
    let mixed = warnings
        .iter()
        .find(|warning| {
            warning
                .params()
                .and_then(ParamWarning::single_axis)
                .is_none()
        })
        .expect("one mixed direction");
    assert!(
        mixed.to_string().contains("[+0.707 Fx, -0.707 Tz]"),
        "{mixed}"
    );
}

#[test]
fn full_rank_geometry_has_no_rank_warning() {
    let (_, warnings) = load(&minimal_guppy_map());
    assert!(warnings.is_empty(), "{warnings:?}");
}

#[test]
fn buoyancy_centre_below_mass_is_a_warning() {
    let map = with(
        minimal_guppy_map(),
        names::CENTER_OF_BUOYANCY,
        vec![0.0, 0.0, -0.08],
    );
    let (params, warnings) = load(&map);
    assert_eq!(params.center_of_buoyancy.z, -0.08);
    assert_eq!(
        warnings,
        [ReadWarning::Params(ParamWarning::BuoyancyBelowMass {
            z: -0.08
        })]
    );
    let message = warnings[0].to_string();
    assert!(message.contains("-0.08"), "{message}");
    assert!(message.contains("statically unstable"), "{message}");
    assert!(message.contains("sign flips"), "{message}");
}

// ---------------------------------------------------------------- round trip and updates

#[test]
fn param_map_round_trip_with_motor_positions() {
    let (params, _) = load(&full_guppy_map());
    let map = params.to_param_map();
    for (name, value) in full_guppy_map().iter() {
        assert_eq!(
            map.get(name),
            Some(value),
            "{name}: the map written holds the map read"
        );
    }
    let (again, _) = load(&map);
    assert_eq!(again, params);
}

#[test]
fn param_map_round_trip_with_motor_coefficients() {
    let mut map = coefficient_map(&distinct_columns(7));
    map.insert(names::ROBOT_MASS, 12.5);
    map.insert(names::CENTER_OF_BUOYANCY, vec![0.01, -0.02, 0.03]);
    map.insert(names::DT_US, 2500_i64);
    let (params, _) = load(&map);
    let written = params.to_param_map();
    assert!(!written.contains(names::MOTOR_POSITIONS));
    assert_eq!(
        written.get(names::MOTOR_COEFFICIENTS),
        map.get(names::MOTOR_COEFFICIENTS),
        "written row-major as read"
    );
    let (again, _) = load(&written);
    assert_eq!(again, params);
}

#[test]
fn updates_apply_on_top_of_current_parameters() {
    let (params, _) = load(&full_guppy_map());
    let updates: ParamMap = [(names::ROBOT_MASS, 36.5)].into_iter().collect();
    let (updated, warnings) = params.with_updates(&updates).expect("valid update");
    assert!(warnings.is_empty());
    assert_eq!(updated.robot_mass, 36.5);
    assert_eq!(updated.motor_coefficients, params.motor_coefficients);

    // A new geometry replaces the old one rather than conflicting with it.
    let geometry = coefficient_map(&distinct_columns(8));
    let updates: ParamMap = [(
        names::MOTOR_COEFFICIENTS,
        geometry
            .get(names::MOTOR_COEFFICIENTS)
            .cloned()
            .expect("set"),
    )]
    .into_iter()
    .collect();
    let (regeared, _) = params
        .with_updates(&updates)
        .expect("valid geometry update");
    assert!(regeared.motor_poses.is_none());
    assert_eq!(regeared.motor_coefficients[(0, 0)], 1.0);

    let bad: ParamMap = [(names::ROBOT_MASS, -1.0)].into_iter().collect();
    assert!(params.with_updates(&bad).is_err());
}
