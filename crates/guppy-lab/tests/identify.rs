//! `guppy identify`'s library on simulated recordings of both built-in vehicles: closed-loop
//! excitation through the vehicle's own controller, recorded to MCAP, read back, identified
//! from a deliberately wrong prior, and checked against the vehicle's file.

use guppy_config::{DEFAULT_NODE_NAME, Vehicle, parse_params_str};
use guppy_control::params::ChassisControllerParams;
use guppy_lab::identify::{self, IdentData, IdentifyOptions, Setup, Source};
use guppy_sim::scenario::{self, LoopSettings, ScenarioKind};
use guppy_sim::{SimConfig, SimVehicle, load_builtin};

fn params(vehicle: Vehicle) -> ChassisControllerParams {
    parse_params_str(
        vehicle.params_text(),
        DEFAULT_NODE_NAME,
        vehicle.params_file_name(),
    )
    .expect("built-in params")
    .params
}

/// `guppy sim --scenario excite --record` on `config` with `seed`, read back.
fn excite_recording(
    vehicle: Vehicle,
    params: &ChassisControllerParams,
    config: &SimConfig,
    seed: u64,
    dir: &std::path::Path,
) -> IdentData {
    let mut config = config.clone();
    config.seed = seed;
    let settings = LoopSettings::defaults(params.motor_count()).expect("settings");
    let result = scenario::run(
        ScenarioKind::Excite,
        vehicle.name(),
        params,
        &config,
        &settings,
    )
    .expect("excite runs");
    let path = dir.join(format!("{}-{seed}.mcap", vehicle.name()));
    guppy_lab::record::write_recording(&path, &[result], seed).expect("records");
    let recording = guppy_bag::read_recording(&path).expect("reads");
    assert!(recording.damage.is_none());
    identify::from_recording(
        &recording,
        "/odometry/filtered",
        "/sim/motor_forces/m_",
        params.motor_count(),
    )
    .expect("data")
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
        out.push((
            format!("{kind}_{}", identify::AXES[axis]),
            mass[(axis, axis)],
        ));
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

/// RMS of each body velocity over `data` (m/s, rad/s).
fn rms_speed(data: &IdentData) -> [f64; 6] {
    let n = data.odometry.len().max(1) as f64;
    std::array::from_fn(|i| {
        (data
            .odometry
            .iter()
            .map(|o| o.twist[i].powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
    })
}

/// Whether `fit` is close enough to `truth` for figure `name`: masses, inertias, buoyancy and
/// the lag relative to themselves; a damping coefficient (often truly zero) relative to the
/// axis's whole damping force at its RMS speed in the run, `speed`.
fn close(
    name: &str,
    fit: f64,
    truth: f64,
    tolerance: f64,
    truth_config: &SimConfig,
    speed: &[f64; 6],
) -> bool {
    let axis = identify::AXES
        .iter()
        .position(|a| name.ends_with(&format!("_{a}")));
    match (name.split('_').next(), axis) {
        (Some("linear") | Some("quadratic"), Some(i)) => {
            let v = speed[i];
            let vehicle = &truth_config.vehicle;
            let force = vehicle.linear_damping[(i, i)] * v + vehicle.quadratic_damping[i] * v * v;
            let per = if name.starts_with("linear") { v } else { v * v };
            (fit - truth).abs() * per <= tolerance * force
        }
        _ => (fit - truth).abs() <= tolerance * truth.abs(),
    }
}

/// A coefficient that is 0 in the vehicle file has no relative error; it is recovered when
/// the fit cannot be told from 0 (within two of its sigmas). BlueROV2-Heavy's roll linear
/// damping needs this: its roll is lightly damped and slow (RMS 0.03-0.05 rad/s in the run),
/// so 0.023 +- 0.033 N m s/rad is all the record says.
fn consistent_with_zero(truth: f64, fit: f64, sigma: f64) -> bool {
    truth == 0.0 && fit.abs() <= 2.0 * sigma
}

/// The figures of `identified` that miss the truth, each printed with its verdict: fitted
/// (not kept from the prior) and within 10 % (linear axes) or 20 % (angular axes, the CoB
/// height) by [`close`]; with `zero_by_sigma`, a true 0 also passes within two sigmas of it.
fn judge(
    identified: &identify::Identified,
    truth: &SimConfig,
    speed: &[f64; 6],
    zero_by_sigma: bool,
) -> Vec<String> {
    let mut failures = Vec::new();
    for (name, value) in truth_figures(truth) {
        let f = identified
            .figures
            .iter()
            .find(|f| f.name == name)
            .expect("figure");
        let angular =
            ["_p", "_q", "_r"].iter().any(|a| name.ends_with(a)) || name == "center_of_buoyancy_z";
        let tolerance = if angular { 0.2 } else { 0.1 };
        let ok = f.source == Source::Fitted
            && (close(&name, f.value, value, tolerance, truth, speed)
                || (zero_by_sigma && consistent_with_zero(value, f.value, f.sigma)));
        println!(
            "{name}: true {value:.4} fit {:.4} +- {:.4} ({:+.1} %) {}",
            f.value,
            f.sigma,
            100.0 * (f.value - value) / value.abs().max(1e-9),
            if ok { "ok" } else { "OUT" }
        );
        if !ok {
            failures.push(name);
        }
    }
    failures
}

fn run(vehicle: Vehicle, sim_vehicle: SimVehicle) {
    let params = params(vehicle);
    let truth = load_builtin(sim_vehicle).expect("builtin").config;
    let dir = std::env::temp_dir().join(format!(
        "guppy-identify-{}-{}",
        vehicle.name(),
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("dir");
    let data = excite_recording(vehicle, &params, &truth, 1, &dir);
    let other_run = excite_recording(vehicle, &params, &truth, 2, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    let setup = Setup {
        motor_coefficients: params.motor_coefficients.clone(),
        mass_kg: params.robot_mass,
        prior: wrong_prior(&truth),
    };
    let identified =
        identify::identify(&data, &setup, &IdentifyOptions::default()).expect("identifies");
    println!("{}", identify::report_markdown(&identified, vehicle.name()));
    let failures = judge(&identified, &truth, &rms_speed(&data), true);
    let h = &identified.holdout;
    let other = identify::predict(
        &identified.config,
        &other_run,
        &setup,
        identified.thrust_delay_s,
    )
    .expect("predicts");
    println!(
        "held out: linear {:.1} % angular {:.1} %; other run: linear {:.1} % angular {:.1} %",
        100.0 * h.linear_relative,
        100.0 * h.angular_relative,
        100.0 * other.linear_relative,
        100.0 * other.angular_relative
    );
    assert!(
        failures.is_empty(),
        "{}: figures off: {failures:?}",
        vehicle.name()
    );
    for (what, value) in [
        ("held-out linear", h.linear_relative),
        ("held-out angular", h.angular_relative),
        ("other run linear", other.linear_relative),
        ("other run angular", other.angular_relative),
    ] {
        assert!(
            value <= 0.1,
            "{}: {what} prediction error {value}",
            vehicle.name()
        );
    }
    // The model file reads back as the same simulator configuration.
    let text = identify::model_yaml(&identified.config, &["test".to_owned()]);
    let loaded = guppy_sim::parse_sim_str(&text, "identified.yaml").expect("reads back");
    assert_eq!(loaded.config, identified.config);
}
#[test]
fn identify_guppy() {
    run(Vehicle::Guppy, SimVehicle::Guppy);
}

#[test]
fn identify_bluerov2_heavy() {
    run(Vehicle::Bluerov2Heavy, SimVehicle::Bluerov2Heavy);
}

/// Open loop, no controller: every motor's throttle stepped at random (the vehicle moves and
/// turns freely), odometry from the simulator's noisy sensor, the thrust "allocated" being the
/// T200 curve's steady thrust of each throttle sent. Identified from the params-only prior.
fn open_loop_data(config: &SimConfig, seconds: f64, seed: u64) -> IdentData {
    use guppy_control::rng::SplitMix64;
    use guppy_control::thruster::{T200Curve, pwm_from_throttle};
    use guppy_sim::Simulator;
    let mut sim = Simulator::new(config).expect("sim");
    let curve = T200Curve::at_voltage(config.thrusters.supply_voltage_v).expect("curve");
    let motors = config.vehicle.motor_count();
    let mut rng = SplitMix64::new(seed);
    let mut throttles = vec![0.0; motors];
    let mut data = IdentData {
        motors: vec![identify::signal::HeldSeries::default(); motors],
        ..IdentData::default()
    };
    let mut last_stamp = None;
    let mut next_change = 0.0;
    while sim.time_s() < seconds {
        let t = sim.time_s();
        if t >= next_change {
            for (motor, throttle) in throttles.iter_mut().enumerate() {
                *throttle = rng.uniform(-0.35, 0.35);
                data.motors[motor].t_s.push(t);
                data.motors[motor]
                    .value
                    .push(curve.thrust_from_pwm(pwm_from_throttle(*throttle)));
            }
            next_change = t + rng.uniform(0.3, 1.8);
        }
        // The controller's 100 Hz of frames.
        if ((t * 1000.0).round() as u64).is_multiple_of(10) {
            sim.send_throttles(&throttles).expect("frames");
        }
        sim.step().expect("steps");
        if let Some(o) = sim.latest_odometry()
            && last_stamp != Some(o.stamp_ns)
        {
            last_stamp = Some(o.stamp_ns);
            data.odometry.push(identify::OdometrySample {
                t_s: o.stamp_ns as f64 * 1e-9,
                orientation: o.orientation,
                twist: o.twist_body,
            });
        }
    }
    data
}

#[test]
fn identify_open_loop_guppy_from_the_params_alone() {
    let vehicle = Vehicle::Guppy;
    let params = params(vehicle);
    let truth = load_builtin(SimVehicle::Guppy).expect("builtin").config;
    let data = open_loop_data(&truth, 240.0, 5);
    let setup = Setup {
        motor_coefficients: params.motor_coefficients.clone(),
        mass_kg: params.robot_mass,
        prior: identify::prior_from_params(&params).expect("prior"),
    };
    let identified =
        identify::identify(&data, &setup, &IdentifyOptions::default()).expect("identifies");
    println!("{}", identify::report_markdown(&identified, "open loop"));
    let failures = judge(&identified, &truth, &rms_speed(&data), false);
    println!(
        "held out: linear {:.1} % angular {:.1} %",
        100.0 * identified.holdout.linear_relative,
        100.0 * identified.holdout.angular_relative
    );
    assert!(failures.is_empty(), "open loop: figures off: {failures:?}");
    assert!(identified.holdout.linear_relative <= 0.1);
    assert!(identified.holdout.angular_relative <= 0.1);
}
