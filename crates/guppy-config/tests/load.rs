//! guppy-config: the shipped config files, the team's original layout, node-key selection and
//! every kind of file error.

use std::path::PathBuf;

use guppy_config::{
    ConfigError, DEFAULT_NODE_NAME, LoadedParams, load_params_file, parse_params_str,
};
use guppy_config::{ParamReadError, ParamValue, ReadWarning, names};
use guppy_control::params::{ParamError, ParamWarning, PidGains};
use nalgebra::{DVector, Vector3, Vector6};

const TOL: f64 = 1e-12;

fn repo_file(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative)
}

fn test_data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn load_file(path: &PathBuf) -> LoadedParams {
    load_params_file(path, DEFAULT_NODE_NAME)
        .unwrap_or_else(|error| panic!("{} should load: {error}", path.display()))
}

fn parse(text: &str) -> Result<LoadedParams, ConfigError> {
    parse_params_str(text, DEFAULT_NODE_NAME, "test.yaml")
}

fn parse_error(text: &str) -> String {
    parse(text).expect_err("should be rejected").to_string()
}

fn assert_column(loaded: &LoadedParams, motor: usize, expected: [f64; 6]) {
    for (axis, value) in expected.iter().enumerate() {
        let found = loaded.params.motor_coefficients[(axis, motor)];
        assert!(
            (found - value).abs() < TOL,
            "motor {motor} axis {axis}: {found} != {value}"
        );
    }
}

/// A small valid parameter block (one motor per axis), indented for `ros__parameters`.
const SIX_MOTORS: &str = "
    motor_coefficients: [1, 0, 0, 0, 0, 0,
                         0, 1, 0, 0, 0, 0,
                         0, 0, 1, 0, 0, 0,
                         0, 0, 0, 1, 0, 0,
                         0, 0, 0, 0, 1, 0,
                         0, 0, 0, 0, 0, 1]
    motor_lower_bounds: [-1, -1, -1, -1, -1, -1]
    motor_upper_bounds: [1, 1, 1, 1, 1, 1]
";

fn six_motor_file(node_key: &str, extra: &str) -> String {
    format!("{node_key}:\n  ros__parameters:{SIX_MOTORS}{extra}")
}

// ---------------------------------------------------------------- shipped files

/// The shipped files also carry the ROS node's own parameters (guppy-node reads them); those
/// are the only names the controller does not know.
fn assert_only_node_parameters(warnings: &[ReadWarning]) {
    const NODE: [&str; 10] = [
        "initial_state",
        "cmd_timeout",
        "odom_timeout",
        "odom_topic",
        "sim_publish_hz",
        "can_interface",
        "can_tx_hz",
        "can_bitrate",
        "can_heartbeat_timeout",
        "can_board_state_hz",
    ];
    for warning in warnings {
        match warning {
            ReadWarning::UnknownParameter { name, .. } if NODE.contains(&name.as_str()) => {}
            other => panic!("unexpected warning: {other}"),
        }
    }
}

#[test]
fn shipped_guppy_config_loads() {
    let loaded = load_file(&repo_file("config/guppy.yaml"));
    assert_only_node_parameters(&loaded.warnings);
    assert_eq!(loaded.node_keys, ["control_chassis"]);
    let params = &loaded.params;
    assert_eq!(params.motor_count(), 8);
    assert_eq!(params.motor_lower_bounds, DVector::repeat(8, -49.382));
    assert_eq!(params.motor_upper_bounds, DVector::repeat(8, 64.23356));
    assert_eq!(
        params.pid_gains_vel_linear,
        PidGains::new(400.0, 900.0, 50.0)
    );
    assert_eq!(params.pid_gains_vel_angular, PidGains::new(8.0, 12.0, 1.0));
    assert_eq!(
        params.pid_gains_pose_linear,
        PidGains::new(500.0, 300.0, 0.0)
    );
    assert_eq!(params.pid_gains_pose_angular, PidGains::new(16.0, 8.0, 0.0));
    assert_eq!(
        params.total_mass_inertia,
        Vector6::new(53.8, 56.1, 90.2, 1.54, 1.41, 1.68)
    );
    assert_eq!(params.velocity_acceleration_limit[0], 0.4);
    assert_eq!(params.velocity_jerk_limit[5], 4.0);
    assert_eq!(params.axis_weight_matrix[(3, 3)], 16.0);
    assert_eq!(params.pose_lock_deadband, Vector6::repeat(0.1));
    assert_eq!(params.robot_mass, 35.0);
    assert_eq!(params.robot_volume, 0.03963);
    assert_eq!(params.center_of_buoyancy, Vector3::new(0.0, 0.0, 0.08));
    assert_eq!(params.qp_epsilon, 0.001);
    assert_eq!(params.thrust_regularization, 0.1);
    assert_eq!(params.dt_us, 1000);
    // m0, front-left horizontal, theta -45: d = (h, -h, 0), torque r x d.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert_column(
        &loaded,
        0,
        [h, -h, 0.0, -0.0191 * h, -0.0191 * h, -(0.2789 + 0.2461) * h],
    );
    // m4, front vertical, phi -90: thrust along -z at x = 0.29 gives +Ty (nose down).
    assert_column(&loaded, 4, [0.0, 0.0, -1.0, 0.0, 0.29, 0.0]);
    // m7, left vertical at y = 0.2649: pushing down on the left rolls left side down (-Tx).
    assert_column(&loaded, 7, [0.0, 0.0, -1.0, -0.2649, 0.0, 0.0]);
}

#[test]
fn shipped_bluerov2_heavy_config_loads() {
    let loaded = load_file(&repo_file("config/bluerov2_heavy.yaml"));
    assert_only_node_parameters(&loaded.warnings);
    let params = &loaded.params;
    assert_eq!(params.motor_count(), 8);
    assert_eq!(params.robot_mass, 13.5);
    assert_eq!(params.robot_volume, 0.0134);
    assert_eq!(params.center_of_buoyancy, Vector3::new(0.0, 0.0, 0.01));
    assert_eq!(params.motor_lower_bounds, DVector::repeat(8, -39.0));
    assert_eq!(params.motor_upper_bounds, DVector::repeat(8, 50.0));
    assert_eq!(
        params.pid_gains_vel_linear,
        PidGains::new(110.0, 247.5, 15.0)
    );
    assert_eq!(params.pid_gains_pose_angular, PidGains::new(5.0, 2.5, 0.8));
    // m0 front-left horizontal at (0.156, 0.111, -0.085), theta -45.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert_column(
        &loaded,
        0,
        [h, -h, 0.0, -0.085 * h, -0.085 * h, -(0.156 + 0.111) * h],
    );
    // m4 front-left vertical at (0.12, 0.218, 0), thrust up: r x (0, 0, 1) = (y, -x, 0).
    assert_column(&loaded, 4, [0.0, 0.0, 1.0, 0.218, -0.12, 0.0]);
}

// ---------------------------------------------------------------- the team's own layout

#[test]
fn original_layout_loads_unchanged_with_only_the_buoyancy_warning() {
    let original = load_file(&test_data("guppy_original_layout.yaml"));
    assert_eq!(
        original.warnings,
        [ReadWarning::Params(ParamWarning::BuoyancyBelowMass {
            z: -0.08
        })]
    );
    // Integers where doubles are meant are read as doubles.
    assert_eq!(
        original.map.get(names::ROBOT_MASS),
        Some(&ParamValue::Integer(35))
    );
    assert_eq!(original.params.robot_mass, 35.0);
    assert_eq!(original.params.thrust_regularization, 0.1, "default");
    assert_eq!(original.params.dt_us, 1000, "default");

    // The same vehicle as our guppy.yaml: geometry, forward bounds, mass properties and
    // deadband; the centre of buoyancy's sign is corrected there, the reverse bound is the
    // data's -5.0356 kgf (the team's file rounds it to -5.04), and the gains and weights were
    // re-tuned in the simulator.
    let shipped = load_file(&repo_file("config/guppy.yaml")).params;
    let team = &original.params;
    assert_eq!(team.motor_coefficients, shipped.motor_coefficients);
    assert_eq!(team.motor_poses, shipped.motor_poses);
    assert_eq!(team.motor_upper_bounds, shipped.motor_upper_bounds);
    assert_eq!(team.motor_lower_bounds, DVector::repeat(8, -49.42552));
    assert_eq!(shipped.motor_lower_bounds, DVector::repeat(8, -49.382));
    assert_eq!(
        (team.robot_mass, team.robot_volume, team.water_density),
        (
            shipped.robot_mass,
            shipped.robot_volume,
            shipped.water_density
        )
    );
    assert_eq!(team.center_of_buoyancy.z, -shipped.center_of_buoyancy.z);
    assert_eq!(team.pose_lock_deadband, shipped.pose_lock_deadband);
    assert_eq!(team.qp_epsilon, shipped.qp_epsilon);
}

#[test]
fn older_layout_with_zero_mass_and_volume_loads() {
    let text = std::fs::read_to_string(test_data("guppy_original_layout.yaml"))
        .expect("test data readable")
        .replace("robot_volume: 0.03963", "robot_volume: 0.000")
        .replace("robot_mass: 35", "robot_mass: 0.000");
    let loaded = parse(&text).expect("older layout loads");
    assert_eq!(loaded.params.robot_mass, 0.0);
    assert_eq!(loaded.params.robot_volume, 0.0);
    assert_eq!(loaded.params.motor_count(), 8);
}

// ---------------------------------------------------------------- node keys

#[test]
fn node_key_may_have_a_leading_slash() {
    let loaded = parse(&six_motor_file("/control_chassis", "")).expect("loads");
    assert_eq!(loaded.node_keys, ["/control_chassis"]);
    assert_eq!(loaded.params.motor_count(), 6);
}

#[test]
fn namespaced_key_matches_the_bare_or_the_full_node_name() {
    let text = six_motor_file("/guppy/control_chassis", "");
    assert!(parse_params_str(&text, "control_chassis", "t.yaml").is_ok());
    assert!(parse_params_str(&text, "/guppy/control_chassis", "t.yaml").is_ok());
    let error = parse_params_str(&text, "/other/control_chassis", "t.yaml")
        .expect_err("other namespace")
        .to_string();
    assert!(error.contains("no parameters for node"), "{error}");
}

#[test]
fn two_namespaces_for_the_same_node_are_ambiguous() {
    let text = format!(
        "{}{}",
        six_motor_file("/a/control_chassis", ""),
        six_motor_file("/b/control_chassis", "")
    );
    let error = parse_error(&text);
    assert!(
        error.contains("[/a/control_chassis, /b/control_chassis]"),
        "{error}"
    );
    assert!(parse_params_str(&text, "/b/control_chassis", "t.yaml").is_ok());
}

#[test]
fn wildcard_applies_and_the_node_entry_overrides_it() {
    let text = format!(
        "/**:\n  ros__parameters:\n    robot_mass: 10.0\n    robot_volume: 0.01\n{}",
        six_motor_file("control_chassis", "    robot_mass: 35.0\n")
    );
    let loaded = parse(&text).expect("loads");
    assert_eq!(loaded.node_keys, ["/**", "control_chassis"]);
    assert_eq!(loaded.params.robot_mass, 35.0, "node entry overrides /**");
    assert_eq!(loaded.params.robot_volume, 0.01, "from /**");
}

#[test]
fn wildcard_alone_is_enough() {
    let loaded = parse(&six_motor_file("/**", "")).expect("loads");
    assert_eq!(loaded.params.motor_count(), 6);
}

#[test]
fn missing_node_lists_the_keys_found() {
    let error = parse_error(&six_motor_file("state_manager", ""));
    assert!(
        error.starts_with("test.yaml: no parameters for node control_chassis"),
        "{error}"
    );
    assert!(error.contains("[state_manager]"), "{error}");
}

#[test]
fn missing_ros_parameters_is_rejected() {
    let error = parse_error("control_chassis:\n  robot_mass: 35.0\n");
    assert!(
        error.contains("control_chassis has no ros__parameters"),
        "{error}"
    );
    assert!(error.contains("[robot_mass]"), "{error}");
}

#[test]
fn top_level_that_is_not_a_map_is_rejected() {
    let error = parse_error("- control_chassis\n");
    assert!(error.contains("the top level"), "{error}");
    assert!(error.contains("a list"), "{error}");
}

// ---------------------------------------------------------------- values and names

#[test]
fn nested_maps_flatten_to_dotted_names() {
    let loaded = parse(&six_motor_file(
        "control_chassis",
        "    extras:\n      camera:\n        exposure: 3\n",
    ))
    .expect("loads");
    assert_eq!(
        loaded.map.get("extras.camera.exposure"),
        Some(&ParamValue::Integer(3))
    );
    assert_eq!(
        loaded.warnings,
        [ReadWarning::UnknownParameter {
            name: "extras.camera.exposure".into(),
            did_you_mean: None,
        }]
    );
}

#[test]
fn unknown_key_is_a_warning_naming_it() {
    let loaded = parse(&six_motor_file(
        "control_chassis",
        "    qp_epsilom: 0.001\n",
    ))
    .expect("loads");
    let messages: Vec<String> = loaded.warnings.iter().map(ToString::to_string).collect();
    assert_eq!(
        messages,
        ["unknown parameter qp_epsilom is ignored (did you mean qp_epsilon?)"]
    );
}

#[test]
fn int_and_float_mix_is_a_double_list() {
    let loaded = parse(&six_motor_file(
        "control_chassis",
        "    pose_lock_deadband: [0, 0.1, 0, 0.1, 0, 0.1]\n",
    ))
    .expect("loads");
    assert_eq!(
        loaded.map.get(names::POSE_LOCK_DEADBAND),
        Some(&ParamValue::DoubleArray(vec![0.0, 0.1, 0.0, 0.1, 0.0, 0.1]))
    );
}

#[test]
fn list_of_lists_is_rejected_naming_the_parameter() {
    let error = parse_error(&six_motor_file(
        "control_chassis",
        "    drag_effect_matrix: [[1, 0], [0, 1]]\n",
    ));
    assert!(error.contains("parameter drag_effect_matrix"), "{error}");
    assert!(error.contains("list holding a list"), "{error}");
}

#[test]
fn strings_mixed_with_numbers_are_rejected_naming_the_parameter() {
    let error = parse_error(&six_motor_file(
        "control_chassis",
        "    drag_areas: [1, 1, one, 1, 1, 1]\n",
    ));
    assert!(error.contains("parameter drag_areas"), "{error}");
    assert!(error.contains("mixing an integer and a string"), "{error}");
}

#[test]
fn null_value_is_rejected_naming_the_parameter() {
    let error = parse_error(&six_motor_file("control_chassis", "    robot_mass:\n"));
    assert!(error.contains("parameter robot_mass"), "{error}");
    assert!(error.contains("null"), "{error}");
}

#[test]
fn dotted_and_nested_spellings_of_one_name_are_rejected() {
    let error = parse_error(&six_motor_file(
        "control_chassis",
        "    a.b: 1\n    a:\n      b: 2\n",
    ));
    assert!(error.contains("parameter a.b is given twice"), "{error}");
}

#[test]
fn infinite_value_is_rejected_by_validation_with_the_file_name() {
    let error = parse(&six_motor_file("control_chassis", "    robot_mass: .inf\n"))
        .expect_err("inf rejected");
    assert!(matches!(
        &error,
        ConfigError::Params {
            error: ParamReadError::Invalid(ParamError::NonFinite { .. }),
            ..
        }
    ));
    assert_eq!(
        error.to_string(),
        "test.yaml: robot_mass = inf is not finite: every number must be finite"
    );
}

#[test]
fn nan_in_a_list_is_rejected_with_its_index() {
    let error = parse_error(&six_motor_file(
        "control_chassis",
        "    drag_coefficients: [0, 0, 0, .nan, 0, 0]\n",
    ));
    assert!(error.contains("drag_coefficients[3] = NaN"), "{error}");
}

#[test]
fn parameter_error_is_wrapped_with_the_file_name() {
    let path = test_data("guppy_original_layout.yaml");
    let text = std::fs::read_to_string(&path)
        .expect("test data readable")
        .replace("robot_mass: 35", "robot_mass: -35");
    let error = parse_params_str(&text, DEFAULT_NODE_NAME, "guppy.yaml")
        .expect_err("negative mass")
        .to_string();
    assert!(
        error.starts_with("guppy.yaml: robot_mass = -35.0 is negative"),
        "{error}"
    );
}

// ---------------------------------------------------------------- file errors

#[test]
fn syntax_error_gives_line_and_column() {
    let text = "control_chassis:\n  ros__parameters:\n    robot_mass: [1, 2\n";
    let error = parse(text).expect_err("unclosed list");
    let ConfigError::Syntax { line, column, .. } = &error else {
        panic!("expected a syntax error, got {error:?}");
    };
    assert!(*line >= 3, "line {line}");
    assert!(*column >= 1);
    assert!(
        error
            .to_string()
            .starts_with(&format!("test.yaml:{line}:{column}: YAML syntax error")),
        "{error}"
    );
}

#[test]
fn duplicate_yaml_key_is_a_syntax_error() {
    let error = parse_error(&six_motor_file(
        "control_chassis",
        "    robot_mass: 1.0\n    robot_mass: 2.0\n",
    ));
    assert!(error.contains("YAML syntax error"), "{error}");
    assert!(error.contains("duplicated key"), "{error}");
}

#[test]
fn several_documents_are_rejected() {
    let text = format!(
        "{}---\n{}",
        six_motor_file("a", ""),
        six_motor_file("b", "")
    );
    let error = parse_error(&text);
    assert!(error.contains("2 YAML documents"), "{error}");
}

#[test]
fn unreadable_file_names_the_path_and_the_os_error() {
    let path = test_data("no_such_file.yaml");
    let error = load_params_file(&path, DEFAULT_NODE_NAME).expect_err("missing file");
    assert!(matches!(error, ConfigError::Read { .. }));
    let message = error.to_string();
    assert!(message.contains("no_such_file.yaml"), "{message}");
    assert!(message.contains("No such file"), "{message}");
}

#[test]
fn empty_file_is_rejected() {
    let error = parse_error("# only a comment\n");
    assert!(error.contains("the file has no YAML content"), "{error}");
}
