//! Simulated-vehicle files: the shipped ones, their agreement with the controller's params
//! files, and the errors and warnings for bad ones.

use guppy_sim::{PwmOutput, SimError, SimVehicle, SimWarning, ThrusterSettings, parse_sim_str};
use std::path::PathBuf;

fn repo_file(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

#[test]
fn shipped_vehicles_load_without_warnings() {
    for vehicle in SimVehicle::ALL {
        let loaded = guppy_sim::load_builtin(vehicle).expect("loads");
        assert!(
            loaded.warnings.is_empty(),
            "{vehicle:?}: {:?}",
            loaded.warnings
        );
        assert_eq!(loaded.config.vehicle.motor_count(), 8);
        // The built-in copy is the file in the repository.
        let on_disk = std::fs::read_to_string(repo_file(vehicle.sim_file_name())).expect("file");
        assert_eq!(on_disk, vehicle.sim_text());
        assert_eq!(SimVehicle::from_name(vehicle.name()), Some(vehicle));
    }
}

/// The real figures (reference/guppy.md and the BlueROV2 table).
#[test]
fn shipped_vehicles_have_the_reference_figures() {
    let guppy = guppy_sim::load_builtin(SimVehicle::Guppy)
        .expect("loads")
        .config;
    assert_eq!(guppy.vehicle.mass_kg, 35.0);
    assert_eq!(guppy.vehicle.volume_m3, 0.03963);
    assert_eq!(guppy.vehicle.center_of_buoyancy_m.z, 0.08);
    assert_eq!(guppy.thrusters.supply_voltage_v, 20.0);
    let rov = guppy_sim::load_builtin(SimVehicle::Bluerov2Heavy)
        .expect("loads")
        .config;
    assert!((rov.vehicle.weight_n() - 132.6).abs() < 0.05);
    assert!((rov.vehicle.buoyancy_n() - 131.6).abs() < 0.05);
    assert_eq!(rov.vehicle.added_mass[(2, 2)], 18.68);
    assert_eq!(rov.vehicle.quadratic_damping[1], 217.0);
    assert_eq!(rov.vehicle.center_of_buoyancy_m.z, 0.01);
    assert_eq!(rov.thrusters.supply_voltage_v, 16.0);
}

/// The simulated vehicles and the controller's params files agree on motor order and poses,
/// mass, volume and centre of buoyancy (the deliberate mismatch is in what the controller
/// does not know: inertia, added mass, damping, thruster dynamics).
#[test]
fn simulated_vehicles_match_the_controller_params_geometry() {
    let pairs = [
        (SimVehicle::Guppy, "config/guppy.yaml"),
        (SimVehicle::Bluerov2Heavy, "config/bluerov2_heavy.yaml"),
    ];
    for (vehicle, params_file) in pairs {
        let sim = guppy_sim::load_builtin(vehicle)
            .expect("sim loads")
            .config
            .vehicle;
        let params = guppy_config::load_params_file(repo_file(params_file), "control_chassis")
            .expect("controller params load")
            .params;
        let poses = params.motor_poses.expect("motor_positions given");
        assert_eq!(poses, sim.motor_poses, "{vehicle:?}");
        assert_eq!(params.robot_mass, sim.mass_kg);
        assert_eq!(params.robot_volume, sim.volume_m3);
        assert_eq!(
            params.center_of_buoyancy,
            sim.center_of_buoyancy_m - sim.center_of_gravity_m
        );
    }
}

const MINIMAL: &str = "guppy_sim:\n  ros__parameters:\n    robot_mass: 10\n    robot_volume: 0.01\n    inertia: [0.1, 0.1, 0.1]\n    motor_positions: [0, 0, 0, 0, 0]\n";

#[test]
fn a_minimal_file_gets_the_documented_defaults() {
    let loaded = parse_sim_str(MINIMAL, "minimal.yaml").expect("loads");
    let config = loaded.config;
    assert_eq!(config.physics_rate_hz, 1000);
    assert_eq!(config.seed, 0);
    assert_eq!(config.odometry.rate_hz, 50.0);
    assert_eq!(config.thrusters.time_constant_s, 0.1);
    assert_eq!(config.thrusters, ThrusterSettings::default());
    assert_eq!(config.thrusters.pwm_output, PwmOutput::Board);
    assert_eq!(config.thrusters.pca9685_frequency_hz, 50.0);
    assert_eq!(config.thrusters.pca9685_oscillator_hz, 25e6);
    assert_eq!(config.vehicle.water_density_kg_m3, 1000.0);
    // CB at the CG: not self-righting, which is worth a warning.
    assert!(matches!(
        loaded.warnings.as_slice(),
        [SimWarning::NotSelfRighting { .. }]
    ));
}

#[test]
fn the_pca9685_output_is_read_with_its_figures() {
    let text = format!(
        "{MINIMAL}    thrusters:\n      pwm_output: pca9685\n      pca9685_frequency_hz: 100\n      pca9685_oscillator_hz: 26500000\n"
    );
    let loaded = parse_sim_str(&text, "pca.yaml").expect("loads");
    let thrusters = loaded.config.thrusters;
    assert_eq!(thrusters.pwm_output, PwmOutput::Pca9685);
    assert_eq!(thrusters.pca9685_frequency_hz, 100.0);
    assert_eq!(thrusters.pca9685_oscillator_hz, 26.5e6);
    // 26.5e6 / (4096 x 100) = 64.7 -> prescale 64.
    assert_eq!(thrusters.pca9685().expect("valid").prescale, 64);
    assert!(
        !loaded
            .warnings
            .iter()
            .any(|w| matches!(w, SimWarning::UnknownParameter { .. })),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn unknown_parameters_are_warnings_naming_them() {
    let text = format!(
        "{MINIMAL}    center_of_buoyancy: [0, 0, 0.01]\n    odometry:\n      rate_hx: 20.0\n"
    );
    let loaded = parse_sim_str(&text, "typo.yaml").expect("loads");
    assert_eq!(
        loaded.warnings,
        [SimWarning::UnknownParameter {
            name: "odometry.rate_hx".to_owned()
        }]
    );
    assert!(loaded.warnings[0].to_string().contains("odometry.rate_hx"));
}

#[test]
fn bad_files_are_errors_naming_the_parameter() {
    let cases = [
        (MINIMAL.replace("    robot_mass: 10\n", ""), "robot_mass"),
        (MINIMAL.replace("[0.1, 0.1, 0.1]", "[0.1, 0.1]"), "inertia"),
        (
            MINIMAL.replace("[0.1, 0.1, 0.1]", "[0.1, 0.1, 0.5]"),
            "triangle",
        ),
        (
            MINIMAL.replace("[0, 0, 0, 0, 0]", "[0, 0, 0, 0]"),
            "motor_positions",
        ),
        (
            MINIMAL.replace("robot_mass: 10", "robot_mass: -1"),
            "robot_mass",
        ),
        (
            format!("{MINIMAL}    physics_rate_hz: 500\n"),
            "physics_rate_hz",
        ),
        (
            format!("{MINIMAL}    physics_rate_hz: 1000.0\n"),
            "physics_rate_hz",
        ),
        (format!("{MINIMAL}    seed: -3\n"), "seed"),
        (
            format!("{MINIMAL}    thrusters:\n      supply_voltage_v: 24.0\n"),
            "supply_voltage",
        ),
        (
            format!("{MINIMAL}    added_mass: [1, 1, 1, 1, 1, -1]\n"),
            "added_mass",
        ),
        (
            format!("{MINIMAL}    quadratic_damping: [1, 1, 1, 1, 1, -1]\n"),
            "quadratic_damping",
        ),
        (
            format!("{MINIMAL}    odometry:\n      rate_hz: 5000.0\n"),
            "odometry.rate_hz",
        ),
        (
            "control_chassis:\n  ros__parameters:\n    robot_mass: 1\n".to_owned(),
            "guppy_sim",
        ),
        (
            format!("{MINIMAL}    thrusters:\n      pwm_output: servo\n"),
            "thrusters.pwm_output = \"servo\": must be one of board, pca9685",
        ),
        (
            format!("{MINIMAL}    thrusters:\n      pwm_output: 1\n"),
            "thrusters.pwm_output",
        ),
        (
            format!("{MINIMAL}    thrusters:\n      pca9685_frequency_hz: 500\n"),
            "thrusters.pca9685_frequency_hz = 500.0: must be > 0 and at most 400 Hz",
        ),
        (
            format!("{MINIMAL}    thrusters:\n      pca9685_oscillator_hz: 0\n"),
            "thrusters.pca9685_oscillator_hz = 0.0: must be > 0 and at most 50000000 Hz",
        ),
    ];
    for (text, needle) in cases {
        let error = parse_sim_str(&text, "bad.yaml").expect_err(needle);
        let message = error.to_string();
        assert!(message.contains(needle), "{needle}: {message}");
        assert!(!matches!(error, SimError::NonFiniteState { .. }));
    }
}
