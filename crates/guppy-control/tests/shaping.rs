//! The controller's command shaping, acceleration feed-forward and the hand-overs between the
//! pose and the velocity loop, against hand-derived cases and a one-axis closed loop.

use guppy_control::controller::{ChassisController, Inputs, Outputs};
use guppy_control::params::{ChassisControllerParams, PidGains};
use nalgebra::Vector6;

mod common;
use common::guppy_params;

const DT: f64 = 0.001;

fn at_rest() -> Inputs {
    Inputs {
        enabled: true,
        ..Inputs::default()
    }
}

/// Guppy with surge shaped at 0.5 m/s^2 and 2 m/s^3 and a 50 kg total mass in surge.
fn shaped_params() -> ChassisControllerParams {
    let mut p = guppy_params();
    p.velocity_acceleration_limit[0] = 0.5;
    p.velocity_jerk_limit[0] = 2.0;
    p.total_mass_inertia[0] = 50.0;
    p.validate().expect("valid shaped parameters");
    p
}

/// A 0.3 m/s surge step with the vehicle held still: the reference is the S-curve of the
/// limits (rate <= 0.5 m/s^2, rate changes <= 2 m/s^3 x 1 ms), never past the command, and
/// lands on it after 0.85 s (0.25 s ramp up, 0.35 s at 0.5 m/s^2, 0.25 s ramp down:
/// 0.0625 + 0.175 + 0.0625 = 0.3 m/s). The feed-forward is 50 kg times the rate.
#[test]
fn a_step_is_followed_within_the_limits_with_mass_times_rate_feed_forward() {
    let mut c = ChassisController::new(&shaped_params()).expect("controller");
    c.tick(&at_rest(), DT);
    let mut surge = at_rest();
    surge.command[0] = 0.3;
    let (mut last_reference, mut last_rate) = (0.0, 0.0);
    let mut arrived = None;
    for tick in 1..=1500 {
        let out = c.tick(&surge, DT);
        let reference = out.reference[0];
        let rate = (reference - last_reference) / DT;
        assert!(reference <= 0.3 + 1e-12, "tick {tick}: {reference}");
        assert!(
            (-1e-9..=0.5 + 1e-9).contains(&rate),
            "tick {tick}: rate {rate}"
        );
        if reference < 0.3 {
            assert!(
                (rate - last_rate).abs() <= 2.0 * DT + 1e-9,
                "tick {tick}: jerk"
            );
            assert!(
                (out.acceleration[0] - 50.0 * rate).abs() < 1e-6,
                "tick {tick}"
            );
        } else {
            arrived.get_or_insert(tick);
        }
        assert_eq!(
            out.acceleration.fixed_rows::<5>(1).norm(),
            0.0,
            "other axes"
        );
        (last_reference, last_rate) = (reference, rate);
    }
    let t = arrived.expect("lands on the command") as f64 * DT;
    assert!((t - 0.85).abs() < 0.02, "arrived at {t} s");
    let out = c.tick(&surge, DT);
    assert_eq!((out.reference[0], out.acceleration[0]), (0.3, 0.0));
}

/// The shaped reference starts at the measured speed: an axis that starts tracking while
/// already moving at the command gets no step and no feed-forward.
#[test]
fn the_reference_starts_at_the_measured_speed() {
    let mut c = ChassisController::new(&shaped_params()).expect("controller");
    let mut drifting = at_rest();
    drifting.odometry.twist[0] = 0.3;
    c.tick(&drifting, DT);
    drifting.command[0] = 0.3;
    let out = c.tick(&drifting, DT);
    assert_eq!(out.reference[0], 0.3);
    assert_eq!(out.acceleration[0], 0.0);
    assert!(out.velocity[0].abs() < 1e-12, "{}", out.velocity[0]);
}

/// The velocity integral holds still while the shaped reference moves (the lag behind a
/// moving reference is the plant's response time, not a disturbance) and integrates once the
/// reference has landed: held still under a 0.3 m/s step with PI gains 200 / 100, the velocity
/// term is exactly 200 x (reference - 0) until the landing at 0.85 s, and 100 x 0.3 x 0.5 s =
/// 15 N more than the proportional part half a second later.
#[test]
fn the_velocity_integral_waits_for_the_reference_to_land() {
    let mut c = ChassisController::new(&pi_params()).expect("controller");
    c.tick(&at_rest(), DT);
    let mut surge = at_rest();
    surge.command[0] = 0.3;
    let mut landed = 0;
    for tick in 1..=1350 {
        let out = c.tick(&surge, DT);
        let proportional = 200.0 * out.reference[0];
        if out.reference[0] < 0.3 {
            assert!(
                landed == 0,
                "tick {tick}: the reference moved after landing"
            );
            assert!(
                (out.velocity[0] - proportional).abs() < 1e-9,
                "tick {tick}: {} against P alone {proportional}",
                out.velocity[0]
            );
        } else if landed == 0 {
            landed = tick;
        }
    }
    let out = c.tick(&surge, DT);
    let integral = out.velocity[0] - 200.0 * 0.3;
    let expected = 100.0 * 0.3 * (1351 - landed) as f64 * DT;
    assert!(
        (0.8..0.9).contains(&(landed as f64 * DT)),
        "landed at tick {landed}"
    );
    assert!(
        (integral - expected).abs() < 0.05,
        "integral {integral} N, expected {expected} N"
    );
}

/// Surge of a 50 kg vehicle with 20 N s/m of damping under a constant force `push` (N),
/// driven by the controller's surge wrench; the controller sees the true state.
struct Surge {
    position: f64,
    speed: f64,
    push: f64,
}

impl Surge {
    fn step(&mut self, c: &mut ChassisController, command: f64) -> Outputs {
        let mut inputs = at_rest();
        inputs.command[0] = command;
        inputs.odometry.position.x = self.position;
        inputs.odometry.twist[0] = self.speed;
        let out = c.tick(&inputs, DT);
        let force = out.wrench[0] + self.push - 20.0 * self.speed;
        self.speed += force / 50.0 * DT;
        self.position += self.speed * DT;
        out
    }
}

fn pi_params() -> ChassisControllerParams {
    let mut p = shaped_params();
    p.pid_gains_vel_linear = PidGains::new(200.0, 100.0, 0.0);
    p.pid_gains_pose_linear = PidGains::new(200.0, 50.0, 0.0);
    p.validate().expect("valid");
    p
}

/// Released after cruising at 0.3 m/s, the vehicle comes to rest without reversing and is
/// held where it stopped: no pull-back towards where the velocity integral would want it.
#[test]
fn a_release_stops_without_bounce_back() {
    let mut c = ChassisController::new(&pi_params()).expect("controller");
    let mut plant = Surge {
        position: 0.0,
        speed: 0.0,
        push: 0.0,
    };
    for _ in 0..6000 {
        plant.step(&mut c, 0.3);
    }
    assert!(
        (plant.speed - 0.3).abs() < 0.005,
        "cruising: {}",
        plant.speed
    );
    let mut farthest = plant.position;
    for _ in 0..8000 {
        plant.step(&mut c, 0.0);
        assert!(plant.speed > -0.005, "reversed at {} m/s", plant.speed);
        farthest = farthest.max(plant.position);
    }
    assert!(plant.speed.abs() < 1e-3, "at rest: {}", plant.speed);
    assert!(
        farthest - plant.position < 0.01,
        "pulled back {}",
        farthest - plant.position
    );
}

/// The same against a steady 10 N push backwards (a current): the force that holds against
/// it is carried through the release (pose integral -> velocity integral -> back to the pose
/// integral at the capture), so the vehicle neither drifts back while it settles nor after.
#[test]
fn a_release_against_a_current_stops_without_bounce_back() {
    let mut c = ChassisController::new(&pi_params()).expect("controller");
    let mut plant = Surge {
        position: 0.0,
        speed: 0.0,
        push: -10.0,
    };
    for _ in 0..20000 {
        plant.step(&mut c, 0.0);
    }
    for _ in 0..6000 {
        plant.step(&mut c, 0.3);
    }
    assert!(
        (plant.speed - 0.3).abs() < 0.005,
        "cruising: {}",
        plant.speed
    );
    let mut farthest = plant.position;
    let mut last = plant.step(&mut c, 0.0);
    for _ in 0..15000 {
        last = plant.step(&mut c, 0.0);
        farthest = farthest.max(plant.position);
    }
    assert!(last.locked[0], "captured");
    assert!(plant.speed.abs() < 1e-3, "at rest: {}", plant.speed);
    assert!(
        farthest - plant.position < 0.01,
        "pulled back {}",
        farthest - plant.position
    );
    assert!(
        (last.wrench[0] - 10.0).abs() < 0.5,
        "holds against the push: {}",
        last.wrench
    );
}

/// Held against a steady 10 N push (a current), the pose integral learns -10 N; when surge
/// starts tracking it is handed to the velocity integral, so the first tracking tick still
/// asks for about -10 N instead of dropping the hold force and being swept away.
#[test]
fn the_pose_integral_is_handed_to_the_velocity_loop() {
    let mut c = ChassisController::new(&pi_params()).expect("controller");
    let mut plant = Surge {
        position: 0.0,
        speed: 0.0,
        push: 10.0,
    };
    let mut holding = plant.step(&mut c, 0.0);
    for _ in 0..20000 {
        holding = plant.step(&mut c, 0.0);
    }
    assert!(
        (holding.wrench[0] + 10.0).abs() < 0.1,
        "held: {}",
        holding.wrench
    );
    assert!(
        plant.position.abs() < 0.005,
        "on target: {}",
        plant.position
    );
    let tracking = plant.step(&mut c, 0.3);
    assert!(!tracking.locked[0]);
    assert!(
        (tracking.velocity[0] + 10.0).abs() < 0.5,
        "{}",
        tracking.velocity[0]
    );
    // While holding, the velocity integral stayed still: only P acted on the small speed.
    assert!(holding.velocity[0].abs() < 0.1, "{}", holding.velocity[0]);
}

/// A given limit of zero on an axis with a known total mass is derived from the wrench the
/// motors can produce; with no mass known the axis is not shaped.
#[test]
fn zero_limits_are_derived_or_none() {
    let mut p = guppy_params();
    p.total_mass_inertia = Vector6::new(50.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    p.validate().expect("valid");
    let limits = guppy_control::shaping::axis_limits(&p);
    assert!(limits[0].acceleration.is_finite() && limits[0].acceleration > 0.0);
    assert!((limits[0].jerk - limits[0].acceleration / 0.2).abs() < 1e-12);
    assert!(limits[1].is_none());
}
