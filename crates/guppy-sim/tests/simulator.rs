//! The stepped simulator: thruster chain, odometry, determinism, snapshots, non-finite states.

mod common;

use common::{config, neutral};
use guppy_control::thruster::T200Curve;
use guppy_sim::{
    CurrentSettings, OdometrySettings, SimConfig, SimError, SimVehicle, Simulator, ThrusterFault,
    ThrusterMode,
};
use nalgebra::{Vector3, Vector6};

/// Guppy made neutrally buoyant, so it stays put without thrust.
fn neutral_guppy() -> SimConfig {
    let mut config = config(SimVehicle::Guppy);
    config.vehicle = neutral(SimVehicle::Guppy);
    config
}

fn step_n(sim: &mut Simulator, steps: usize) {
    for _ in 0..steps {
        sim.step().expect("finite step");
    }
}

#[test]
fn board_updates_pwm_at_50_hz_from_the_last_frame() {
    let mut sim = Simulator::new(&neutral_guppy()).expect("sim");
    // The first PWM update is at t = 0, before any frame: neutral.
    step_n(&mut sim, 5);
    sim.send_throttle_frame(0, 0.5).expect("frame");
    sim.send_throttle_frame(1, 3.0).expect("frame"); // clamped by the board
    sim.send_throttle_frame(2, -1.5).expect("frame");
    // Held until the next update at t = 20 ms.
    step_n(&mut sim, 15); // steps starting at 5..19 ms
    assert_eq!(sim.thrusters().pwm_us[0], 1500.0);
    step_n(&mut sim, 1); // the step starting at 20 ms
    assert_eq!(sim.thrusters().pwm_us[0], 1700.0);
    assert_eq!(sim.thrusters().pwm_us[1], 1900.0);
    assert_eq!(sim.thrusters().pwm_us[2], 1100.0);
    assert_eq!(sim.thrusters().pwm_us[3], 1500.0);
    // A newer frame between updates changes nothing until the next update (40 ms).
    sim.send_throttle_frame(0, -0.25).expect("frame");
    step_n(&mut sim, 19);
    assert_eq!(sim.thrusters().pwm_us[0], 1700.0);
    step_n(&mut sim, 1);
    assert_eq!(sim.thrusters().pwm_us[0], 1400.0);
}

#[test]
fn board_zeroes_a_motor_500_ms_after_its_last_frame() {
    let mut sim = Simulator::new(&neutral_guppy()).expect("sim");
    sim.send_throttle_frame(3, 0.6).expect("frame"); // at t = 0
    step_n(&mut sim, 1);
    assert_eq!(sim.thrusters().pwm_us[3], 1740.0);
    // Updates at 20, 40, ..., 480 ms still see a fresh frame (age < 500 ms).
    step_n(&mut sim, 480); // steps starting at 1..480 ms
    assert_eq!(sim.thrusters().pwm_us[3], 1740.0);
    step_n(&mut sim, 20); // includes the update at 500 ms: age 500 ms
    assert_eq!(sim.thrusters().pwm_us[3], 1500.0);
    // A frame revives it at the next update.
    sim.send_throttle_frame(3, 0.6).expect("frame");
    step_n(&mut sim, 20);
    assert_eq!(sim.thrusters().pwm_us[3], 1740.0);
}

/// Thrust follows the T200 curve at the supply voltage through a first-order lag: after one
/// time constant from the PWM change it has covered 1 - 1/e of the way.
#[test]
fn thrust_is_the_t200_curve_through_a_first_order_lag() {
    let config = neutral_guppy();
    let tau = config.thrusters.time_constant_s;
    let curve = T200Curve::at_voltage(config.thrusters.supply_voltage_v).expect("curve");
    let mut sim = Simulator::new(&config).expect("sim");
    let throttles = [0.5, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    sim.send_throttles(&throttles).expect("frames");
    let target0 = curve.thrust_from_throttle(0.5);
    let target1 = curve.thrust_from_throttle(-0.5);
    assert!(target0 > 15.0 && target1 < -12.0, "{target0} {target1}");
    let steps = (tau / sim.dt_s()).round() as usize;
    step_n(&mut sim, steps);
    let expected = 1.0 - (-1.0_f64).exp();
    let lagged = sim.thrusters().thrust_n[0];
    assert!(
        (lagged / target0 - expected).abs() < 1e-9,
        "{lagged} vs {target0}"
    );
    assert!((sim.thrusters().thrust_n[1] / target1 - expected).abs() < 1e-9);
    assert_eq!(sim.thrusters().target_thrust_n[0], target0);
    // Applied during a step: between the lag's values at its ends.
    let applied = sim.applied_thrust_n()[0];
    assert!(applied < lagged && applied > 0.0);
    // Keep the frames coming: it settles at the curve's value.
    for _ in 0..20 {
        sim.send_throttles(&throttles).expect("frames");
        step_n(&mut sim, 100);
    }
    assert!((sim.applied_thrust_n()[0] - target0).abs() < 1e-6);
    // The applied wrench is the sum of thrust times each motor's unit wrench.
    let poses = &sim.config().vehicle.motor_poses;
    let expected_wrench: Vector6<f64> = poses
        .iter()
        .zip(sim.applied_thrust_n())
        .map(|(pose, thrust)| pose.wrench_per_newton() * *thrust)
        .sum();
    assert!((sim.diagnostics().thrust_wrench_body - expected_wrench).norm() < 1e-12);
}

#[test]
fn direct_forces_apply_at_once_and_failed_motors_give_their_fraction() {
    let mut sim = Simulator::new(&neutral_guppy()).expect("sim");
    let forces = [10.0, 10.0, -10.0, -10.0, 5.0, 0.0, 5.0, 0.0];
    sim.set_motor_forces(&forces).expect("forces");
    assert_eq!(sim.thrusters().mode, ThrusterMode::DirectForce);
    step_n(&mut sim, 1);
    assert_eq!(sim.applied_thrust_n(), &forces);
    sim.set_thrust_fraction(0, 0.0).expect("motor 0");
    sim.set_thrust_fraction(2, 0.5).expect("motor 2");
    step_n(&mut sim, 1);
    assert_eq!(sim.applied_thrust_n()[0], 0.0);
    assert_eq!(sim.applied_thrust_n()[1], 10.0);
    assert_eq!(sim.applied_thrust_n()[2], -5.0);
    for (motor, fraction) in [(8, 0.5), (1, 1.5), (1, -0.1), (1, f64::NAN)] {
        assert!(
            sim.set_thrust_fraction(motor, fraction).is_err(),
            "{motor} {fraction}"
        );
    }
    // No timeout in direct mode: still applied 2 s later.
    step_n(&mut sim, 2000);
    assert_eq!(sim.applied_thrust_n()[1], 10.0);
    // A throttle frame switches back to the board chain.
    sim.send_throttles(&[0.0; 8]).expect("frames");
    assert_eq!(sim.thrusters().mode, ThrusterMode::Throttle);
}

#[test]
fn bad_inputs_are_rejected_and_change_nothing() {
    let mut sim = Simulator::new(&neutral_guppy()).expect("sim");
    let before = sim.snapshot();
    assert!(matches!(
        sim.send_throttles(&[0.0; 7]),
        Err(SimError::MotorCount {
            expected: 8,
            found: 7,
            ..
        })
    ));
    assert!(matches!(
        sim.set_motor_forces(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]),
        Err(SimError::NonFiniteInput { .. })
    ));
    assert!(matches!(
        sim.send_throttle_frame(8, 0.1),
        Err(SimError::NoSuchMotor { motor: 8, count: 8 })
    ));
    assert_eq!(sim.snapshot(), before);
}

/// A step that would go non-finite is reported and leaves the state as it was.
#[test]
fn non_finite_state_is_reported_not_propagated() {
    let mut sim = Simulator::new(&neutral_guppy()).expect("sim");
    step_n(&mut sim, 10);
    sim.set_motor_forces(&[f64::MAX; 8]).expect("finite forces");
    let before = sim.snapshot();
    let error = sim.step().expect_err("non-finite");
    assert!(
        matches!(error, SimError::NonFiniteState { time_s, .. } if (time_s - 0.01).abs() < 1e-12),
        "{error}"
    );
    assert_eq!(sim.snapshot(), before);
    assert!(sim.body().non_finite_part().is_none());
}

/// A noisy, current-varying, throttle-driven run: the same seed gives a bit-identical
/// trajectory and odometry; another seed does not.
fn noisy_run(seed: u64) -> Vec<u64> {
    let mut config = config(SimVehicle::Guppy);
    config.seed = seed;
    config.current = CurrentSettings {
        velocity_world_m_s: Vector3::new(0.0, 0.1, 0.0),
        variation_sigma_m_s: Vector3::new(0.02, 0.02, 0.005),
        variation_time_constant_s: 5.0,
    };
    let mut sim = Simulator::new(&config).expect("sim");
    let mut bits = Vec::new();
    for tick in 0..3000u32 {
        if tick % 10 == 0 {
            let phase = f64::from(tick) * 1e-3;
            let throttles: Vec<f64> = (0..8).map(|m| 0.3 * (phase + f64::from(m)).sin()).collect();
            sim.send_throttles(&throttles).expect("frames");
        }
        sim.step().expect("step");
        let body = sim.body();
        bits.extend(body.position_world_m.iter().map(|v| v.to_bits()));
        bits.extend(body.orientation.coords.iter().map(|v| v.to_bits()));
        bits.extend(body.twist_body.iter().map(|v| v.to_bits()));
        while let Some(odometry) = sim.pop_odometry() {
            bits.push(odometry.stamp_ns);
            bits.extend(odometry.position_world_m.iter().map(|v| v.to_bits()));
            bits.extend(odometry.twist_body.iter().map(|v| v.to_bits()));
        }
    }
    bits
}

#[test]
fn same_seed_gives_a_bit_identical_trajectory() {
    let first = noisy_run(5);
    assert_eq!(first, noisy_run(5));
    assert_ne!(first, noisy_run(6));
}

#[test]
fn snapshot_restore_round_trips() {
    let mut config = config(SimVehicle::Bluerov2Heavy);
    config.current.variation_sigma_m_s = Vector3::new(0.03, 0.03, 0.0);
    let mut sim = Simulator::new(&config).expect("sim");
    sim.send_throttles(&[0.2, 0.2, -0.2, -0.2, 0.1, 0.1, 0.1, 0.1])
        .expect("frames");
    step_n(&mut sim, 700);
    let snapshot = sim.snapshot();
    let record = |sim: &mut Simulator| {
        let mut out = Vec::new();
        for _ in 0..1500 {
            sim.step().expect("step");
            out.push((*sim.body(), sim.pop_odometry(), sim.current_world_m_s()));
        }
        (out, sim.snapshot())
    };
    let (first, end_first) = record(&mut sim);
    sim.restore(&snapshot).expect("restore");
    assert_eq!(sim.snapshot(), snapshot);
    let (second, end_second) = record(&mut sim);
    assert_eq!(first, second);
    assert_eq!(end_first, end_second);
}

/// Odometry: one sample per 20 ms, readable 20 ms after its stamp, equal to the true state at
/// the stamp when noiseless.
#[test]
fn odometry_is_sampled_at_its_rate_with_its_latency() {
    let mut config = config(SimVehicle::Guppy); // positively buoyant: it rises, so states differ
    config.odometry = OdometrySettings::default().noiseless();
    let mut sim = Simulator::new(&config).expect("sim");
    let mut truth_at = std::collections::BTreeMap::new();
    truth_at.insert(0u64, *sim.body());
    let mut samples = Vec::new();
    for _ in 0..1000 {
        sim.step().expect("step");
        truth_at.insert(sim.time_ns(), *sim.body());
        while let Some(odometry) = sim.pop_odometry() {
            assert_eq!(odometry.available_ns, odometry.stamp_ns + 20_000_000);
            assert!(odometry.available_ns <= sim.time_ns());
            assert!(sim.time_ns() - odometry.available_ns < sim.dt_ns());
            samples.push(odometry);
        }
    }
    let stamps: Vec<u64> = samples.iter().map(|o| o.stamp_ns).collect();
    let expected: Vec<u64> = (0..50).map(|k| k * 20_000_000).collect();
    assert_eq!(stamps, expected);
    for odometry in &samples {
        let truth = truth_at[&odometry.stamp_ns];
        assert_eq!(odometry.position_world_m, truth.position_world_m);
        assert_eq!(odometry.orientation_xyzw(), truth.orientation_xyzw());
        assert_eq!(odometry.twist_body, truth.twist_body);
    }
    assert_eq!(sim.latest_odometry(), samples.last());
}

/// The noise has the configured spread (a vehicle at rest, 200 s of samples).
#[test]
fn odometry_noise_has_the_configured_spread() {
    let config = neutral_guppy();
    let settings = config.odometry;
    let mut sim = Simulator::new(&config).expect("sim");
    let (mut sum_u, mut sum_yaw, mut sum_z, mut n) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..200_000 {
        sim.step().expect("step");
        while let Some(odometry) = sim.pop_odometry() {
            sum_u += odometry.twist_body[0].powi(2);
            sum_z += odometry.position_world_m.z.powi(2);
            let (_, _, yaw) = odometry.orientation.euler_angles();
            sum_yaw += yaw.powi(2);
            n += 1.0;
        }
    }
    let rms = |sum: f64| (sum / n).sqrt();
    assert!((rms(sum_u) / settings.linear_velocity_noise_m_s.x - 1.0).abs() < 0.05);
    assert!((rms(sum_z) / settings.position_noise_m.z - 1.0).abs() < 0.05);
    assert!((rms(sum_yaw) / settings.attitude_noise_rad.z - 1.0).abs() < 0.05);
}

#[test]
fn scheduled_faults_happen_at_their_time_without_a_word() {
    let mut config = neutral_guppy();
    // Motor 3 weakened to 40 % at 0.5 s, dead at 1 s; motor 5 dead at 0.25 s.
    config.thruster_faults = vec![
        ThrusterFault {
            motor: 3,
            at_s: 1.0,
            thrust_fraction: 0.0,
        },
        ThrusterFault {
            motor: 3,
            at_s: 0.5,
            thrust_fraction: 0.4,
        },
        ThrusterFault {
            motor: 5,
            at_s: 0.25,
            thrust_fraction: 0.0,
        },
    ];
    let mut sim = Simulator::new(&config).expect("sim");
    let forces = [10.0; 8];
    sim.set_motor_forces(&forces).expect("forces");
    let thrust_at = |sim: &mut Simulator, until_s: f64| {
        while sim.time_s() < until_s - 1e-9 {
            sim.step().expect("step");
        }
        sim.applied_thrust_n().to_vec()
    };
    let early = thrust_at(&mut sim, 0.2);
    assert_eq!(early, forces);
    let before_the_faults = sim.snapshot();
    let after_first = thrust_at(&mut sim, 0.3);
    assert_eq!((after_first[3], after_first[5]), (10.0, 0.0));
    let weakened = thrust_at(&mut sim, 0.75);
    assert!((weakened[3] - 4.0).abs() < 1e-12, "{weakened:?}");
    let dead = thrust_at(&mut sim, 1.25);
    assert_eq!((dead[3], dead[5], dead[0]), (0.0, 0.0, 10.0));
    assert_eq!(sim.thrusters().faults_applied, 3);
    // Where the schedule stands is state: a snapshot from before the faults replays them.
    sim.restore(&before_the_faults).expect("restored");
    let replayed = thrust_at(&mut sim, 0.3);
    assert_eq!(replayed, after_first);
}

#[test]
fn a_fault_that_does_not_fit_the_vehicle_is_refused_naming_it() {
    for (motor, at_s, fraction, rule) in [
        (8, 1.0, 0.0, "does not exist"),
        (1, -1.0, 0.0, "time"),
        (1, f64::NAN, 0.0, "time"),
        (1, 1.0, 1.5, "thrust fraction"),
    ] {
        let mut config = neutral_guppy();
        config.thruster_faults = vec![ThrusterFault {
            motor,
            at_s,
            thrust_fraction: fraction,
        }];
        let error = Simulator::new(&config).expect_err("refused").to_string();
        assert!(error.contains("thrusters.faults (fault 0)"), "{error}");
        assert!(error.contains(rule), "{error}");
    }
}
