//! What passes between the ROS side and the control thread, without locks:
//! - latest-value cells ([`triple_buffer`]) for each input (`/cmd_vel`, odometry, `/state`,
//!   the IMU, pressure and DVL samples together)
//!   and for the loop's outputs: the writer never waits for the reader and vice versa;
//! - bounded wait-free queues ([`rtrb`]) for commands to the control thread (hold-pose
//!   requests, parameter updates) and for what it hands back (parameter sets to free on the
//!   ROS side, wake-up lateness samples for the diagnostics);
//! - atomics for the hold-request acknowledgement and the stop flag.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use guppy_control::MAX_MOTORS;
use guppy_control::controller::{ChassisController, Fault, Odometry};
use guppy_control::sources::{AxisSource, SensorInputs};
use guppy_control::station_keeping::{HoldCommand, Pose};
use nalgebra::Vector6;
use triple_buffer::triple_buffer;

use guppy_control::VehicleState;
use guppy_control::supervisor::SupervisorCounters;

use crate::outputs_ready::OutputsReady;
use crate::wake::Wake;

/// Capacity of the command queue to the control thread.
pub const COMMAND_QUEUE: usize = 16;
/// Capacity of the lateness-sample queue (8 s at 1 kHz; the ROS side drains it at
/// `sim_publish_hz`).
pub const LATENESS_QUEUE: usize = 8192;

pub use guppy_control::supervisor::Stamped;

/// A command to the control thread, applied between ticks.
#[derive(Debug)]
pub enum ControlCommand {
    /// A `/reset_holding_pose` request; `id` is acknowledged in [`Acks::hold`].
    Hold {
        /// Request number (from 1).
        id: u64,
        /// The request.
        command: HoldCommand,
    },
    /// A controller built on the ROS side from new, validated parameters; the control thread
    /// gives it the running controller's state and swaps it in.
    Controller(Box<ChassisController>),
    /// New watchdog timeouts (ns).
    Timeouts {
        /// cmd_vel timeout.
        cmd_timeout_ns: u64,
        /// Odometry timeout.
        odom_timeout_ns: u64,
    },
}

/// What the control thread hands back to be freed on the ROS side (so it never frees).
#[derive(Debug)]
pub enum Returned {
    /// The controller it has replaced.
    Controller(Box<ChassisController>),
}

/// Acknowledgements from the control thread.
#[derive(Debug, Default)]
pub struct Acks {
    /// `(id << 1) | applied` of the last hold request handled (applied = the controller was
    /// driving and took it; otherwise it was dropped because thrust is off).
    pub hold: AtomicU64,
    /// Parameter updates applied.
    pub params_applied: AtomicU64,
}

impl Acks {
    /// The last hold request handled: `(id, applied)`.
    pub fn last_hold(&self) -> (u64, bool) {
        let raw = self.hold.load(Ordering::Acquire);
        (raw >> 1, raw & 1 == 1)
    }
}

/// The thruster output's status (CAN or PCA9685), copied out every tick.
pub use crate::thrusters::OutputStatus;
/// CAN status, copied out of the interface every tick.
pub use guppy_can::CanStatus;

/// Counts kept by the control thread since start: the supervisor's and the loop's own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoopCounters {
    /// The supervisor's: ticks, stale inputs, faults, saturation, board blocks, holds.
    pub supervisor: SupervisorCounters,
    /// Ticks that ended after the next deadline (that deadline was skipped, not made up).
    pub overruns: u64,
    /// Deadlines skipped because of overruns.
    pub skipped_deadlines: u64,
    /// Hold requests replaced by a newer one before a tick took them (acknowledged as not
    /// applied).
    pub holds_superseded: u64,
    /// Ticks run at once on a new input, between the grid's deadlines.
    pub input_ticks: u64,
    /// Ticks that first used a new `/cmd_vel` or odometry sample (grid ticks included): each
    /// asked for its outputs to be published at once and its CAN round to go early.
    pub new_input_ticks: u64,
    /// Lateness samples lost because the queue was full.
    pub lateness_dropped: u64,
}

/// What the control thread publishes after every tick (a `Copy` snapshot).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopOutputs {
    /// Tick number (0 before the first tick).
    pub tick: u64,
    /// When the tick ran (ns, monotonic).
    pub stamp_ns: u64,
    /// Number of motors.
    pub motor_count: usize,
    /// Thrust per motor (N); zeros when not driving.
    pub thrust_n: [f64; MAX_MOTORS],
    /// Throttle per motor in [-1, 1]; zeros when not driving.
    pub throttle: [f64; MAX_MOTORS],
    /// Desired body wrench `[Fx, Fy, Fz, Tx, Ty, Tz]` (N, N m, FLU).
    pub wrench_desired: Vector6<f64>,
    /// Achieved body wrench (what the thrusts produce).
    pub wrench_achieved: Vector6<f64>,
    /// The controller drove the thrusters this tick.
    pub active: bool,
    /// The state in force.
    pub state: VehicleState,
    /// Whether a `/state` message has arrived (else `state` is `initial_state`).
    pub state_received: bool,
    /// Odometry age at the tick (ns), `None` if none arrived.
    pub odom_age_ns: Option<u64>,
    /// cmd_vel age at the tick (ns), `None` if none arrived.
    pub cmd_age_ns: Option<u64>,
    /// Odometry was fresh (younger than odom_timeout).
    pub odom_fresh: bool,
    /// cmd_vel was fresh (younger than cmd_timeout).
    pub cmd_fresh: bool,
    /// The controller's fault, if it refused the inputs.
    pub fault: Option<Fault>,
    /// The hold target (world pose).
    pub hold_target: Pose,
    /// A hold target is in force: the controller drives and at least one axis holds its pose
    /// (what `/control_chassis/hold_target` is published for).
    pub holding: bool,
    /// Motors at a bound this tick.
    pub saturated_motors: usize,
    /// Measured dt of this tick (s).
    pub dt_s: f64,
    /// Control period in force (ns).
    pub period_ns: u64,
    /// Counters since start.
    pub counters: LoopCounters,
    /// The thruster output's status (CAN or PCA9685), when one is in use.
    pub output: Option<OutputStatus>,
    /// Each axis's mode and source `[x, y, z, roll, pitch, yaw]` in the tick.
    pub axes: [AxisSource; 6],
    /// Age at the tick (ns) of the latest IMU, pressure and DVL sample ([`crate::sensors::Sensor`]
    /// order), `None` if none arrived.
    pub sensor_age_ns: [Option<u64>; 3],
    /// The control thread has stopped and zeroed every output.
    pub stopped: bool,
    /// The thruster fault detector's findings ([`crate::faults`] reports them).
    pub faults: FaultOutputs,
}

/// What the control thread's fault monitor holds, copied out every tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultOutputs {
    /// The detector runs (its model could be built from the parameters).
    pub detector_on: bool,
    /// Per motor: found faulty and held at 0 N by the monitor.
    pub detected: [bool; MAX_MOTORS],
    /// The detector's threshold on the CUSUM statistic (nats); 0 while it is off.
    pub threshold: f64,
    /// Detections since the start.
    pub detections: u32,
    /// The latest detection, with its evidence (times on the control thread's monotonic
    /// clock, as [`crate::clock::mono_ns`]).
    pub last: Option<guppy_control::fault::Detection>,
}

impl LoopOutputs {
    /// The state before the first tick: zero thrust.
    pub fn initial(motor_count: usize, state: VehicleState, period_ns: u64) -> Self {
        Self {
            tick: 0,
            stamp_ns: 0,
            motor_count,
            thrust_n: [0.0; MAX_MOTORS],
            throttle: [0.0; MAX_MOTORS],
            wrench_desired: Vector6::zeros(),
            wrench_achieved: Vector6::zeros(),
            active: false,
            state,
            state_received: false,
            odom_age_ns: None,
            cmd_age_ns: None,
            odom_fresh: false,
            cmd_fresh: false,
            fault: None,
            hold_target: Pose::default(),
            holding: false,
            saturated_motors: 0,
            dt_s: 0.0,
            period_ns,
            counters: LoopCounters::default(),
            output: None,
            axes: [AxisSource::default(); 6],
            sensor_age_ns: [None; 3],
            stopped: false,
            faults: FaultOutputs::default(),
        }
    }

    /// Thrusts of the motors that exist (N).
    pub fn thrust(&self) -> &[f64] {
        &self.thrust_n[..self.motor_count]
    }
}

/// The ROS side's ends.
pub struct RosEnds {
    /// Latest `/cmd_vel` (body twist).
    pub cmd: triple_buffer::Input<Stamped<Vector6<f64>>>,
    /// Latest odometry.
    pub odom: triple_buffer::Input<Stamped<Odometry>>,
    /// Latest `/state`.
    pub state: triple_buffer::Input<Stamped<Option<VehicleState>>>,
    /// Latest IMU, pressure and DVL samples ([`crate::sensors::SensorCell`]).
    pub sensors: triple_buffer::Input<SensorInputs>,
    /// Commands to the control thread.
    pub commands: rtrb::Producer<ControlCommand>,
    /// What the control thread hands back.
    pub returned: rtrb::Consumer<Returned>,
    /// The loop's outputs.
    pub outputs: triple_buffer::Output<LoopOutputs>,
    /// Wake-up lateness samples (ns, saturated to u32).
    pub lateness: rtrb::Consumer<u32>,
    /// Acknowledgements.
    pub acks: Arc<Acks>,
    /// Set to stop the control thread.
    pub stop: Arc<AtomicBool>,
    /// Notify after writing `cmd` or `odom`: the control thread ticks at once.
    pub wake: Arc<Wake>,
    /// Readable when a tick has used a new input: publish its outputs now.
    pub outputs_ready: Arc<OutputsReady>,
}

/// The control thread's ends.
pub struct ControlEnds {
    /// Latest `/cmd_vel`.
    pub cmd: triple_buffer::Output<Stamped<Vector6<f64>>>,
    /// Latest odometry.
    pub odom: triple_buffer::Output<Stamped<Odometry>>,
    /// Latest `/state`.
    pub state: triple_buffer::Output<Stamped<Option<VehicleState>>>,
    /// Latest IMU, pressure and DVL samples.
    pub sensors: triple_buffer::Output<SensorInputs>,
    /// Commands.
    pub commands: rtrb::Consumer<ControlCommand>,
    /// Hand-backs.
    pub returned: rtrb::Producer<Returned>,
    /// Outputs.
    pub outputs: triple_buffer::Input<LoopOutputs>,
    /// Lateness samples.
    pub lateness: rtrb::Producer<u32>,
    /// Acknowledgements.
    pub acks: Arc<Acks>,
    /// Stop flag.
    pub stop: Arc<AtomicBool>,
    /// New-input notifications.
    pub wake: Arc<Wake>,
    /// Notified after a tick that used a new input.
    pub outputs_ready: Arc<OutputsReady>,
}

/// Makes the two ends of every cell and queue; fails only if the process has no file
/// descriptor left for the [`OutputsReady`] eventfd.
pub fn channels(initial: LoopOutputs) -> std::io::Result<(RosEnds, ControlEnds)> {
    let (cmd_in, cmd_out) = triple_buffer(&Stamped::default());
    let (odom_in, odom_out) = triple_buffer(&Stamped::default());
    let (state_in, state_out) = triple_buffer(&Stamped::default());
    let (sensors_in, sensors_out) = triple_buffer(&SensorInputs::default());
    let (out_in, out_out) = triple_buffer(&initial);
    let (commands_tx, commands_rx) = rtrb::RingBuffer::new(COMMAND_QUEUE);
    let (returned_tx, returned_rx) = rtrb::RingBuffer::new(COMMAND_QUEUE * 2);
    let (late_tx, late_rx) = rtrb::RingBuffer::new(LATENESS_QUEUE);
    let acks = Arc::new(Acks::default());
    let stop = Arc::new(AtomicBool::new(false));
    let wake = Arc::new(Wake::new());
    let outputs_ready = Arc::new(OutputsReady::new()?);
    Ok((
        RosEnds {
            cmd: cmd_in,
            odom: odom_in,
            state: state_in,
            sensors: sensors_in,
            commands: commands_tx,
            returned: returned_rx,
            outputs: out_out,
            lateness: late_rx,
            acks: acks.clone(),
            stop: stop.clone(),
            wake: wake.clone(),
            outputs_ready: outputs_ready.clone(),
        },
        ControlEnds {
            cmd: cmd_out,
            odom: odom_out,
            state: state_out,
            sensors: sensors_out,
            commands: commands_rx,
            returned: returned_tx,
            outputs: out_in,
            lateness: late_tx,
            acks,
            stop,
            wake,
            outputs_ready,
        },
    ))
}
