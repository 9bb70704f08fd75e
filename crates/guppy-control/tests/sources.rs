//! The supervisor's per-axis modes from the sources that are fresh, case by case: degrading
//! when odometry stops, the team's zero-thrust choice, no attitude source, continuity of the
//! hold target across the switch, and the direction of each degraded loop.

mod common;

use common::guppy_params;
use guppy_control::VehicleState;
use guppy_control::controller::{ChassisController, Odometry};
use guppy_control::sources::{
    Feedback, ImuSample, OdometryLoss, SensorInputs, SensorSettings, Source,
};
use guppy_control::supervisor::{Stamped, Supervisor, SupervisorInputs, SupervisorSettings};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

const MS: u64 = 1_000_000;
const SURFACE_PA: f64 = 101_325.0;

fn supervisor() -> Supervisor {
    let controller = ChassisController::new(&guppy_params()).expect("valid params");
    Supervisor::new(
        controller,
        SupervisorSettings {
            cmd_timeout_ns: 500 * MS,
            odom_timeout_ns: 250 * MS,
            initial_state: VehicleState::Holding,
        },
    )
}

fn yawed(deg: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(0.0, 0.0, deg.to_radians())
}

/// Odometry at `z` (m, ENU) heading `yaw_deg`, at rest.
fn odometry(z: f64, yaw_deg: f64) -> Odometry {
    Odometry {
        position: Vector3::new(1.0, 2.0, z),
        orientation: *yawed(yaw_deg).quaternion(),
        twist: Vector6::zeros(),
    }
}

/// Pressure at `depth` m below the surface, with the controller's water.
fn pressure(depth: f64) -> f64 {
    let p = guppy_params();
    SURFACE_PA + p.water_density * p.gravity * depth
}

fn sensors(at_ns: u64, depth: f64, imu_yaw_deg: f64) -> SensorInputs {
    SensorInputs {
        imu: Stamped::new(
            ImuSample {
                orientation: *yawed(imu_yaw_deg).quaternion(),
                angular_velocity: Vector3::zeros(),
            },
            at_ns,
        ),
        pressure_pa: Stamped::new(pressure(depth), at_ns),
        dvl_velocity: Stamped::default(),
    }
}

/// 2 s with odometry at z = -1 m heading 30 deg and the sensors at 3 m depth heading 10 deg
/// (their own frames), then odometry stops; returns the supervisor at 2 s.
fn run_with_odometry(s: &mut Supervisor) -> u64 {
    let mut t = 0;
    for k in 1..=200u64 {
        t = k * 10 * MS;
        let i = SupervisorInputs {
            odometry: Stamped::new(odometry(-1.0, 30.0), t),
            ..SupervisorInputs::default()
        };
        let d = s.step_with_sensors(t, &i, &sensors(t, 3.0, 10.0));
        assert!(d.active() && d.odom_fresh);
        assert!(d.axes.iter().all(|a| a.source == Source::Odometry));
    }
    t
}

#[test]
fn stale_odometry_with_imu_and_depth_keeps_attitude_heading_and_depth() {
    let mut s = supervisor();
    let last_odometry = run_with_odometry(&mut s);
    let stale = SupervisorInputs {
        odometry: Stamped::new(odometry(-1.0, 30.0), last_odometry),
        ..SupervisorInputs::default()
    };
    let mut changes = 0;
    let mut d = None;
    for k in 1..=100u64 {
        let t = last_odometry + k * 10 * MS;
        let step = s.step_with_sensors(t, &stale, &sensors(t, 3.0, 10.0));
        changes += u64::from(step.mode_changed);
        d = Some(step);
    }
    let d = d.expect("stepped");
    assert!(d.active(), "thrust stays on");
    assert!(!d.odom_fresh);
    let feedback = d.axes.map(|a| a.feedback);
    assert_eq!(
        feedback,
        [
            Feedback::FeedForward,
            Feedback::FeedForward,
            Feedback::Full,
            Feedback::Full,
            Feedback::Full,
            Feedback::Full
        ]
    );
    assert_eq!(d.axes[2].source, Source::Pressure);
    assert_eq!(d.axes[5].source, Source::Imu);
    assert_eq!(changes, 1, "one change, when odometry went stale");
    assert_eq!(s.counters().mode_changes, 1);
    assert!(s.counters().degraded_ticks >= 75);
    // The estimate stays in odometry's frame: no depth or heading error appears at the switch
    // though the sensors' own frames differ by 4 m of z and 20 deg of heading.
    let error = d.controller.hold_error;
    assert!(error[2].abs() < 1e-6, "depth error {}", error[2]);
    assert!(error[5].abs() < 1e-6, "heading error {}", error[5]);
    // x and y hold nothing.
    assert_eq!((d.controller.hold[0], d.controller.hold[1]), (0.0, 0.0));
    assert_eq!(
        (d.controller.velocity[0], d.controller.velocity[1]),
        (0.0, 0.0)
    );
}

#[test]
fn degraded_loops_push_back_the_right_way() {
    let mut s = supervisor();
    let last_odometry = run_with_odometry(&mut s);
    let stale = SupervisorInputs {
        odometry: Stamped::new(odometry(-1.0, 30.0), last_odometry),
        ..SupervisorInputs::default()
    };
    // Past odom_timeout: degraded.
    let stale_from = last_odometry + 300 * MS;
    for k in 1..30 {
        let t = last_odometry + k * 10 * MS;
        s.step_with_sensors(t, &stale, &sensors(t, 3.0, 10.0));
    }
    let before = s.step_with_sensors(stale_from, &stale, &sensors(stale_from, 3.0, 10.0));
    assert!(before.active() && !before.odom_fresh);
    // 10 cm deeper and turned 5 deg left: push up, turn right.
    let mut d = before;
    for k in 1..=100u64 {
        let t = stale_from + k * 10 * MS;
        d = s.step_with_sensors(t, &stale, &sensors(t, 3.1, 15.0));
    }
    assert!(
        d.controller.hold_error[2] > 0.09,
        "{}",
        d.controller.hold_error[2]
    );
    assert!(d.controller.hold[2] > before.controller.hold[2]);
    assert!(d.controller.hold_error[5] < -0.08);
    assert!(d.controller.hold[5] < before.controller.hold[5]);
}

#[test]
fn surge_without_velocity_source_is_feed_forward_only() {
    let mut s = supervisor();
    let mut i = SupervisorInputs::default();
    let mut surge = Vector6::zeros();
    surge[0] = 0.3;
    let mut d = None;
    for k in 1..=300u64 {
        let t = k * 10 * MS;
        i.cmd = Stamped::new(surge, t);
        d = Some(s.step_with_sensors(t, &i, &sensors(t, 2.0, 0.0)));
    }
    let d = d.expect("stepped");
    assert!(d.active(), "no odometry ever: the IMU and depth drive");
    let out = &d.controller;
    assert_eq!(
        out.velocity[0], 0.0,
        "no velocity loop without a measurement"
    );
    assert!(
        (out.reference[0] - 0.3).abs() < 1e-9,
        "shaped to the command"
    );
    // Guppy's surge drag at 0.3 m/s: 1/2 rho Cd A v^2 through the effect matrix.
    let p = guppy_params();
    let drag = 0.5 * p.water_density * p.drag_coefficients[0] * p.drag_areas[0] * 0.09;
    let expected = (p.drag_effect_matrix.column(0) * drag)[0];
    assert!(
        (out.drag[0] - expected).abs() < 1e-9,
        "{} vs {expected}",
        out.drag[0]
    );
}

#[test]
fn zero_thrust_when_the_team_asks_for_it_or_no_attitude_source() {
    let mut s = supervisor();
    s.set_sensor_settings(SensorSettings {
        odometry_loss: OdometryLoss::ZeroThrust,
        ..SensorSettings::default()
    });
    let last_odometry = run_with_odometry(&mut s);
    let stale = SupervisorInputs {
        odometry: Stamped::new(odometry(-1.0, 30.0), last_odometry),
        ..SupervisorInputs::default()
    };
    let t = last_odometry + 300 * MS;
    let d = s.step_with_sensors(t, &stale, &sensors(t, 3.0, 10.0));
    assert!(!d.active() && d.thrust().iter().all(|&f| f == 0.0));
    assert!(d.axes.iter().all(|a| a.feedback == Feedback::Off));

    let mut s = supervisor();
    let last_odometry = run_with_odometry(&mut s);
    // The IMU stopped with the odometry: only the depth is fresh.
    let t = last_odometry + 300 * MS;
    let mut only_depth = sensors(t, 3.0, 10.0);
    only_depth.imu.received_ns = last_odometry;
    let d = s.step_with_sensors(t, &stale, &only_depth);
    assert!(!d.active() && d.thrust().iter().all(|&f| f == 0.0));
}

#[test]
fn bad_imu_samples_do_not_drive() {
    let mut s = supervisor();
    let t = 10 * MS;
    let mut bad = sensors(t, 2.0, 0.0);
    bad.imu.value.orientation.coords[1] = f64::NAN;
    let d = s.step_with_sensors(t, &SupervisorInputs::default(), &bad);
    assert!(!d.active() && d.controller.fault.is_none());
    bad.imu.value.orientation.coords *= 1.5;
    bad.imu.value.orientation.coords[1] = 0.0;
    let d = s.step_with_sensors(2 * t, &SupervisorInputs::default(), &bad);
    assert!(!d.active());
}

#[test]
fn odometry_returning_takes_x_and_y_where_the_vehicle_is() {
    let mut s = supervisor();
    let last_odometry = run_with_odometry(&mut s);
    let stale = SupervisorInputs {
        odometry: Stamped::new(odometry(-1.0, 30.0), last_odometry),
        ..SupervisorInputs::default()
    };
    let mut t = last_odometry;
    for _ in 0..100 {
        t += 10 * MS;
        s.step_with_sensors(t, &stale, &sensors(t, 3.0, 10.0));
    }
    // Back, 1 m further along x: no pull back to where odometry stopped.
    t += 10 * MS;
    let mut moved = odometry(-1.0, 30.0);
    moved.position.x += 1.0;
    let back = SupervisorInputs {
        odometry: Stamped::new(moved, t),
        ..SupervisorInputs::default()
    };
    let d = s.step_with_sensors(t, &back, &sensors(t, 3.0, 10.0));
    assert!(d.odom_fresh && d.mode_changed);
    assert!(d.controller.hold_error.fixed_rows::<3>(0).norm() < 1e-6);
    assert!((d.controller.hold_target.position.x - 2.0).abs() < 1e-6);
}

#[test]
fn first_odometry_after_the_imu_takes_depth_and_heading_where_the_vehicle_is() {
    // The IMU and pressure drive first (their frames: depth 3 m, heading 10 deg); then
    // odometry arrives in its own frame (z = -1 m, heading 30 deg): no 2 m or 20 deg jump.
    let mut s = supervisor();
    let mut t = 0;
    for k in 1..=50u64 {
        t = k * 10 * MS;
        let d = s.step_with_sensors(t, &SupervisorInputs::default(), &sensors(t, 3.0, 10.0));
        assert!(d.active());
    }
    t += 10 * MS;
    let with_odometry = SupervisorInputs {
        odometry: Stamped::new(odometry(-1.0, 30.0), t),
        ..SupervisorInputs::default()
    };
    let d = s.step_with_sensors(t, &with_odometry, &sensors(t, 3.0, 10.0));
    assert!(d.odom_fresh && d.mode_changed);
    assert!(
        d.controller.hold_error.norm() < 1e-6,
        "{}",
        d.controller.hold_error
    );
    assert!((d.controller.hold_target.position.z + 1.0).abs() < 1e-6);
}
