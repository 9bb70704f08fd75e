//! Proves the control thread's tick does not touch the heap: a counting global allocator
//! records every allocation on this thread over 10 000 ticks (inputs changing, hold requests
//! and timeout changes through the queue, watchdogs firing and recovering).

mod common;

use common::*;
use guppy_control::VehicleState;
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use guppy_node::control::NoThrusters;
use guppy_node::shared::{ControlCommand, RosEnds};
use nalgebra::Vector6;

#[global_allocator]
static GLOBAL: guppy_alloc_count::CountingAllocator = guppy_alloc_count::CountingAllocator;

/// Allocations and frees made on this thread so far.
fn heap_operations() -> u64 {
    let counts = guppy_alloc_count::counts();
    counts.allocations + counts.frees
}

#[test]
fn control_tick_does_not_allocate_or_free() {
    let (mut control, mut ros) = make_loop(NoThrusters, VehicleState::Holding);
    let command = HoldCommand {
        kind: HoldType::Relative,
        pose: Pose {
            position: nalgebra::Vector3::new(0.1, 0.0, 0.0),
            ..Pose::default()
        },
    };
    // Parameter updates arrive as controllers built on the ROS side (here, before counting).
    let mut updates: Vec<Box<guppy_control::controller::ChassisController>> = (0..3)
        .map(|k| {
            let mut params = control.controller().params().clone();
            params.robot_mass += f64::from(k);
            Box::new(guppy_control::controller::ChassisController::new(&params).expect("valid"))
        })
        .collect();
    // Warm-up.
    for t in 0..100 {
        feed_odometry(&mut ros, ms(t), 0.01);
        control.step(ms(t));
    }
    let before = heap_operations();
    let mut active = 0;
    let mut idle = 0;
    for t in 100..10_100u64 {
        feed_schedule(&mut ros, t, command, &mut updates);
        let out = control.step(ms(t));
        if out.active {
            active += 1;
        } else {
            idle += 1;
        }
        while ros.lateness.pop().is_ok() {}
    }
    let count = heap_operations() - before;
    assert!(updates.is_empty(), "every parameter update was sent");
    let mut replaced = Vec::new();
    while let Ok(old) = ros.returned.pop() {
        replaced.push(old);
    }
    assert_eq!(
        replaced.len(),
        3,
        "the replaced controllers come back to be freed"
    );
    assert_eq!(count, 0, "{count} heap operations in 10 000 ticks");
    assert!(
        active > 1000 && idle > 500,
        "both paths exercised: {active} active, {idle} idle"
    );
}

/// The inputs of tick `t` (ms): odometry and cmd_vel with gaps, hold requests, state changes,
/// parameter updates and one timeout change, all through the ROS side's ends.
fn feed_schedule(
    ros: &mut RosEnds,
    t: u64,
    command: HoldCommand,
    updates: &mut Vec<Box<guppy_control::controller::ChassisController>>,
) {
    let phase = t % 2000;
    // Odometry at 50 Hz, with a 400 ms gap every 2 s (the watchdog fires and recovers).
    if t.is_multiple_of(20) && phase < 1600 {
        feed_odometry(ros, ms(t), 0.05 * ((t as f64) * 0.01).sin());
    }
    if t.is_multiple_of(10) {
        let surge = if phase < 800 { 0.3 } else { 0.0 };
        feed_cmd(ros, ms(t), Vector6::new(surge, 0.0, 0.0, 0.0, 0.0, 0.1));
    }
    if t.is_multiple_of(500) {
        let _ = ros.commands.push(ControlCommand::Hold { id: t, command });
    }
    if t.is_multiple_of(3000) {
        feed_state(ros, ms(t), VehicleState::Disabled);
    }
    if t % 3000 == 100 {
        feed_state(ros, ms(t), VehicleState::Nav);
    }
    if t % 3000 == 1500
        && let Some(update) = updates.pop()
    {
        let _ = ros.commands.push(ControlCommand::Controller(update));
    }
    if t == 5000 {
        let _ = ros.commands.push(ControlCommand::Timeouts {
            cmd_timeout_ns: 400_000_000,
            odom_timeout_ns: 300_000_000,
        });
    }
}
