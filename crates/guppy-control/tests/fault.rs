//! The thruster fault detector in the vehicle's tick, on a small rigid-body plant built from
//! the detector's own model figures (guppy-sim's tests run it against the full simulator):
//! a dead motor found, named and disabled without one heap operation; the operator's
//! `disabled_motors` change or `restore_motor` puts it back; bad settings are refused.

use guppy_control::VehicleState;
use guppy_control::controller::{ChassisController, Odometry};
use guppy_control::fault::{FaultDetector, FaultError, FaultSettings, VehicleModel};
use guppy_control::params::{ChassisControllerParams, PidGains};
use guppy_control::rng::SplitMix64;
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use guppy_control::supervisor::{Stamped, SupervisorSettings};
use guppy_control::tick::{OutputCommand, ThrusterOutput, TickInputs, VehicleTick};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

mod common;

#[global_allocator]
static GLOBAL: guppy_alloc_count::CountingAllocator = guppy_alloc_count::CountingAllocator;

fn heap_operations() -> u64 {
    let counts = guppy_alloc_count::counts();
    counts.allocations + counts.frees
}

/// An output that drives nothing (the tick's output is not under test).
struct Nowhere;

impl ThrusterOutput for Nowhere {
    type Status = ();
    fn board_status(&mut self, _now_ns: u64) -> guppy_control::supervisor::BoardStatus {
        Default::default()
    }
    fn update(&mut self, _now_ns: u64, _command: &OutputCommand<'_>) {}
    fn shutdown(&mut self) {}
}

/// Guppy's params with a velocity and pose loop that hold against its 45 N of buoyancy.
fn params() -> ChassisControllerParams {
    let mut p = common::guppy_params();
    p.pid_gains_vel_linear = PidGains::new(150.0, 0.0, 0.0);
    p.pid_gains_vel_angular = PidGains::new(10.0, 0.0, 0.0);
    p.pid_gains_pose_linear = PidGains::new(200.0, 40.0, 0.0);
    p.pid_gains_pose_angular = PidGains::new(40.0, 5.0, 0.0);
    p.pose_integral_limit = Vector6::repeat(100.0);
    p.total_mass_inertia = Vector6::new(53.8, 56.1, 90.2, 1.54, 1.41, 1.68);
    p.validate().expect("valid");
    p
}

/// A rigid body through `model` (the truth), thrust through the spin-up lag, motor `dead` at
/// `fraction` from `fault_s` on, odometry at 50 Hz with velocity noise.
struct Plant {
    model: VehicleModel,
    columns: nalgebra::Matrix6xX<f64>,
    position: Vector3<f64>,
    orientation: UnitQuaternion<f64>,
    twist: Vector6<f64>,
    thrust: Vec<f64>,
    rng: SplitMix64,
}

impl Plant {
    fn new(params: &ChassisControllerParams) -> Self {
        Self {
            model: VehicleModel::from_params(params),
            columns: params.motor_coefficients.clone(),
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            twist: Vector6::zeros(),
            thrust: vec![0.0; params.motor_count()],
            rng: SplitMix64::new(7),
        }
    }

    fn step(&mut self, commanded: &[f64], fractions: &[f64], dt: f64) {
        let keep = (-dt / self.model.thrust_lag_s).exp();
        for (i, t) in self.thrust.iter_mut().enumerate() {
            *t = commanded[i] + (*t - commanded[i]) * keep;
        }
        let applied: Vec<f64> = self
            .thrust
            .iter()
            .zip(fractions)
            .map(|(t, f)| t * f)
            .collect();
        let wrench = &self.columns * nalgebra::DVector::from_vec(applied);
        let wrench = Vector6::from_fn(|k, _| wrench[k])
            + self.model.restoring(&self.orientation)
            + self.model.damping(&self.twist)
            + self.model.coriolis(&self.twist);
        self.twist += wrench.component_div(&self.model.mass_inertia) * dt;
        let linear = Vector3::new(self.twist[0], self.twist[1], self.twist[2]);
        self.position += self.orientation * linear * dt;
        let rate = Vector3::new(self.twist[3], self.twist[4], self.twist[5]);
        self.orientation *= UnitQuaternion::from_scaled_axis(rate * dt);
    }

    fn odometry(&mut self) -> Odometry {
        let mut twist = self.twist;
        for k in 0..6 {
            twist[k] += self.rng.gaussian() * if k < 3 { 0.01 } else { 0.002 };
        }
        Odometry {
            position: self.position,
            orientation: *self.orientation.quaternion(),
            twist,
        }
    }
}

/// Runs a hold to `end_s`, motor `motor` at `fraction` from `fault_s`; returns the
/// detections (time s, motor) and the heap operations made by the ticks.
fn run(
    tick: &mut VehicleTick<Nowhere>,
    plant: &mut Plant,
    (motor, fraction, fault_s): (usize, f64, f64),
    (from_s, end_s): (f64, f64),
) -> (Vec<(f64, usize)>, u64) {
    let n = plant.thrust.len();
    let mut fractions = vec![1.0; n];
    let mut found = Vec::with_capacity(16);
    let mut inputs = TickInputs {
        state: Some(VehicleState::Holding),
        ..TickInputs::default()
    };
    let mut heap = 0;
    let ticks = ((end_s - from_s) * 1000.0).round() as u64;
    let start = (from_s * 1000.0).round() as u64;
    for k in start..start + ticks {
        let now_ns = (k + 1) * 1_000_000;
        let t = now_ns as f64 * 1e-9;
        if k % 20 == 0 {
            inputs.odometry = Stamped::new(plant.odometry(), now_ns);
        }
        inputs.cmd = Stamped::new(Vector6::zeros(), now_ns);
        inputs.hold_request = (k == 1).then_some(HoldCommand {
            kind: HoldType::Global,
            pose: Pose {
                position: Vector3::zeros(),
                orientation: UnitQuaternion::identity(),
            },
        });
        if t >= fault_s {
            fractions[motor] = fraction;
        }
        let before = heap_operations();
        let outcome = tick.step(now_ns, &inputs);
        heap += heap_operations() - before;
        if let Some(d) = outcome.fault {
            found.push((t, d.motor));
        }
        plant.step(outcome.decision.thrust(), &fractions, 0.001);
    }
    (found, heap)
}

fn vehicle(params: &ChassisControllerParams) -> VehicleTick<Nowhere> {
    let controller = ChassisController::new(params).expect("valid");
    VehicleTick::new(controller, SupervisorSettings::default(), Nowhere)
}

#[test]
fn a_dead_motor_is_found_named_and_disabled_without_a_heap_operation() {
    let params = params();
    let mut tick = vehicle(&params);
    let mut plant = Plant::new(&params);
    // Motor 4, front vertical, carries about 11 N of the net buoyancy.
    let (found, heap) = run(&mut tick, &mut plant, (4, 0.0, 10.0), (0.0, 20.0));
    assert_eq!(heap, 0, "the ticks made {heap} heap operations");
    assert_eq!(found.len(), 1, "{found:?}");
    let (t, motor) = found[0];
    assert_eq!(motor, 4);
    assert!((10.0..12.0).contains(&t), "found at {t} s");
    let controller = tick.supervisor().controller();
    assert!(controller.disabled()[4]);
    assert!(
        controller.params().disabled_motors.is_empty(),
        "configured set untouched"
    );
    assert!(tick.faults().detected()[4]);
    assert!(
        tick.supervisor()
            .controller()
            .disabled()
            .iter()
            .filter(|d| **d)
            .count()
            == 1
    );
}

#[test]
fn a_healthy_vehicle_raises_no_alarm_even_with_a_bad_model_figure() {
    let params = params();
    let mut tick = vehicle(&params);
    let mut plant = Plant::new(&params);
    // The truth is 30 % heavier and carries 2 cm more of centre-of-buoyancy height than the
    // controller's figures: a constant residual the baseline takes in.
    plant.model.mass_inertia *= 1.3;
    plant.model.center_of_buoyancy.z += 0.02;
    plant.model.volume_m3 *= 1.05;
    let (found, _) = run(&mut tick, &mut plant, (0, 1.0, 0.0), (0.0, 60.0));
    assert!(found.is_empty(), "{found:?}");
}

#[test]
fn a_changed_disabled_motors_or_restore_motor_puts_a_detected_motor_back() {
    let params = params();
    let mut tick = vehicle(&params);
    let mut plant = Plant::new(&params);
    let (found, _) = run(&mut tick, &mut plant, (4, 0.0, 10.0), (0.0, 14.0));
    assert_eq!(found.first().map(|f| f.1), Some(4));
    // A gain change (same disabled_motors) keeps it disabled.
    let mut gains = params.clone();
    gains.pid_gains_vel_linear = PidGains::new(160.0, 0.0, 0.0);
    let mut next = ChassisController::new(&gains).expect("valid");
    tick.supervisor_mut().swap_controller(&mut next);
    let _ = run(&mut tick, &mut plant, (4, 0.0, 0.0), (14.0, 14.1));
    assert!(tick.supervisor().controller().disabled()[4]);
    // The operator sets disabled_motors to [4], then back to []: the motor drives again.
    for list in [vec![4], vec![]] {
        let mut changed = params.clone();
        changed.disabled_motors = list;
        let mut next = ChassisController::new(&changed).expect("valid");
        tick.supervisor_mut().swap_controller(&mut next);
        let _ = run(&mut tick, &mut plant, (4, 1.0, 0.0), (14.1, 14.2));
    }
    assert!(!tick.supervisor().controller().disabled()[4]);
    assert!(!tick.faults().detected()[4]);
    // restore_motor does the same without a params change.
    let (found, _) = run(&mut tick, &mut plant, (4, 0.0, 20.0), (14.2, 26.0));
    assert_eq!(found.first().map(|f| f.1), Some(4), "found again");
    tick.restore_motor(4);
    assert!(!tick.supervisor().controller().disabled()[4]);
}

#[test]
fn bad_settings_and_models_are_refused_with_their_name() {
    let params = params();
    let model = VehicleModel::from_params(&params);
    let bad = FaultSettings {
        threshold: f64::NAN,
        ..FaultSettings::default()
    };
    match FaultDetector::new(&params, model, bad) {
        Err(FaultError::Setting { name, .. }) => assert_eq!(name, "threshold"),
        other => panic!("{other:?}"),
    }
    let mut broken = model;
    broken.mass_inertia[2] = 0.0;
    assert_eq!(
        FaultDetector::new(&params, broken, FaultSettings::default()).err(),
        Some(FaultError::Model)
    );
    let off = FaultSettings {
        design_loss: 1.5,
        ..FaultSettings::default()
    };
    assert!(off.validate().is_err());
    assert!(FaultSettings::default().validate().is_ok());
}
