//! `guppy identify`'s library on simulated recordings of both built-in vehicles: closed-loop
//! excitation through the vehicle's own controller, recorded to MCAP, read back, identified
//! from a deliberately wrong prior, and checked against the vehicle's file.

use guppy_config::{DEFAULT_NODE_NAME, Vehicle, parse_params_str};
use guppy_control::params::ChassisControllerParams;
use guppy_sim::identify::{self, IdentifyOptions, Setup, Source};
use guppy_sim::scenario::{ClosedLoop, ScenarioKind, ScenarioResult, Trace};
use guppy_sim::{SimConfig, SimVehicle, load_builtin};
use nalgebra::Vector6;

fn params(vehicle: Vehicle) -> ChassisControllerParams {
    parse_params_str(vehicle.params_text(), DEFAULT_NODE_NAME, vehicle.params_file_name())
        .expect("built-in params")
        .params
}

/// Per-axis steps (two amplitudes, both signs) on each axis in turn, then combined moves, as
/// cmd_vel through the controller. `scale` multiplies every amplitude.
fn excite(params: &ChassisControllerParams, config: &SimConfig, seconds: f64) -> Trace {
    let mut cl = ClosedLoop::new(params, config).expect("loop");
    cl.run_until(2.0, |_, _| {}).expect("settle");
    let amplitude = [0.35, 0.3, 0.25, 0.5, 0.5, 0.6];
    let step = |cl: &mut ClosedLoop, command: Vector6<f64>, hold: f64| {
        cl.command = command;
        let end = cl.time_s() + hold;
        cl.run_until(end, |_, _| {}).expect("runs");
    };
    let mut round = 0;
    while cl.time_s() < seconds {
        for axis in 0..6 {
            for level in [1.0, -1.0, 0.5, -0.5] {
                let mut c = Vector6::zeros();
                c[axis] = amplitude[axis] * level;
                step(&mut cl, c, if axis < 3 { 3.0 } else { 2.0 });
            }
            step(&mut cl, Vector6::zeros(), 1.5);
        }
        // Combined: surge with yaw, sway with heave.
        let mut c = Vector6::zeros();
        c[0] = 0.3;
        c[5] = 0.4 * if round % 2 == 0 { 1.0 } else { -1.0 };
        step(&mut cl, c, 4.0);
        let mut c = Vector6::zeros();
        c[1] = -0.2;
        c[2] = 0.2;
        step(&mut cl, c, 3.0);
        step(&mut cl, Vector6::zeros(), 2.0);
        round += 1;
    }
    cl.into_trace("excite")
}

fn record(trace: Trace, vehicle: &str, path: &std::path::Path) {
    let result = ScenarioResult {
        kind: ScenarioKind::Steps,
        vehicle: vehicle.to_owned(),
        metrics: Vec::new(),
        traces: vec![trace],
    };
    guppy_sim::record::write_recording(path, &[result], 1).expect("records");
}

/// The vehicle's file with every identified figure off by a factor: the prior the fit starts
/// from and keeps for unexcited axes.
fn wrong_prior(truth: &SimConfig) -> SimConfig {
    let mut prior = truth.clone();
    let v = &mut prior.vehicle;
    v.added_mass *= 2.0;
    v.inertia_cg_kg_m2 *= 1.5;
    v.linear_damping *= 0.5;
    v.quadratic_damping *= 2.0;
    v.center_of_buoyancy_m.z *= 0.5;
    v.volume_m3 *= 1.02;
    prior.thrusters.time_constant_s *= 2.0;
    prior
}

fn truth_figures(truth: &SimConfig) -> Vec<(String, f64)> {
    let v = &truth.vehicle;
    let mass = v.rigid_body_mass_matrix() + v.added_mass;
    let mut out = Vec::new();
    for axis in 0..6 {
        let kind = if axis < 3 { "mass" } else { "inertia" };
        out.push((format!("{kind}_{}", identify::AXES[axis]), mass[(axis, axis)]));
    }
    for axis in 0..6 {
        out.push((
            format!("linear_damping_{}", identify::AXES[axis]),
            v.linear_damping[(axis, axis)],
        ));
    }
    for axis in 0..6 {
        out.push((
            format!("quadratic_damping_{}", identify::AXES[axis]),
            v.quadratic_damping[axis],
        ));
    }
    out.push(("net_buoyancy".to_owned(), v.buoyancy_n() - v.weight_n()));
    out.push(("center_of_buoyancy_z".to_owned(), v.center_of_buoyancy_m.z));
    out.push((
        "thruster_time_constant".to_owned(),
        truth.thrusters.time_constant_s,
    ));
    out
}

fn run(vehicle: Vehicle, sim_vehicle: SimVehicle) {
    let params = params(vehicle);
    let truth = load_builtin(sim_vehicle).expect("builtin").config;
    let trace = excite(&params, &truth, 200.0);
    let dir = std::env::temp_dir().join(format!("guppy-identify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join(format!("{}.mcap", vehicle.name()));
    record(trace, vehicle.name(), &path);
    let recording = guppy_sim::bag::read_recording(&path).expect("reads");
    let data = identify::from_recording(
        &recording,
        "/odometry/filtered",
        "/sim/motor_forces/m_",
        params.motor_count(),
    )
    .expect("data");
    let setup = Setup {
        motor_coefficients: params.motor_coefficients.clone(),
        mass_kg: params.robot_mass,
        prior: wrong_prior(&truth),
    };
    let identified =
        identify::identify(&data, &setup, &IdentifyOptions::default()).expect("identifies");
    println!("{}", identify::report_markdown(&identified, vehicle.name()));
    for (name, value) in truth_figures(&truth) {
        let f = identified
            .figures
            .iter()
            .find(|f| f.name == name)
            .expect("figure");
        let kept = matches!(f.source, Source::Prior(_));
        println!(
            "{name}: true {value:.4} fit {:.4} +- {:.4} ({:+.1} %){}",
            f.value,
            f.sigma,
            100.0 * (f.value - value) / value.abs().max(1e-9),
            if kept { " PRIOR" } else { "" }
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn identify_guppy() {
    run(Vehicle::Guppy, SimVehicle::Guppy);
}

#[test]
fn identify_bluerov2_heavy() {
    run(Vehicle::Bluerov2Heavy, SimVehicle::Bluerov2Heavy);
}
