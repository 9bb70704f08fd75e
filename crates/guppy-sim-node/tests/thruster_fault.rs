//! A thruster that dies during a hold, through the node's own path: the simulator's closed
//! loop on Guppy loses its front vertical thruster (m4) at 10 s, and every logged tick is fed
//! to the node's `ControlLoop` as its ROS side would feed it (as in `one_tick.rs`). The node
//! must find the same motor in the same tick, drop it at once (the throttles stay the
//! simulator's, tick for tick: no restart, no step beyond the new allocation), report it to the
//! ROS side ([`FaultBoard`]), take it into `disabled_motors` through the parameter gate, and
//! give it back when `disabled_motors` is set without it.

use std::sync::atomic::AtomicU64;
use std::sync::{Arc, Mutex};

use guppy_can::{LoopbackBus, MonoTime, T200Interface};
use guppy_control::VehicleState;
use guppy_control::controller::ChassisController;
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use guppy_msgs::builtin_interfaces::Time;
use guppy_node::config::NodeParams;
use guppy_node::control::ControlLoop;
use guppy_node::faults::{FaultBoard, FaultEvent, write_disabled_motors};
use guppy_node::param_bridge::ParamGate;
use guppy_node::shared::{ControlCommand, LoopOutputs, RosEnds, Stamped, channels};
use guppy_node::thrusters::NodeThrusters;
use guppy_sim::closed_loop::{ClosedLoop, LoopSettings, TickRecord};
use guppy_sim::{SimVehicle, load_builtin};
use nalgebra::{UnitQuaternion, Vector3};
use ros2_client::ParameterValue;

const MOTOR: usize = 4;
const FAULT_S: f64 = 10.0;

fn guppy_params() -> guppy_control::params::ChassisControllerParams {
    guppy_config::Vehicle::Guppy
        .params()
        .expect("config/guppy.yaml loads")
        .params
}

/// The simulator's loop: a hold at the origin, m4 dead from 10 s, to 14 s, every tick logged;
/// with the simulator's own detections (s, motor).
fn simulated_ticks() -> (Vec<TickRecord>, Vec<(f64, usize)>) {
    let config = load_builtin(SimVehicle::Guppy).expect("built-in").config;
    let mut cl = ClosedLoop::new(&guppy_params(), &config).expect("closed loop");
    cl.log_ticks();
    cl.run_until(1.0, |_, _| {}).expect("runs");
    cl.request_hold(HoldCommand {
        kind: HoldType::Global,
        pose: Pose {
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
        },
    });
    cl.run_until(FAULT_S, |_, _| {}).expect("runs");
    cl.sim().set_thrust_fraction(MOTOR, 0.0).expect("motor 4");
    cl.run_until(14.0, |_, _| {}).expect("runs");
    let detections = cl.detections().iter().map(|(t, d)| (*t, d.motor)).collect();
    (cl.tick_log().to_vec(), detections)
}

/// The node's loop on its CAN output over an in-memory bus, and the ROS side's ends.
fn node_loop(
    settings: &LoopSettings,
) -> (
    ControlLoop<NodeThrusters<LoopbackBus, guppy_pwm::Pca9685Model>>,
    RosEnds,
    LoopbackBus,
) {
    let params = guppy_params();
    let bus = LoopbackBus::new();
    let interface = T200Interface::new(bus.clone(), settings.can.clone(), MonoTime::ZERO)
        .expect("interface on the in-memory bus");
    bus.take_sent();
    let controller = ChassisController::new(&params).expect("controller");
    let (ros, ends) = channels(LoopOutputs::initial(
        params.motor_count(),
        VehicleState::Disabled,
        1_000_000,
    ))
    .expect("ends");
    let thrusters = NodeThrusters::Can(interface);
    (
        ControlLoop::new(controller, ends, thrusters, settings.supervisor),
        ros,
        bus,
    )
}

#[test]
fn a_dead_thruster_is_dropped_reported_written_into_disabled_motors_and_given_back() {
    let (ticks, sim_detections) = simulated_ticks();
    let params = guppy_params();
    let settings = LoopSettings::defaults(params.motor_count()).expect("defaults");
    let (mut node, ros, bus) = node_loop(&settings);
    let RosEnds {
        cmd: mut cmd_cell,
        odom: mut odom_cell,
        state: mut state_cell,
        commands,
        mut returned,
        wake,
        ..
    } = ros;

    // The replay: each logged tick's inputs into the node's cells, stepped at the logged time.
    let mut last = guppy_control::tick::TickInputs::default();
    let mut found: Option<(u64, LoopOutputs)> = None;
    let mut commands = commands;
    let mut hold_id = 0;
    for tick in &ticks {
        for frame in &tick.board_frames {
            bus.inject(*frame);
        }
        let inputs = &tick.inputs;
        let new_message = inputs.cmd.received_ns != last.cmd.received_ns
            || inputs.odometry.received_ns != last.odometry.received_ns;
        last = *inputs;
        cmd_cell.write(inputs.cmd);
        odom_cell.write(inputs.odometry);
        state_cell.write(Stamped::new(inputs.state, tick.now_ns.max(1)));
        if let Some(command) = inputs.hold_request {
            hold_id += 1;
            assert!(
                commands
                    .push(ControlCommand::Hold {
                        id: hold_id,
                        command,
                    })
                    .is_ok()
            );
        }
        if new_message {
            wake.notify();
        }
        let out = *node.step(tick.now_ns);
        assert_eq!(
            bus.take_sent(),
            tick.sent_frames,
            "frames at {} ns",
            tick.now_ns
        );
        assert_eq!(
            &out.throttle[..params.motor_count()],
            &tick.throttles[..],
            "throttles at {} ns",
            tick.now_ns
        );
        if found.is_none() && out.faults.detections > 0 {
            found = Some((tick.now_ns, out));
        } else if found.is_some() && out.active {
            assert_eq!(
                out.thrust_n[MOTOR], 0.0,
                "m4 held at 0 N at {} ns",
                tick.now_ns
            );
        }
    }
    let (found_ns, at_detection) = found.expect("the node found a fault");
    let detection = at_detection.faults.last.expect("with its evidence");
    eprintln!(
        "node: m{} at {:.3} s (fault at {FAULT_S} s), CUSUM {:.2}, loss {:.2}; simulator: {sim_detections:?}",
        detection.motor,
        found_ns as f64 * 1e-9,
        detection.statistic,
        detection.loss_fraction
    );
    assert_eq!(detection.motor, MOTOR);
    assert_eq!(sim_detections.len(), 1, "{sim_detections:?}");
    assert_eq!(sim_detections[0].1, MOTOR);
    assert!(
        (sim_detections[0].0 - found_ns as f64 * 1e-9).abs() < 1e-6,
        "the same tick"
    );
    let delay_s = found_ns as f64 * 1e-9 - FAULT_S;
    assert!(
        delay_s > 0.0 && delay_s <= 2.0,
        "found {delay_s:.3} s after"
    );
    assert!(detection.statistic >= at_detection.faults.threshold);
    assert!(node.controller().disabled()[MOTOR]);
    assert!(node.controller().params().disabled_motors.is_empty());

    // The ROS side: reported once, with the capability left.
    let mut board = FaultBoard::default();
    let now = Time::from_nanos(1_800_000_000_000_000_000);
    let out = *node.last_outputs();
    assert_eq!(
        board.observe(&out.faults, out.stamp_ns, now),
        vec![FaultEvent::Detected(MOTOR)]
    );
    board.update_capability(&params);
    let fz_left = board.capability().expect("one held")[2]
        .positive
        .expect("Fz");
    let status = board.status("/control_chassis");
    assert!(status.message.contains("m4"), "{}", status.message);
    assert!(board.observe(&out.faults, out.stamp_ns, now).is_empty());

    // Into `disabled_motors` as the node's parameter, through the gate `ros2 param set` uses.
    let commands = Arc::new(Mutex::new(commands));
    let mut gate = ParamGate::new(
        params.clone(),
        NodeParams::default(),
        commands,
        Arc::new(AtomicU64::new(50f64.to_bits())),
    );
    let mut t = ticks.last().expect("ticks").now_ns;
    let mut step = |node: &mut ControlLoop<_>| {
        t += 1_000_000;
        let out = *node.step(t);
        while returned.pop().is_ok() {}
        out
    };
    let in_force = gate.controller().clone();
    let written = write_disabled_motors(&in_force, &board.held(), |name, value| {
        gate.apply(name, &value)
    })
    .expect("accepted");
    assert_eq!(written, Some(vec![MOTOR]));
    let out = step(&mut node);
    assert_eq!(node.controller().params().disabled_motors, vec![MOTOR]);
    assert!(node.controller().disabled()[MOTOR]);
    assert!(out.faults.detected[MOTOR], "still the monitor's");
    assert!(out.active);
    assert_eq!(out.thrust_n[MOTOR], 0.0);
    assert!(board.observe(&out.faults, out.stamp_ns, now).is_empty());

    // `ros2 param set disabled_motors []` gives it back.
    gate.apply("disabled_motors", &ParameterValue::IntegerArray(vec![]))
        .expect("accepted");
    let out = step(&mut node);
    assert!(!node.controller().disabled()[MOTOR]);
    assert!(!out.faults.detected[MOTOR]);
    assert!(out.active);
    assert_ne!(out.thrust_n[MOTOR], 0.0, "m4 driven again");
    assert_eq!(
        board.observe(&out.faults, out.stamp_ns, now),
        vec![FaultEvent::Restored(MOTOR)]
    );
    board.update_capability(&params);
    assert!(board.capability().is_none());

    // And any other runtime change of the list works too.
    gate.apply("disabled_motors", &ParameterValue::IntegerArray(vec![2]))
        .expect("accepted");
    let out = step(&mut node);
    assert!(node.controller().disabled()[2]);
    assert_eq!(out.thrust_n[2], 0.0);
    assert!(out.faults.detected.iter().all(|&d| !d));
    let all_fz = guppy_node::faults::capability(&params, &[false; 8])[2]
        .positive
        .expect("Fz");
    assert!(fz_left < all_fz, "{fz_left} < {all_fz}");
}

/// With `fault_model_file` naming the simulated vehicle's own file, the detector runs on that
/// model (the node builds it with the same function) and still names m4, with no alarm before.
#[test]
fn the_detector_on_the_model_file_finds_the_same_motor() {
    let params = guppy_params();
    let node_params = NodeParams {
        fault_model_file: concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/sim/guppy.yaml")
            .to_owned(),
        ..NodeParams::default()
    };
    let detector = guppy_node::faults::detector_for(&params, &node_params)
        .expect("reads")
        .expect("a detector on the file's model");
    let config = load_builtin(SimVehicle::Guppy).expect("built-in").config;
    let mut cl = ClosedLoop::new(&params, &config).expect("closed loop");
    cl.vehicle().set_fault_detector(Some(detector));
    let model = *cl.vehicle().faults().detector().expect("on").model();
    assert_eq!(
        model.linear_damping[2], 67.99,
        "the file's model, not the params file's"
    );
    cl.run_until(1.0, |_, _| {}).expect("runs");
    cl.request_hold(HoldCommand {
        kind: HoldType::Global,
        pose: Pose {
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
        },
    });
    cl.run_until(FAULT_S, |_, _| {}).expect("runs");
    assert!(cl.detections().is_empty(), "{:?}", cl.detections());
    cl.sim().set_thrust_fraction(MOTOR, 0.0).expect("motor 4");
    cl.run_until(14.0, |_, _| {}).expect("runs");
    let found: Vec<(f64, usize)> = cl.detections().iter().map(|(t, d)| (*t, d.motor)).collect();
    eprintln!("on the file's model: {found:?}");
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].1, MOTOR);
    assert!(found[0].0 - FAULT_S <= 2.0, "{found:?}");
}
