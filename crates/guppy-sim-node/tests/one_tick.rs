//! The node's control loop and the simulator's closed loop run one tick: fed the same inputs
//! at the same times (odometry, cmd_vel, `/state`, a hold request, the board's frames), they
//! send the same CAN frames in the same ticks and decide the same throttles.
//!
//! The simulator's loop is run on Guppy through a script that touches every path of the tick
//! (driving, a surge command, a hold request, DISABLED and back, the board's e-stop, an
//! odometry outage past the watchdog) with its ticks logged; each logged tick is then fed to
//! the node's `ControlLoop` as its ROS side would feed it (each message that arrived written to
//! its cell and the control thread woken; the board's frames injected into its own in-memory
//! bus) and stepped at the logged time.

use guppy_can::{LoopbackBus, MonoTime, T200Interface};
use guppy_control::VehicleState;
use guppy_control::controller::ChassisController;
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use guppy_node::control::ControlLoop;
use guppy_node::shared::{ControlCommand, LoopOutputs, Stamped, channels};
use guppy_node::thrusters::NodeThrusters;
use guppy_sim::closed_loop::{ClosedLoop, LoopSettings, TickRecord};
use guppy_sim::{SimVehicle, load_builtin};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

fn guppy_params() -> guppy_control::params::ChassisControllerParams {
    guppy_config::Vehicle::Guppy
        .params()
        .expect("config/guppy.yaml loads")
        .params
}

/// The simulator's loop through the script, every tick logged.
fn simulated_ticks() -> Vec<TickRecord> {
    let config = load_builtin(SimVehicle::Guppy).expect("built-in").config;
    let mut cl = ClosedLoop::new(&guppy_params(), &config).expect("closed loop");
    cl.log_ticks();
    let run = |cl: &mut ClosedLoop, until_s: f64| cl.run_until(until_s, |_, _| {}).expect("runs");
    run(&mut cl, 2.0);
    cl.command = Vector6::new(0.3, 0.0, 0.0, 0.0, 0.0, 0.0);
    run(&mut cl, 3.0);
    cl.command = Vector6::zeros();
    cl.request_hold(HoldCommand {
        kind: HoldType::Global,
        pose: Pose {
            position: Vector3::new(0.5, 0.0, -1.0),
            orientation: UnitQuaternion::identity(),
        },
    });
    run(&mut cl, 4.0);
    cl.publish_state(VehicleState::Disabled);
    run(&mut cl, 4.5);
    cl.publish_state(VehicleState::Holding);
    run(&mut cl, 5.0);
    cl.board().set_estop(true);
    run(&mut cl, 5.5);
    cl.board().set_estop(false);
    run(&mut cl, 6.0);
    cl.set_odometry_outage(true);
    run(&mut cl, 6.6);
    cl.set_odometry_outage(false);
    run(&mut cl, 7.5);
    cl.tick_log().to_vec()
}

#[test]
fn node_and_simulator_send_the_same_frames_at_the_same_ticks() {
    let ticks = simulated_ticks();
    let params = guppy_params();
    let settings = LoopSettings::defaults(params.motor_count()).expect("defaults");
    let bus = LoopbackBus::new();
    let interface = T200Interface::new(bus.clone(), settings.can.clone(), MonoTime::ZERO)
        .expect("interface on the in-memory bus");
    bus.take_sent(); // the start-up zero rounds (the simulator's board took its own)
    let motors = params.motor_count();
    let controller = ChassisController::new(&params).expect("controller");
    let (mut ros, ends) = channels(LoopOutputs::initial(
        motors,
        VehicleState::Disabled,
        1_000_000,
    ))
    .expect("ends");
    let thrusters = NodeThrusters::<_, guppy_pwm::Pca9685Model>::Can(interface);
    let mut node = ControlLoop::new(controller, ends, thrusters, settings.supervisor);

    let mut hold_id = 0;
    let mut last = guppy_control::tick::TickInputs::default();
    let (mut frames, mut off_grid_rounds) = (0, 0);
    for tick in &ticks {
        for frame in &tick.board_frames {
            bus.inject(*frame);
        }
        // As the node's ROS side does: a message that arrived is written to its cell and wakes
        // the control thread (the simulator decides "new input" on its own; not read here).
        let inputs = &tick.inputs;
        let new_message = inputs.cmd.received_ns != last.cmd.received_ns
            || inputs.odometry.received_ns != last.odometry.received_ns;
        last = *inputs;
        ros.cmd.write(inputs.cmd);
        ros.odom.write(inputs.odometry);
        ros.state
            .write(Stamped::new(inputs.state, tick.now_ns.max(1)));
        if let Some(command) = inputs.hold_request {
            hold_id += 1;
            assert!(
                ros.commands
                    .push(ControlCommand::Hold {
                        id: hold_id,
                        command,
                    })
                    .is_ok()
            );
        }
        if new_message {
            ros.wake.notify();
        }
        let out = *node.step(tick.now_ns);
        let sent = bus.take_sent();
        assert_eq!(sent, tick.sent_frames, "frames at {} ns", tick.now_ns);
        assert_eq!(
            &out.throttle[..motors],
            &tick.throttles[..],
            "throttles at {} ns",
            tick.now_ns
        );
        frames += sent.len();
        if !sent.is_empty() && tick.now_ns % 10_000_000 != 0 {
            off_grid_rounds += 1;
        }
    }
    eprintln!(
        "{} ticks, {frames} frames compared, {off_grid_rounds} early rounds",
        ticks.len()
    );
    assert_eq!(hold_id, 1, "the hold request was replayed");
    // The script must have exercised the paths it claims: rounds went out, some of them early
    // on new input (off the 10 ms grid), and the e-stop and DISABLED zeroed the output.
    assert!(frames > 5000, "{frames} frames compared");
    assert!(off_grid_rounds > 10, "{off_grid_rounds} early rounds");
    let zeroed = ticks
        .iter()
        .filter(|t| t.throttles.iter().all(|&x| x == 0.0))
        .count();
    assert!(zeroed > 500, "{zeroed} zero ticks");
}
