//! The control loop's behaviour, driven with explicit times (no sleeping, no timing asserts):
//! states, watchdogs, hold requests, parameter updates, shutdown zeros.

mod common;

use common::*;
use guppy_control::VehicleState;
use guppy_control::controller::ChassisController;
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use guppy_node::control::{ControlLoop, LoopTiming, NoThrusters};
use guppy_node::shared::{ControlCommand, Returned};
use guppy_node::thrusters::NodeThrusters;
use nalgebra::Vector6;
use std::sync::atomic::Ordering;

#[test]
fn no_thrust_until_odometry_arrives_then_control() {
    let (mut control, mut ros) = make_loop(NoThrusters, VehicleState::Holding);
    let out = *control.step(ms(0));
    assert!(!out.active);
    assert!(out.thrust().iter().all(|&f| f == 0.0));
    assert_eq!(out.odom_age_ns, None);
    feed_odometry(&mut ros, ms(1), 0.0);
    let out = *control.step(ms(2));
    assert!(out.active, "HOLDING with fresh odometry controls");
    assert!(
        out.thrust().iter().any(|f| f.abs() > 1.0),
        "the buoyant vehicle needs thrust"
    );
    assert_eq!(out.state, VehicleState::Holding);
    assert!(!out.state_received, "initial_state in force");
}

#[test]
fn only_driving_states_give_thrust() {
    for state in VehicleState::ALL {
        let (mut control, mut ros) = make_loop(NoThrusters, VehicleState::Disabled);
        feed_odometry(&mut ros, ms(0), 0.0);
        feed_state(&mut ros, ms(0), state);
        let out = *control.step(ms(1));
        assert_eq!(out.active, state.drives(), "{state}");
        assert!(out.state_received);
        if !state.drives() {
            assert!(out.thrust().iter().all(|&f| f == 0.0), "{state}");
            assert!(out.throttle[..8].iter().all(|&t| t == 0.0), "{state}");
        }
    }
}

#[test]
fn initial_state_disabled_gives_zero_until_a_state_arrives() {
    let (mut control, mut ros) = make_loop(NoThrusters, VehicleState::Disabled);
    feed_odometry(&mut ros, ms(0), 0.0);
    assert!(!control.step(ms(1)).active);
    feed_state(&mut ros, ms(2), VehicleState::Teleop);
    assert!(control.step(ms(3)).active);
}

#[test]
fn stale_odometry_zeroes_thrust_until_fresh_odometry_returns() {
    let (mut control, mut ros) = make_loop(NoThrusters, VehicleState::Holding);
    feed_odometry(&mut ros, ms(0), 0.0);
    assert!(control.step(ms(1)).active);
    // 250 ms is the timeout: still fresh at exactly 250 ms, stale after.
    assert!(control.step(ms(250)).active);
    let out = *control.step(ms(251));
    assert!(!out.active);
    assert!(!out.odom_fresh);
    assert!(out.thrust().iter().all(|&f| f == 0.0));
    assert_eq!(out.counters.supervisor.odom_lost, 1);
    feed_odometry(&mut ros, ms(300), 0.0);
    assert!(control.step(ms(301)).active);
}

#[test]
fn stale_cmd_vel_counts_as_a_zero_command() {
    // Two loops with the same odometry: one with a stale surge command, one with none.
    let (mut stale, mut ros_a) = make_loop(NoThrusters, VehicleState::Holding);
    let (mut none, mut ros_b) = make_loop(NoThrusters, VehicleState::Holding);
    feed_cmd(
        &mut ros_a,
        ms(0),
        Vector6::new(0.5, 0.0, 0.0, 0.0, 0.0, 0.0),
    );
    for t in (0..700).step_by(10) {
        feed_odometry(&mut ros_a, ms(t), 0.0);
        feed_odometry(&mut ros_b, ms(t), 0.0);
        let a = *stale.step(ms(t + 1));
        let b = *none.step(ms(t + 1));
        if t > 500 {
            assert!(!a.cmd_fresh);
            assert_eq!(a.wrench_desired, b.wrench_desired, "t = {t} ms");
        }
        if t == 100 {
            assert!(a.cmd_fresh);
            assert!(
                a.wrench_desired[0] > b.wrench_desired[0],
                "the fresh command pushes forward"
            );
        }
    }
}

#[test]
fn measured_dt_reaches_the_controller() {
    let (mut control, mut ros) = make_loop(NoThrusters, VehicleState::Holding);
    feed_odometry(&mut ros, ms(0), 0.0);
    control.step(ms(1));
    let out = *control.step(ms(3));
    assert!((out.dt_s - 0.002).abs() < 1e-12, "dt {}", out.dt_s);
}

#[test]
fn hold_requests_are_applied_when_driving_and_dropped_otherwise() {
    let (mut control, mut ros) = make_loop(NoThrusters, VehicleState::Holding);
    feed_odometry(&mut ros, ms(0), 0.0);
    control.step(ms(1));
    let target = Pose {
        position: nalgebra::Vector3::new(1.0, 0.0, -1.0),
        ..Pose::default()
    };
    let command = HoldCommand {
        kind: HoldType::Global,
        pose: target,
    };
    ros.commands
        .push(ControlCommand::Hold { id: 1, command })
        .expect("queue");
    let out = *control.step(ms(2));
    assert_eq!(ros.acks.last_hold(), (1, true));
    assert_eq!(out.hold_target.position, target.position);
    assert!(out.wrench_desired[0] > 100.0, "pushes toward the target");
    // Disabled: the request is acknowledged as dropped.
    feed_state(&mut ros, ms(3), VehicleState::Disabled);
    ros.commands
        .push(ControlCommand::Hold { id: 2, command })
        .expect("queue");
    control.step(ms(4));
    assert_eq!(ros.acks.last_hold(), (2, false));
    assert_eq!(control.last_outputs().counters.supervisor.holds_dropped, 1);
}

#[test]
fn parameter_updates_apply_between_ticks_and_come_back_to_be_freed() {
    let (mut control, mut ros) = make_loop(NoThrusters, VehicleState::Holding);
    let mut params = guppy_params();
    params.dt_us = 500;
    let controller = ChassisController::new(&params).expect("valid");
    ros.commands
        .push(ControlCommand::Controller(Box::new(controller)))
        .expect("queue");
    control.step(ms(0));
    assert_eq!(ros.acks.params_applied.load(Ordering::Acquire), 1);
    assert_eq!(control.period_ns(), 500_000);
    match ros.returned.pop() {
        Ok(Returned::Controller(old)) => assert_eq!(old.params().dt_us, 1000, "the old one"),
        other => panic!("expected the replaced controller back, got {other:?}"),
    }
    ros.commands
        .push(ControlCommand::Timeouts {
            cmd_timeout_ns: 1,
            odom_timeout_ns: 1_000_000_000,
        })
        .expect("queue");
    feed_odometry(&mut ros, ms(1), 0.0);
    control.step(ms(2));
    assert!(
        control.step(ms(900)).odom_fresh,
        "the longer odometry timeout is in force"
    );
}

#[test]
fn thrusters_get_zeros_and_disabled_when_not_driving_and_zeros_at_shutdown() {
    let recorder = Recorder::default();
    let (mut control, mut ros) = make_loop(recorder.clone(), VehicleState::Holding);
    control.step(ms(0));
    feed_odometry(&mut ros, ms(1), 0.0);
    control.step(ms(2));
    feed_state(&mut ros, ms(3), VehicleState::Fault);
    control.step(ms(4));
    let last = control.finish();
    assert!(last.stopped && !last.active);
    assert!(last.thrust().iter().all(|&f| f == 0.0));
    let record = recorder.0.lock().expect("record");
    let states: Vec<(bool, VehicleState)> =
        record.updates.iter().map(|(_, e, s)| (*e, *s)).collect();
    assert_eq!(
        states,
        [
            (false, VehicleState::Holding),
            (true, VehicleState::Holding),
            (false, VehicleState::Fault)
        ]
    );
    assert!(record.updates[0].0.iter().all(|&t| t == 0.0));
    assert!(record.updates[1].0.iter().any(|&t| t != 0.0));
    assert!(record.updates[2].0.iter().all(|&t| t == 0.0));
    assert_eq!(record.shutdowns, 1);
    // The ROS side sees the final zeros.
    let seen = *ros.outputs.read();
    assert!(seen.stopped && seen.thrust().iter().all(|&f| f == 0.0));
}

#[test]
fn run_ticks_until_stopped_and_finishes_with_zeros() {
    let (mut control, mut ros) = make_loop(NoThrusters, VehicleState::Holding);
    let stop = ros.stop.clone();
    let handle = std::thread::spawn(move || {
        let mut ticks = 0u64;
        let last = control.run(LoopTiming::default(), |_, _| ticks += 1);
        (last, ticks)
    });
    // Feed until the loop has ticked a few times (no assertion on how fast).
    loop {
        feed_odometry(&mut ros, guppy_node::clock::mono_ns(), 0.0);
        let out = *ros.outputs.read();
        // The grid's ticks, not those the odometry's wake-ups add.
        if out.counters.supervisor.ticks - out.counters.input_ticks >= 20 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    stop.store(true, Ordering::Release);
    let (last, ticks) = handle.join().expect("control thread");
    assert!(ticks >= 20);
    assert!(last.stopped);
    assert!(last.thrust().iter().all(|&f| f == 0.0));
    // `on_tick` sees the grid's ticks; the odometry's wake-ups add ticks between them.
    assert_eq!(
        last.counters.supervisor.ticks,
        ticks + last.counters.input_ticks
    );
    let mut samples = 0;
    while ros.lateness.pop().is_ok() {
        samples += 1;
    }
    assert!(samples > 0, "lateness samples reach the ROS side");
}

/// The board's e-stop, read by the real T200 interface (on the in-memory bus), disables the
/// controller itself: zero thrust on every output, counted, and control resumes on release.
#[test]
fn board_estop_disables_the_controller_until_released() {
    use guppy_can::codec::{EstopPolarity, EstopStatus, encode_estop};
    use guppy_can::{LoopbackBus, T200Config, T200Interface};

    let bus = LoopbackBus::new();
    let config = T200Config {
        heartbeat_timeout: None,
        ..T200Config::default()
    };
    let interface = T200Interface::new(bus.clone(), config, guppy_can::MonoTime::ZERO)
        .expect("interface on the loopback bus");
    let (mut control, mut ros) = make_loop(can_output(interface), VehicleState::Holding);
    let mut t = 0;
    let mut step = |control: &mut guppy_node::control::ControlLoop<_>, ros: &mut _| {
        feed_odometry(ros, ms(t), 0.1);
        let out = *control.step(ms(t));
        t += 1;
        out
    };
    for _ in 0..3 {
        step(&mut control, &mut ros);
    }
    assert!(
        step(&mut control, &mut ros).active,
        "driving before the e-stop"
    );

    bus.inject(encode_estop(EstopStatus::Engaged, EstopPolarity::default()));
    // The interface reads the frame before the supervisor steps: zero in the same tick.
    let stopped = step(&mut control, &mut ros);
    assert!(
        !stopped.active,
        "the e-stop disables the controller at once"
    );
    assert!(
        stopped.thrust_n.iter().all(|&f| f == 0.0),
        "zero on the sim topics too"
    );
    assert!(stopped.counters.supervisor.board_disabled_ticks >= 1);
    assert!(
        stopped
            .output
            .is_some_and(|o| o.can().is_some_and(|c| c.disable_reasons.estop_engaged))
    );

    bus.inject(encode_estop(
        EstopStatus::Released,
        EstopPolarity::default(),
    ));
    step(&mut control, &mut ros);
    assert!(
        step(&mut control, &mut ros).active,
        "control resumes after release"
    );
}

/// A new input wakes the control thread: it ticks at once, between the grid's deadlines (a
/// 250 ms period here, so only the wake-up can explain ticks soon after each notification).
#[test]
fn new_input_is_ticked_between_deadlines() {
    let mut params = guppy_params();
    params.dt_us = 250_000;
    let controller = ChassisController::new(&params).expect("valid");
    let (control_ends, mut ros) = {
        let initial =
            guppy_node::shared::LoopOutputs::initial(8, VehicleState::Holding, 250_000_000);
        let (ros, control) = guppy_node::shared::channels(initial).expect("channels");
        (control, ros)
    };
    let settings = guppy_control::supervisor::SupervisorSettings {
        initial_state: VehicleState::Holding,
        ..Default::default()
    };
    let mut control = ControlLoop::new(controller, control_ends, NoThrusters, settings);
    let stop = ros.stop.clone();
    let wake = ros.wake.clone();
    let handle = std::thread::spawn(move || control.run(LoopTiming::default(), |_, _| {}));
    for round in 1..=3u64 {
        feed_odometry(&mut ros, guppy_node::clock::mono_ns(), 0.0);
        // Wait for the tick (no assertion on how fast: tests never time).
        while ros.outputs.read().counters.input_ticks < round {
            std::thread::yield_now();
        }
        assert!(
            ros.outputs.read().odom_fresh,
            "the tick saw the new odometry"
        );
    }
    stop.store(true, Ordering::Release);
    wake.notify();
    let last = handle.join().expect("control thread");
    assert!(last.counters.input_ticks >= 3);
}

/// The tick that first uses a new cmd_vel or odometry sample, and only that one, asks for its
/// outputs to be published at once and tells the thrusters: one notification per tick however
/// many samples it took in, none for ticks on old inputs or after a `/state` alone.
#[test]
fn each_tick_on_new_input_asks_for_publication_once() {
    let recorder = Recorder::default();
    let (mut control, mut ros) = make_loop(recorder.clone(), VehicleState::Holding);
    let ready = ros.outputs_ready.clone();
    control.step(ms(0));
    assert_eq!(ready.take(), 0, "no input yet");
    feed_odometry(&mut ros, ms(1), 0.1);
    control.step(ms(2));
    assert_eq!(ready.take(), 1, "new odometry");
    control.step(ms(3));
    assert_eq!(ready.take(), 0, "the same odometry again");
    feed_odometry(&mut ros, ms(4), 0.2);
    feed_cmd(&mut ros, ms(4), Vector6::new(0.3, 0.0, 0.0, 0.0, 0.0, 0.0));
    let out = *control.step(ms(5));
    assert_eq!(ready.take(), 1, "two samples, one tick, one publication");
    assert!(out.cmd_fresh && out.odom_fresh, "the tick used both");
    feed_state(&mut ros, ms(6), VehicleState::Nav);
    let out = *control.step(ms(7));
    assert_eq!(ready.take(), 0, "a /state alone waits for the keep-alive");
    assert_eq!(out.counters.new_input_ticks, 2);
    let record = recorder.0.lock().expect("recorder");
    assert_eq!(record.updates.len(), 5);
    assert_eq!(
        record.new_input_updates, 2,
        "the thrusters hear of each new input"
    );
}

/// On the real T200 interface (in-memory bus, 100 Hz rounds, a 1 kHz loop), a new odometry
/// sample 6 ms after a round gets its own round in that tick instead of at the 10 ms slot,
/// and the slot it took is not sent again: 1 s of ticks with odometry every 20 ms still sends
/// 100 rounds (800 frames) at most.
#[test]
fn new_input_sends_its_can_round_early_within_the_rate() {
    use guppy_can::{LoopbackBus, T200Config, T200Interface};

    let bus = LoopbackBus::new();
    let config = T200Config {
        heartbeat_timeout: None,
        board_state_hz: None,
        zero_round_gap: std::time::Duration::ZERO,
        ..T200Config::default()
    };
    let interface = T200Interface::new(bus.clone(), config, guppy_can::MonoTime::from_ns(ms(0)))
        .expect("interface on the loopback bus");
    let (mut control, mut ros) = make_loop(can_output(interface), VehicleState::Holding);
    feed_odometry(&mut ros, ms(0), 0.1);
    control.step(ms(0));
    bus.take_sent();
    for t in 1..6 {
        control.step(ms(t));
    }
    assert!(bus.take_sent().is_empty(), "no round before the 10 ms slot");
    feed_odometry(&mut ros, ms(6), -0.1);
    control.step(ms(6));
    assert_eq!(
        bus.take_sent().len(),
        8,
        "a round in the tick of the new odometry"
    );
    for t in 7..16 {
        control.step(ms(t));
    }
    assert!(bus.take_sent().is_empty(), "the 10 ms slot was taken early");
    for t in 16..1016 {
        if t % 20 == 0 {
            feed_odometry(&mut ros, ms(t), 0.1);
        }
        control.step(ms(t));
    }
    let frames = bus.take_sent().len();
    assert!(frames <= 808, "{frames} frames in 1 s");
}

/// The node's PCA9685 output (on the emulated chip): neutral while the ESCs arm, pulses once
/// armed, neutral in the very tick DISABLED arrives, and neutral after the loop finishes.
#[test]
fn pca9685_output_arms_goes_neutral_on_disabled_and_at_shutdown() {
    use guppy_pwm::{Pca9685Model, Pca9685Output, PwmConfig};

    let chip = Pca9685Model::new();
    let mut config = PwmConfig::default_for(8);
    config.arming_s = 0.1;
    let output = Pca9685Output::start(chip.clone(), config, ms(0)).expect("chip");
    let thrusters = NodeThrusters::<guppy_can::LoopbackBus, _>::Pwm(output);
    let (mut control, mut ros) = make_loop(thrusters, VehicleState::Holding);
    let pulses = |chip: &Pca9685Model| -> Vec<f64> {
        (0..8)
            .map(|c| chip.pulse_us(c, 25e6).expect("channel on"))
            .collect()
    };
    let neutral = |pulses: &[f64]| pulses.iter().all(|p| (p - 1500.0).abs() < 5.0);
    for t in 0..100 {
        feed_odometry(&mut ros, ms(t), 0.3);
        let out = *control.step(ms(t));
        assert!(out.active, "the controller drives while the ESCs arm");
        assert!(neutral(&pulses(&chip)), "tick {t}: neutral while arming");
    }
    feed_odometry(&mut ros, ms(100), 0.3);
    let out = *control.step(ms(100));
    assert!(
        out.output
            .and_then(|o| o.pwm().copied())
            .is_some_and(|p| p.armed)
    );
    assert!(
        !neutral(&pulses(&chip)),
        "pulses once armed: {:?}",
        pulses(&chip)
    );

    feed_state(&mut ros, ms(101), VehicleState::Disabled);
    feed_odometry(&mut ros, ms(101), 0.3);
    assert!(!control.step(ms(101)).active);
    assert!(
        neutral(&pulses(&chip)),
        "neutral in the tick DISABLED arrives"
    );

    feed_state(&mut ros, ms(102), VehicleState::Holding);
    feed_odometry(&mut ros, ms(102), 0.3);
    control.step(ms(102));
    assert!(!neutral(&pulses(&chip)), "driving again");

    // A failing bus: counted per motor, the loop goes on, retried and recovered next tick.
    chip.fail_next(2, libc::EIO);
    feed_odometry(&mut ros, ms(103), -0.3);
    let out = *control.step(ms(103));
    let pwm = out
        .output
        .and_then(|o| o.pwm().copied())
        .expect("PCA9685 status");
    assert!(
        out.active && pwm.write_errors == 2 && pwm.failing != 0,
        "{pwm:?}"
    );
    feed_odometry(&mut ros, ms(104), -0.3);
    let pwm = control
        .step(ms(104))
        .output
        .and_then(|o| o.pwm().copied())
        .expect("status");
    assert_eq!(
        (pwm.write_errors, pwm.failing),
        (2, 0),
        "retried and written"
    );
    let last = control.finish();
    assert!(neutral(&pulses(&chip)), "neutral at shutdown");
    let (confirmed, line) = guppy_node::thrusters::outputs_at_stop(&last);
    assert!(confirmed, "{line}");
}
