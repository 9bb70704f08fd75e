//! Physically meaningful validation, one test per rule: each builds the bad value on Guppy's
//! shipped file and checks that loading it (what `guppy check` and the node do at start-up)
//! and a runtime update (what `ros2 param set` does, through `with_updates`) are both refused
//! with an error naming the parameter, the value and the rule. A sweep over the table checks
//! that every limit it declares is enforced both ways, so a new parameter is covered too.

use guppy_config::{
    ConfigError, DEFAULT_NODE_NAME, ParamMap, ParamMapExt, ParamValue, parse_params_str,
    read_param_map,
};
use guppy_control::params::ChassisControllerParams;
use guppy_control::params::spec::{Limits, Value};
use guppy_control::params::table::CONTROLLER;

const GUPPY: &str = include_str!("../../../config/guppy.yaml");

/// Guppy's file with the first `from` replaced by `to`; the error message of loading it.
fn error_with(from: &str, to: &str) -> String {
    assert!(GUPPY.contains(from), "config/guppy.yaml has no {from:?}");
    let text = GUPPY.replacen(from, to, 1);
    match parse_params_str(&text, DEFAULT_NODE_NAME, "guppy.yaml") {
        Ok(_) => panic!("{to:?} was accepted"),
        Err(ConfigError::Params { error, .. }) => error.to_string(),
        Err(other) => panic!("{to:?}: not a parameter error: {other}"),
    }
}

fn assert_blames(message: &str, parameter: &str) {
    assert!(
        message.starts_with(parameter),
        "expected {parameter} to be blamed: {message}"
    );
}

fn guppy_map() -> ParamMap {
    read_param_map(GUPPY, DEFAULT_NODE_NAME, "guppy.yaml").expect("reads")
}

fn guppy() -> ChassisControllerParams {
    parse_params_str(GUPPY, DEFAULT_NODE_NAME, "guppy.yaml")
        .expect("loads")
        .params
}

/// Setting `name` to `value` is refused at load (the file's map with the value in it) and as a
/// runtime update of the loaded parameters, both errors starting with `blamed` (the
/// parameter, with its index) and containing `value_text` and `rule`.
fn assert_refused(name: &str, value: ParamValue, blamed: &str, value_text: &str, rule: &str) {
    let mut map = guppy_map();
    if name == "motor_coefficients" {
        map.remove("motor_positions");
    }
    map.insert(name, value.clone());
    let at_load = ChassisControllerParams::from_param_map(&map)
        .map(|_| ())
        .expect_err("refused at load")
        .to_string();
    let mut update = ParamMap::new();
    update.insert(name, value);
    let at_run_time = guppy()
        .with_updates(&update)
        .map(|_| ())
        .expect_err("refused at run time")
        .to_string();
    for message in [&at_load, &at_run_time] {
        assert!(message.starts_with(blamed), "{blamed}: {message}");
        assert!(message.contains(value_text), "{value_text}: {message}");
        assert!(message.contains(rule), "{rule}: {message}");
    }
    assert_eq!(
        at_load, at_run_time,
        "the same rule at load and at run time"
    );
}

/// Guppy's list `name` with entry `index` set to `value`.
fn list_with(name: &str, index: usize, value: f64) -> ParamValue {
    let mut list = guppy_map()
        .get(name)
        .and_then(ParamValue::as_f64_list)
        .unwrap_or_else(|| {
            let p = guppy().to_param_map();
            p.get(name)
                .and_then(ParamValue::as_f64_list)
                .expect("a list")
        });
    list[index] = value;
    ParamValue::DoubleArray(list)
}

/// One test per rule: `name: parameter = value => blamed, value text, rule text`.
macro_rules! refused {
    ($($test:ident: $name:literal = $value:expr => $blamed:literal, $text:literal, $rule:literal;)*) => {
        $(
            #[test]
            fn $test() {
                assert_refused($name, $value, $blamed, $text, $rule);
            }
        )*
    };
}

refused! {
    motor_far_away: "motor_positions" = list_with("motor_positions", 20, 11.0)
        => "motor_positions", "11.0 (motor 4, x)", "within 10 m";
    motor_angle_beyond_a_turn: "motor_positions" = list_with("motor_positions", 4, 1e308)
        => "motor_positions", "(motor 0, theta)", "within 360 deg";
    huge_coefficient: "motor_coefficients" = {
        let mut flat = guppy_control::params::row_major(&guppy().motor_coefficients);
        flat[3 * 8] = 25.0;
        ParamValue::DoubleArray(flat)
    } => "motor_coefficients[24]", "25.0", "at most 20 in magnitude";
    huge_lower_bound: "motor_lower_bounds" = list_with("motor_lower_bounds", 2, -2000.0)
        => "motor_lower_bounds[2]", "-2000.0", "at most 1000 N in magnitude";
    huge_upper_bound: "motor_upper_bounds" = list_with("motor_upper_bounds", 7, 1e308)
        => "motor_upper_bounds[7]", "1e308", "at most 1000 N in magnitude";
    crossed_bounds: "motor_upper_bounds" = list_with("motor_upper_bounds", 1, -60.0)
        => "motor_lower_bounds[1]", "-60.0", "each lower bound must be <= its upper bound";
    huge_weight: "axis_weight_matrix" = list_with("axis_weight_matrix", 0, 1e308)
        => "axis_weight_matrix[0]", "1e308", "at most 1000000 in magnitude";
    asymmetric_weights: "axis_weight_matrix" = list_with("axis_weight_matrix", 1, 0.5)
        => "axis_weight_matrix is not symmetric", "0.5", "must be symmetric";
    no_force_weight: "axis_weight_matrix" = {
        let mut list = list_with("axis_weight_matrix", 0, 0.0);
        if let ParamValue::DoubleArray(values) = &mut list {
            values[7] = 0.0;
            values[14] = 0.0;
        }
        list
    } => "axis_weight_matrix", "diagonal [0.0, 0.0, 0.0, 16.0", "force (Fx, Fy, Fz) weight";
    negative_lambda: "thrust_regularization" = ParamValue::Double(-0.1)
        => "thrust_regularization", "-0.1", "must be >= 0";
    lambda_that_delivers_nothing: "thrust_regularization" = ParamValue::Double(1e308)
        => "thrust_regularization", "1e308", "less than 1 % of any wrench";
    negative_gain: "pid_gains_vel_linear" = list_with("pid_gains_vel_linear", 1, -900.0)
        => "pid_gains_vel_linear[1]", "-900.0", "PID gains";
    huge_gain: "pid_gains_pose_angular" = list_with("pid_gains_pose_angular", 0, 1e308)
        => "pid_gains_pose_angular[0]", "1e308", "in [0, 1000000]";
    huge_deadband: "pose_lock_deadband" = list_with("pose_lock_deadband", 5, 100.0)
        => "pose_lock_deadband[5]", "100.0", "in [0, 10]";
    huge_drag_coefficient: "drag_coefficients" = list_with("drag_coefficients", 0, 1e308)
        => "drag_coefficients[0]", "1e308", "in [0, 10]";
    huge_drag_area: "drag_areas" = list_with("drag_areas", 1, 1e308)
        => "drag_areas[1]", "1e308", "in [0, 10]";
    huge_drag_effect: "drag_effect_matrix" = list_with("drag_effect_matrix", 5, 1e308)
        => "drag_effect_matrix[5]", "1e308", "at most 10 in magnitude";
    dense_water: "water_density" = ParamValue::Double(1e5)
        => "water_density", "100000.0", "in [0, 1500] kg/m^3";
    huge_volume: "robot_volume" = ParamValue::Double(1e6)
        => "robot_volume", "1000000.0", "in [0, 10] m^3";
    huge_mass: "robot_mass" = ParamValue::Double(1e308)
        => "robot_mass", "1e308", "in [0, 10000] kg";
    buoyancy_far_outside: "center_of_buoyancy" = ParamValue::DoubleArray(vec![1e308, 0.0, 0.0])
        => "center_of_buoyancy", "[1e308, 0.0, 0.0]", "inside the hull";
    buoyancy_just_outside: "center_of_buoyancy" = ParamValue::DoubleArray(vec![0.0, 0.7, 0.0])
        => "center_of_buoyancy", "[0.0, 0.7, 0.0]", "within 0.622 m";
    zero_period: "dt_us" = ParamValue::Integer(0)
        => "dt_us", "0", "must be 1 to 1000000 us";
    huge_gravity: "gravity" = ParamValue::Double(1e10)
        => "gravity", "10000000000.0", "in [0, 30] m/s^2";
    voltage_off_the_t200_curve: "supply_voltage" = ParamValue::Double(25.0)
        => "supply_voltage", "25.0", "with thruster_model t200";
    huge_voltage: "supply_voltage" = ParamValue::Double(1e308)
        => "supply_voltage", "1e308", "at most 60 V";
    unknown_thruster_model: "thruster_model" = ParamValue::from("pwm")
        => "thruster_model", "\"pwm\"", "\"t200\"";
    missing_motor_disabled: "disabled_motors" = ParamValue::IntegerArray(vec![8])
        => "disabled_motors", "8", "0 to 7";
    huge_integral_limit: "velocity_integral_limit" = list_with("velocity_integral_limit", 3, 1e6)
        => "velocity_integral_limit[3]", "1000000.0", "in [0, 100000]";
    huge_pose_integral_limit: "pose_integral_limit" = list_with("pose_integral_limit", 0, 1e308)
        => "pose_integral_limit[0]", "1e308", "in [0, 100000]";
    long_derivative_filter: "derivative_filter_s" = ParamValue::Double(1e300)
        => "derivative_filter_s", "1e300", "in [0, 3600] s";
    huge_acceleration_limit: "velocity_acceleration_limit" = list_with("velocity_acceleration_limit", 0, 1e3)
        => "velocity_acceleration_limit[0]", "1000.0", "in [0, 100]";
    huge_jerk_limit: "velocity_jerk_limit" = list_with("velocity_jerk_limit", 4, 1e5)
        => "velocity_jerk_limit[4]", "100000.0", "in [0, 10000]";
    huge_inertia: "total_mass_inertia" = list_with("total_mass_inertia", 2, 1e300)
        => "total_mass_inertia[2]", "1e300", "in [0, 20000]";
    huge_capture_speed: "hold_capture_speed" = list_with("hold_capture_speed", 0, 100.0)
        => "hold_capture_speed[0]", "100.0", "in [0, 10]";
    long_capture_timeout: "hold_capture_timeout_s" = ParamValue::Double(1e20)
        => "hold_capture_timeout_s", "1e20", "in [0, 3600] s";
    restoring_fraction_above_one: "restoring_torque_fraction" = ParamValue::Double(1.5)
        => "restoring_torque_fraction", "1.5", "in [0, 1]";
    huge_pose_error_limit: "pose_error_limit" = list_with("pose_error_limit", 0, 1e4)
        => "pose_error_limit[0]", "10000.0", "in [0, 1000]";
}

/// A value just outside each end of every finite limit the table declares: refused at load
/// and at run time, blaming that parameter.
#[test]
fn every_limit_in_the_table_is_enforced_at_load_and_at_run_time() {
    let base = guppy().to_param_map();
    let mut checked = 0;
    for spec in CONTROLLER {
        let limits = match &spec.value {
            Value::Real { limits, .. } | Value::Reals { limits, .. } => *limits,
            _ => continue,
        };
        for bad in outside(&limits) {
            let value = match base.get(spec.name) {
                Some(ParamValue::DoubleArray(list)) => {
                    let mut list = list.clone();
                    list[0] = bad;
                    ParamValue::DoubleArray(list)
                }
                Some(_) => ParamValue::Double(bad),
                None => continue,
            };
            let mut map = base.clone();
            map.insert(spec.name, value.clone());
            let mut update = ParamMap::new();
            update.insert(spec.name, value);
            let at_load = ChassisControllerParams::from_param_map(&map).map(|_| ());
            let at_run_time = guppy().with_updates(&update).map(|_| ());
            for result in [at_load, at_run_time] {
                let message = result.expect_err(spec.name).to_string();
                assert!(message.starts_with(spec.name), "{}: {message}", spec.name);
                assert!(message.contains(&format!("{bad:?}")), "{message}");
            }
            checked += 1;
        }
    }
    assert!(checked >= 30, "only {checked} limits checked");
}

/// A finite value beyond each finite end of `limits`.
fn outside(limits: &Limits) -> Vec<f64> {
    let mut values = Vec::new();
    if limits.max.is_finite() {
        values.push(limits.max * 2.0 + 1.0);
    }
    if limits.min.is_finite() && !limits.zero_is_off {
        values.push(limits.min - 1.0 - limits.min.abs());
    }
    values
}

#[test]
fn the_shipped_files_still_load() {
    for text in [
        GUPPY,
        include_str!("../../../config/bluerov2_heavy.yaml"),
        include_str!("data/guppy_original_layout.yaml"),
    ] {
        parse_params_str(text, DEFAULT_NODE_NAME, "shipped.yaml").expect("loads");
    }
}

#[test]
fn the_issue_examples_are_refused_from_the_file_text() {
    for (from, to, parameter) in [
        (
            "center_of_buoyancy: [0.0, 0.0, 0.08]",
            "center_of_buoyancy: [1e308, 0, 0]",
            "center_of_buoyancy",
        ),
        (
            "drag_coefficients: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]",
            "drag_coefficients: [1e308, 1.0, 1.0, 0.0, 0.0, 0.0]",
            "drag_coefficients[0]",
        ),
        ("robot_mass: 35.0", "robot_mass: 1e308", "robot_mass"),
        (
            "derivative_filter_s: 0.04",
            "derivative_filter_s: 1e300",
            "derivative_filter_s",
        ),
        ("gravity: 9.80665", "gravity: 1e10", "gravity"),
    ] {
        assert_blames(&error_with(from, to), parameter);
    }
}

#[test]
fn motor_position_far_away_is_blamed_on_motor_positions_not_lambda() {
    let message = error_with(
        "0.290,   0.0,    -0.0243, -90.0,",
        "1e308,   0.0,    -0.0243, -90.0,",
    );
    assert_blames(&message, "motor_positions");
    assert!(message.contains("motor 4, x"), "{message}");
    assert!(!message.contains("thrust_regularization"), "{message}");
}

#[test]
fn a_large_lambda_is_a_warning_not_an_error() {
    let text = GUPPY.replacen(
        "thrust_regularization: 0.1",
        "thrust_regularization: 5.0",
        1,
    );
    let loaded = parse_params_str(&text, DEFAULT_NODE_NAME, "guppy.yaml").expect("loads");
    let warning = loaded
        .warnings
        .iter()
        .map(ToString::to_string)
        .find(|w| w.starts_with("thrust_regularization = 5.0"))
        .expect("warned");
    assert!(warning.contains("delivered at"), "{warning}");
    let mut update = ParamMap::new();
    update.insert("thrust_regularization", 5.0);
    let (_, warnings) = guppy().with_updates(&update).expect("accepted at run time");
    assert!(
        warnings
            .iter()
            .any(|w| w.to_string().starts_with("thrust_regularization = 5.0")),
        "{warnings:?}"
    );
}
