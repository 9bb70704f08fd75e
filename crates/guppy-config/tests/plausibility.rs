//! Physically meaningful validation: one test per rule, each on Guppy's shipped file with one
//! value changed, checking that the error names the parameter at fault.

use guppy_config::{ConfigError, DEFAULT_NODE_NAME, parse_params_str};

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
fn huge_mass_is_refused() {
    let message = error_with("robot_mass: 35.0", "robot_mass: 1e308");
    assert_blames(&message, "robot_mass");
    assert!(message.contains("at most 10000 kg"), "{message}");
}

#[test]
fn huge_volume_is_refused() {
    assert_blames(
        &error_with("robot_volume: 0.03963", "robot_volume: 1e6"),
        "robot_volume",
    );
}

#[test]
fn implausible_water_density_is_refused() {
    assert_blames(
        &error_with("water_density: 1000.0", "water_density: 1e5"),
        "water_density",
    );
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
fn negative_pid_gains_are_refused() {
    let message = error_with(
        "pid_gains_vel_linear: [400.0, 900.0, 50.0]",
        "pid_gains_vel_linear: [400.0, -900.0, 50.0]",
    );
    assert!(message.starts_with("pid_gains_vel_linear[1]"), "{message}");
    assert!(message.contains("PID gains"), "{message}");
}

#[test]
fn all_zero_force_weights_are_refused() {
    let message = error_with(
        "      1.0, 0.0, 0.0, 0.0, 0.0, 0.0,\n      0.0, 1.0, 0.0, 0.0, 0.0, 0.0,\n      0.0, 0.0, 1.0,",
        "      0.0, 0.0, 0.0, 0.0, 0.0, 0.0,\n      0.0, 0.0, 0.0, 0.0, 0.0, 0.0,\n      0.0, 0.0, 0.0,",
    );
    assert_blames(&message, "axis_weight_matrix");
    assert!(message.contains("force"), "{message}");
}

#[test]
fn all_zero_torque_weights_are_refused() {
    let message = error_with(
        "0.0, 0.0, 0.0, 16.0, 0.0, 0.0,\n      0.0, 0.0, 0.0, 0.0, 16.0, 0.0,\n      0.0, 0.0, 0.0, 0.0, 0.0, 16.0",
        "0.0, 0.0, 0.0, 0.0, 0.0, 0.0,\n      0.0, 0.0, 0.0, 0.0, 0.0, 0.0,\n      0.0, 0.0, 0.0, 0.0, 0.0, 0.0",
    );
    assert_blames(&message, "axis_weight_matrix");
    assert!(message.contains("torque"), "{message}");
}

#[test]
fn lambda_that_swallows_the_wrench_is_refused() {
    let message = error_with("thrust_regularization: 0.1", "thrust_regularization: 1e308");
    assert_blames(&message, "thrust_regularization");
    assert!(message.contains("eigenvalue of A'WA"), "{message}");
    // Relative to A'WA's scale: a lambda a little below its smallest non-zero eigenvalue loads.
    let text = GUPPY.replacen(
        "thrust_regularization: 0.1",
        "thrust_regularization: 0.5",
        1,
    );
    parse_params_str(&text, DEFAULT_NODE_NAME, "guppy.yaml").expect("lambda 0.5 loads");
}

#[test]
fn timeouts_and_time_constants_are_bounded() {
    assert_blames(
        &error_with("derivative_filter_s: 0.04", "derivative_filter_s: 1e300"),
        "derivative_filter_s",
    );
    assert_blames(
        &error_with(
            "hold_capture_timeout_s: 3.0",
            "hold_capture_timeout_s: 1e20",
        ),
        "hold_capture_timeout_s",
    );
}

#[test]
fn implausible_gravity_is_refused() {
    assert_blames(&error_with("gravity: 9.80665", "gravity: 1e10"), "gravity");
}
