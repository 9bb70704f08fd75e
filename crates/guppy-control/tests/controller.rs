//! The chassis controller against hand-derived cases and random inputs.

use guppy_control::allocation::AllocationStatus;
use guppy_control::controller::{
    ChassisController, Fault, InputField, Inputs, MAX_TICK_DT_S, Odometry, Outputs,
};
use guppy_control::params::{ChassisControllerParams, PidGains};
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use guppy_control::thruster::ThrusterModel;
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;

mod common;
use common::guppy_params;

const GRAVITY: f64 = 9.80665;

fn at_rest() -> Inputs {
    Inputs {
        enabled: true,
        ..Inputs::default()
    }
}

fn controller(params: &ChassisControllerParams) -> ChassisController {
    ChassisController::new(params).expect("valid controller")
}

fn assert_idle(out: &Outputs) {
    assert!(!out.active);
    assert!(out.thrust().iter().all(|&t| t == 0.0), "{:?}", out.thrust());
    assert!(
        out.throttle().iter().all(|&t| t == 0.0),
        "{:?}",
        out.throttle()
    );
    assert_eq!(out.allocation.status, AllocationStatus::Idle);
}

/// Upright and at rest on the hold target, only the restoring term acts: Guppy is 45.4 N
/// buoyant, so the controller asks for -(B - W) = -45.4 N of Fz and no torque.
#[test]
fn upright_at_rest_only_cancels_net_buoyancy() {
    let mut c = controller(&guppy_params());
    let out = c.tick(&at_rest(), 0.001);
    let net = (1000.0 * 0.03963 - 35.0) * GRAVITY;
    assert!((out.restoring[2] + net).abs() < 1e-9, "{}", out.restoring);
    assert!(out.velocity.norm() < 1e-12 && out.hold.norm() < 1e-12 && out.drag.norm() < 1e-12);
    assert!((out.wrench - out.restoring).norm() < 1e-12);
    // The four vertical thrusters push down (their +thrust is along -z): positive thrust.
    for motor in 4..8 {
        assert!(out.thrust()[motor] > 10.0, "{:?}", out.thrust());
        assert!(out.throttle()[motor] > 0.0);
    }
    assert!((out.allocation.achieved[2] + net * 0.9756).abs() < 0.05 * net);
    assert_eq!(out.locked, [true; 6]);
}

/// The seed's text: with a zero command the velocity loop still resists motion. Drifting at
/// 0.2 m/s, P = 100 gives -20 N of surge.
#[test]
fn zero_command_resists_motion() {
    let mut p = guppy_params();
    p.pid_gains_pose_linear = PidGains::new(0.0, 0.0, 0.0);
    let mut c = controller(&p);
    c.tick(&at_rest(), 0.001);
    let mut drifting = at_rest();
    drifting.odometry.twist[0] = 0.2;
    let out = c.tick(&drifting, 0.001);
    assert!((out.velocity[0] + 20.0).abs() < 1e-9, "{}", out.velocity);
}

#[test]
fn commanded_velocity_is_tracked_outside_the_deadband() {
    let mut c = controller(&guppy_params());
    c.tick(&at_rest(), 0.001);
    let mut surge = at_rest();
    surge.command[0] = 0.5;
    surge.odometry.twist[0] = 0.3;
    let out = c.tick(&surge, 0.001);
    assert!((out.velocity[0] - 100.0 * 0.2).abs() < 1e-9);
    assert!(!out.locked[0] && out.locked[1]);
    // Inside the deadband the command counts as zero: hold, and brake the measured speed.
    surge.command[0] = 0.05;
    let out = c.tick(&surge, 0.001);
    assert!((out.velocity[0] + 100.0 * 0.3).abs() < 1e-9);
}

#[test]
fn restoring_torque_is_compensated_when_tilted() {
    let mut p = guppy_params();
    p.pid_gains_pose_angular = PidGains::new(0.0, 0.0, 0.0);
    let mut c = controller(&p);
    let roll: f64 = 0.3;
    let mut tilted = at_rest();
    tilted.odometry.orientation = *UnitQuaternion::from_euler_angles(roll, 0.0, 0.0).quaternion();
    let out = c.tick(&tilted, 0.001);
    // Buoyancy at 8 cm above the CM rights the vehicle with -h B sin(roll) about x; the
    // compensation is its negative.
    let buoyancy = 1000.0 * 0.03963 * GRAVITY;
    assert!((out.restoring[3] - 0.08 * buoyancy * roll.sin()).abs() < 1e-9);
}

/// `restoring_torque_fraction` scales the torque rows only: at 0.5 the same tilt gets half the
/// torque above and the whole net buoyancy, rotated into the body frame.
#[test]
fn restoring_torque_fraction_scales_the_torque_not_the_force() {
    let mut p = guppy_params();
    p.pid_gains_pose_angular = PidGains::new(0.0, 0.0, 0.0);
    p.restoring_torque_fraction = 0.5;
    let mut c = controller(&p);
    let roll: f64 = 0.3;
    let mut tilted = at_rest();
    tilted.odometry.orientation = *UnitQuaternion::from_euler_angles(roll, 0.0, 0.0).quaternion();
    let out = c.tick(&tilted, 0.001);
    let buoyancy = 1000.0 * 0.03963 * GRAVITY;
    let net = buoyancy - 35.0 * GRAVITY;
    assert!((out.restoring[3] - 0.5 * 0.08 * buoyancy * roll.sin()).abs() < 1e-9);
    assert!(
        (out.restoring[1] + net * roll.sin()).abs() < 1e-9,
        "{}",
        out.restoring
    );
    assert!(
        (out.restoring[2] + net * roll.cos()).abs() < 1e-9,
        "{}",
        out.restoring
    );
    for bad in [1.5, -0.1, f64::NAN] {
        p.restoring_torque_fraction = bad;
        let error = p.validate().expect_err("out of [0, 1]").to_string();
        assert!(error.contains("restoring_torque_fraction"), "{error}");
    }
}

#[test]
fn disabled_gives_zero_everywhere_and_re_enabling_resets_the_state() {
    let mut p = guppy_params();
    p.pid_gains_vel_linear = PidGains::new(0.0, 50.0, 0.0);
    let mut c = controller(&p);
    // Tracking 0.5 m/s while going 0.7 (a holding axis's velocity integral holds still).
    let mut drifting = at_rest();
    drifting.command[0] = 0.5;
    drifting.odometry.twist[0] = 0.7;
    let mut out = c.tick(&drifting, 0.01);
    for _ in 0..50 {
        out = c.tick(&drifting, 0.01);
    }
    assert!(
        out.velocity[0] < -4.0,
        "the integral has wound up: {}",
        out.velocity[0]
    );

    let mut disabled = drifting;
    disabled.enabled = false;
    let off = c.tick(&disabled, 0.01);
    assert_idle(&off);
    assert_eq!(off.fault, None);

    // Re-enabled somewhere else: integral forgotten, target = where it is now.
    let mut moved = drifting;
    moved.odometry.position = Vector3::new(3.0, -2.0, -1.0);
    let back = c.tick(&moved, 0.01);
    assert!(
        (back.velocity[0] + 50.0 * 0.2 * 0.01).abs() < 1e-9,
        "{}",
        back.velocity[0]
    );
    assert_eq!(back.hold_target.position, moved.odometry.position);
}

#[test]
fn bad_inputs_give_zero_thrust_and_a_fault() {
    let mut c = controller(&guppy_params());
    c.tick(&at_rest(), 0.001);
    let target_before = *c.hold_target();
    let cases: Vec<(Inputs, f64, Fault)> = vec![
        (
            Inputs {
                command: Vector6::repeat(f64::NAN),
                ..at_rest()
            },
            0.001,
            Fault::NonFinite(InputField::Command),
        ),
        (
            {
                let mut i = at_rest();
                i.odometry.position.z = f64::INFINITY;
                i
            },
            0.001,
            Fault::NonFinite(InputField::Position),
        ),
        (
            {
                let mut i = at_rest();
                i.odometry.twist[4] = f64::NAN;
                i
            },
            0.001,
            Fault::NonFinite(InputField::Twist),
        ),
        (
            {
                let mut i = at_rest();
                i.odometry.orientation = Quaternion::new(2.0, 0.0, 0.0, 0.0);
                i
            },
            0.001,
            Fault::QuaternionNorm(2.0),
        ),
        (
            {
                let mut i = at_rest();
                i.odometry.orientation = Quaternion::new(0.0, 0.0, 0.0, 0.0);
                i
            },
            0.001,
            Fault::QuaternionNorm(0.0),
        ),
        (
            {
                let mut i = at_rest();
                i.odometry.twist[0] = 1e9;
                i
            },
            0.001,
            Fault::OutOfRange(InputField::Twist),
        ),
        (at_rest(), 0.0, Fault::TimeStep(0.0)),
        (at_rest(), -0.001, Fault::TimeStep(-0.001)),
        (at_rest(), 5.0, Fault::TimeStep(5.0)),
        (at_rest(), f64::NAN, Fault::TimeStep(f64::NAN)),
    ];
    for (inputs, dt, expected) in cases {
        let out = c.tick(&inputs, dt);
        assert_idle(&out);
        match (out.fault, expected) {
            (Some(Fault::TimeStep(a)), Fault::TimeStep(b)) if a.is_nan() && b.is_nan() => {}
            (fault, _) => assert_eq!(fault, Some(expected)),
        }
    }
    assert_eq!(
        *c.hold_target(),
        target_before,
        "a bad message does not move the target"
    );
    assert!(c.tick(&at_rest(), MAX_TICK_DT_S).active);
}

#[test]
fn disabled_motors_hold_zero_and_the_others_take_over() {
    let mut p = guppy_params();
    let mut c = controller(&p);
    let before = c.tick(&at_rest(), 0.001);
    assert!(before.thrust()[4] > 10.0);

    c.set_disabled_motors(&[4]).expect("motor 4 exists");
    let after = c.tick(&at_rest(), 0.001);
    assert_eq!(after.thrust()[4], 0.0);
    assert_eq!(after.throttle()[4], 0.0);
    let others: f64 = after.thrust()[5..8].iter().sum();
    let all: f64 = before.thrust()[4..8].iter().sum();
    assert!(
        others > 0.9 * all,
        "the other verticals take over: {:?}",
        after.thrust()
    );
    assert!(c.set_disabled_motors(&[8]).is_err());

    // Also from the parameters.
    p.disabled_motors = vec![0, 6];
    let mut c = controller(&p);
    let out = c.tick(&at_rest(), 0.001);
    assert_eq!((out.thrust()[0], out.thrust()[6]), (0.0, 0.0));
}

/// A demand far beyond reach saturates the allocator; the velocity integral must not keep
/// growing in the saturated direction.
#[test]
fn integral_does_not_wind_up_into_saturation() {
    let mut p = guppy_params();
    p.pid_gains_vel_linear = PidGains::new(0.0, 200.0, 0.0);
    p.velocity_integral_limit = Vector6::repeat(1e6);
    let mut c = controller(&p);
    let mut push = at_rest();
    push.command[0] = 2.0; // 2 m/s, the vehicle stays still: error 2 m/s forever
    let mut out = c.tick(&push, 0.01);
    let mut saturated_at = None;
    for k in 0..2000 {
        out = c.tick(&push, 0.01);
        if out.allocation.any_saturated() && saturated_at.is_none() {
            saturated_at = Some((k, out.velocity[0]));
        }
    }
    let (_, integral_at_saturation) = saturated_at.expect("the demand saturates");
    assert!(
        out.velocity[0] <= integral_at_saturation + 200.0 * 2.0 * 0.01 + 1e-9,
        "integral grew from {integral_at_saturation} to {}",
        out.velocity[0]
    );
}

#[test]
fn hold_commands_move_the_target() {
    let mut c = controller(&guppy_params());
    let mut inputs = at_rest();
    inputs.odometry.position = Vector3::new(1.0, 1.0, -2.0);
    inputs.odometry.orientation = *UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0).quaternion();
    c.tick(&inputs, 0.001);
    inputs.hold_command = Some(HoldCommand {
        kind: HoldType::Local,
        pose: Pose {
            position: Vector3::new(2.0, 0.0, 0.0),
            orientation: UnitQuaternion::identity(),
        },
    });
    let out = c.tick(&inputs, 0.001);
    let expected = Vector3::new(1.0 + 2.0 * 1f64.cos(), 1.0 + 2.0 * 1f64.sin(), -2.0);
    assert!((out.hold_target.position - expected).norm() < 1e-12);
    // 2 m ahead in body x: the pose loop pushes forward (P = 300).
    assert!((out.hold[0] - 600.0).abs() < 1e-9, "{}", out.hold);
}

#[test]
fn linear_thruster_model_is_the_originals() {
    let mut p = guppy_params();
    p.thruster_model = ThrusterModel::Linear;
    let mut c = controller(&p);
    let out = c.tick(&at_rest(), 0.001);
    for (thrust, throttle) in out.thrust().iter().zip(out.throttle()) {
        let expected = if *thrust > 0.0 {
            thrust / 64.23356
        } else {
            thrust / 49.382
        };
        assert!((throttle - expected).abs() < 1e-12);
    }
}

fn finite_inputs() -> impl Strategy<Value = (Inputs, f64)> {
    let vector6 = |scale: f64| prop::array::uniform6(-scale..scale).prop_map(Vector6::from);
    (
        vector6(3.0),
        prop::array::uniform3(-50.0..50.0f64),
        (prop::array::uniform4(-1.0..1.0f64), 0.96..1.04f64),
        vector6(5.0),
        any::<bool>(),
        1e-5..0.2f64,
        prop::option::of((0u8..4, prop::array::uniform3(-10.0..10.0f64))),
    )
        .prop_map(|(command, position, (q, norm), twist, enabled, dt, hold)| {
            let raw = Quaternion::new(q[3], q[0], q[1], q[2]);
            let orientation = if raw.norm() > 1e-3 {
                raw.normalize() * norm
            } else {
                Quaternion::identity()
            };
            let hold_command = hold.map(|(kind, offset)| HoldCommand {
                kind: HoldType::from_u8(kind).expect("0..4"),
                pose: Pose {
                    position: Vector3::from(offset),
                    orientation: UnitQuaternion::from_euler_angles(offset[0], offset[1], offset[2]),
                },
            });
            (
                Inputs {
                    command,
                    odometry: Odometry {
                        position: Vector3::from(position),
                        orientation,
                        twist,
                    },
                    enabled,
                    hold_command,
                },
                dt,
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// For every finite input sequence the outputs are finite, the thrusts within bounds (or
    /// zero when idle) and the throttles in [-1, 1].
    #[test]
    fn finite_inputs_give_finite_bounded_outputs(
        sequence in prop::collection::vec(finite_inputs(), 1..40),
        with_integral in any::<bool>(),
    ) {
        let mut p = guppy_params();
        if with_integral {
            p.pid_gains_vel_linear = PidGains::new(100.0, 20.0, 5.0);
            p.pid_gains_pose_angular = PidGains::new(100.0, 10.0, 10.0);
        }
        let mut c = controller(&p);
        for (inputs, dt) in &sequence {
            let out = c.tick(inputs, *dt);
            let terms = [out.velocity, out.drag, out.restoring, out.hold, out.wrench,
                         out.allocation.achieved, out.allocation.residual, out.hold_error];
            prop_assert!(terms.iter().all(|t| t.iter().all(|v| v.is_finite())));
            prop_assert_eq!(out.fault, None);
            for (i, &thrust) in out.thrust().iter().enumerate() {
                prop_assert!(thrust.is_finite());
                if out.active {
                    prop_assert!((-49.382..=64.23356).contains(&thrust), "motor {} {}", i, thrust);
                } else {
                    prop_assert_eq!(thrust, 0.0);
                }
            }
            prop_assert!(out.throttle().iter().all(|t| (-1.0..=1.0).contains(t)));
            prop_assert_eq!(out.active, inputs.enabled);
        }
    }

    /// Any input containing a NaN anywhere is rejected with zero thrust, never a panic.
    #[test]
    fn nan_anywhere_is_rejected(
        (inputs, dt) in finite_inputs(),
        field in 0usize..17,
    ) {
        let mut c = controller(&guppy_params());
        let mut bad = inputs;
        bad.enabled = true;
        match field {
            0..=5 => bad.command[field] = f64::NAN,
            6..=8 => bad.odometry.position[field - 6] = f64::NAN,
            9..=12 => bad.odometry.orientation.coords[field - 9] = f64::NAN,
            _ => bad.odometry.twist[field - 13] = f64::NAN,
        }
        let out = c.tick(&bad, dt);
        prop_assert!(matches!(out.fault, Some(Fault::NonFinite(_))));
        prop_assert!(out.thrust().iter().all(|&t| t == 0.0));
    }
}
