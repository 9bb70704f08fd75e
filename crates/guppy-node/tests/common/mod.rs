//! Shared helpers of the guppy-node integration tests.
#![allow(dead_code)]

use guppy_control::VehicleState;
use guppy_control::controller::{ChassisController, Odometry};
use guppy_control::params::ChassisControllerParams;
use guppy_control::supervisor::{BoardStatus, SupervisorSettings};
use guppy_control::tick::{OutputCommand, ThrusterOutput};
use guppy_node::control::{ControlLoop, NodeOutput};
use guppy_node::shared::{LoopOutputs, OutputStatus, RosEnds, Stamped, channels};
use guppy_node::thrusters::NodeThrusters;
use nalgebra::{Quaternion, Vector3, Vector6};
use std::sync::{Arc, Mutex};

/// The shipped Guppy parameters.
pub fn guppy_params() -> ChassisControllerParams {
    guppy_config::Vehicle::Guppy
        .params()
        .expect("config/guppy.yaml loads")
        .params
}

/// What a [`Recorder`] saw.
#[derive(Debug, Default)]
pub struct Record {
    /// (throttles, enabled, state) per update.
    pub updates: Vec<(Vec<f64>, bool, VehicleState)>,
    /// Updates that were told the tick first used a new input.
    pub new_input_updates: usize,
    /// Shutdown calls.
    pub shutdowns: usize,
}

/// A thruster output that records what it is given (allocates: not for the no-alloc test).
#[derive(Clone, Default)]
pub struct Recorder(pub Arc<Mutex<Record>>);

impl ThrusterOutput for Recorder {
    type Status = Option<OutputStatus>;

    fn board_status(&mut self, _now_ns: u64) -> BoardStatus {
        BoardStatus::default()
    }

    fn update(&mut self, _now_ns: u64, command: &OutputCommand<'_>) -> Option<OutputStatus> {
        let mut record = self.0.lock().expect("recorder");
        record
            .updates
            .push((command.throttles.to_vec(), command.enabled, command.state));
        record.new_input_updates += usize::from(command.new_input);
        None
    }

    fn shutdown(&mut self) -> Option<OutputStatus> {
        self.0.lock().expect("recorder").shutdowns += 1;
        None
    }
}

/// The node's CAN output on an in-memory bus.
pub fn can_output(
    interface: guppy_can::T200Interface<guppy_can::LoopbackBus>,
) -> NodeThrusters<guppy_can::LoopbackBus, guppy_pwm::Pca9685Model> {
    NodeThrusters::Can(interface)
}

/// A loop on Guppy's parameters with 0.5 s / 0.25 s timeouts and the given initial state.
pub fn make_loop<T: NodeOutput>(thrusters: T, initial: VehicleState) -> (ControlLoop<T>, RosEnds) {
    let params = guppy_params();
    let controller = ChassisController::new(&params).expect("controller");
    let (ros, control) = channels(LoopOutputs::initial(8, initial, 1_000_000)).expect("channels");
    (
        ControlLoop::new(
            controller,
            control,
            thrusters,
            SupervisorSettings {
                initial_state: initial,
                ..SupervisorSettings::default()
            },
        ),
        ros,
    )
}

/// Odometry at rest 1 m deep, slightly moving so the controller has work to do.
pub fn odometry(surge: f64) -> Odometry {
    Odometry {
        position: Vector3::new(0.0, 0.0, -1.0),
        orientation: Quaternion::identity(),
        twist: Vector6::new(surge, 0.0, 0.0, 0.0, 0.0, 0.0),
    }
}

/// Writes odometry received at `now_ns` and notifies the control thread, as the ROS side does.
pub fn feed_odometry(ros: &mut RosEnds, now_ns: u64, surge: f64) {
    ros.odom.write(Stamped {
        value: odometry(surge),
        received_ns: now_ns,
    });
    ros.wake.notify();
}

/// Writes a state received at `now_ns`.
pub fn feed_state(ros: &mut RosEnds, now_ns: u64, state: VehicleState) {
    ros.state.write(Stamped {
        value: Some(state),
        received_ns: now_ns,
    });
}

/// Writes a command received at `now_ns` and notifies the control thread, as the ROS side does.
pub fn feed_cmd(ros: &mut RosEnds, now_ns: u64, cmd: Vector6<f64>) {
    ros.cmd.write(Stamped {
        value: cmd,
        received_ns: now_ns,
    });
    ros.wake.notify();
}

/// Milliseconds to ns, starting well after 0 (0 means "never received").
pub fn ms(t: u64) -> u64 {
    1_000_000_000 + t * 1_000_000
}
