//! The control thread: every `dt_us` it reads the latest inputs, applies the watchdogs and the
//! vehicle state, ticks the controller with the measured dt, drives the thrusters (CAN) and
//! publishes its outputs. It never allocates, locks, logs or waits on the network: inputs and
//! outputs pass through the lock-free cells and queues of [`crate::shared`].
//!
//! Outputs follow inputs: a new `/cmd_vel` or odometry sample wakes the thread
//! ([`crate::wake`]) for a tick of its own, and that tick's outputs are handed to the ROS
//! side's publisher at once ([`crate::outputs_ready`]) and its CAN round expedited (early, by
//! at most one slot of the `can_tx_hz` grid, never closer than half a period to the last).
//!
//! Timing: absolute deadlines on `CLOCK_MONOTONIC` ([`crate::clock`]). A tick that ends after
//! the next deadline is an overrun; the missed deadlines are skipped (the grid stays, nothing is
//! made up in a burst), so overruns never accumulate.
//!
//! The tick itself (the board's status, the supervisor's step, the thruster output's update)
//! is guppy-control's [`VehicleTick`], the same one the simulator's closed loop runs; this
//! module is the adapter around it: it takes the ROS side's commands (parameter swaps, hold
//! requests, timeouts), reads the latest inputs from the cells, steps the tick, and writes
//! the outputs (the sim topics get the zeros from [`LoopOutputs`], CAN through the
//! [`ThrusterOutput`]).

use std::sync::atomic::Ordering;

use guppy_control::MAX_MOTORS;
use guppy_control::controller::ChassisController;
use guppy_control::sources::{SensorInputs, SensorSettings};
use guppy_control::station_keeping::HoldCommand;
use guppy_control::supervisor::{BoardStatus, SupervisorSettings};
use guppy_control::tick::{OutputCommand, ThrusterOutput, TickInputs, VehicleTick};
use nalgebra::Vector6;

use crate::clock::{mono_ns, sleep_until_ns, wait_until_ns};
use crate::shared::{
    ControlCommand, ControlEnds, FaultOutputs, LoopCounters, LoopOutputs, OutputStatus, Returned,
};
use crate::wake::Woken;

/// Most commands taken from the queue per tick (the rest wait for the next tick).
const COMMANDS_PER_TICK: usize = 4;
/// Closest two ticks come when inputs arrive faster (ns): a flood of messages costs at most
/// 10 000 ticks a second.
pub const MIN_TICK_GAP_NS: u64 = 100_000;

/// Where the throttles go besides the ROS topics: the T200 board over CAN, ESCs on a
/// PCA9685 ([`crate::thrusters::NodeThrusters`]), or nowhere ([`NoThrusters`]). The node's
/// outputs report the output's status, if any.
pub trait NodeOutput: ThrusterOutput<Status = Option<OutputStatus>> + Send {}

impl<T: ThrusterOutput<Status = Option<OutputStatus>> + Send + ?Sized> NodeOutput for T {}

/// No thrusters besides the topics.
#[derive(Debug, Default)]
pub struct NoThrusters;

impl ThrusterOutput for NoThrusters {
    type Status = Option<OutputStatus>;

    fn board_status(&mut self, _: u64) -> BoardStatus {
        BoardStatus::default()
    }

    fn update(&mut self, _: u64, _: &OutputCommand<'_>) -> Option<OutputStatus> {
        None
    }

    fn shutdown(&mut self) -> Option<OutputStatus> {
        None
    }
}

/// Timing options of the loop.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoopTiming {
    /// Busy-wait this long before each deadline (ns; 0 = sleep only).
    pub spin_ns: u64,
}

/// The control loop: the vehicle's tick (supervisor, controller, thrusters) between the
/// ROS side's cells and queues.
pub struct ControlLoop<T: NodeOutput> {
    tick: VehicleTick<T>,
    ends: ControlEnds,
    counters: LoopCounters,
    pending_hold: Option<(u64, HoldCommand)>,
    last: LoopOutputs,
    /// The [`crate::wake::Wake`] sequence the last tick read: a tick that finds it moved is
    /// the first to use a new input.
    used_sequence: u32,
    /// The latest thruster fault detection.
    last_fault: Option<guppy_control::fault::Detection>,
}

impl<T: NodeOutput> ControlLoop<T> {
    /// A loop around `controller` (built and validated by the caller) with the watchdogs and
    /// initial state of `settings`.
    pub fn new(
        controller: ChassisController,
        ends: ControlEnds,
        thrusters: T,
        settings: SupervisorSettings,
    ) -> Self {
        let tick = VehicleTick::new(controller, settings, thrusters);
        let last = LoopOutputs::initial(
            tick.supervisor().controller().motor_count(),
            settings.initial_state,
            tick.supervisor().period_ns(),
        );
        Self {
            tick,
            ends,
            counters: LoopCounters::default(),
            pending_hold: None,
            last,
            used_sequence: 0,
            last_fault: None,
        }
    }

    /// The control period in force (ns), from the controller's `dt_us`.
    pub fn period_ns(&self) -> u64 {
        self.tick.supervisor().period_ns()
    }

    /// The sensors' timeouts and conversions (from the node's parameters), from the next tick
    /// on.
    pub fn set_sensor_settings(&mut self, settings: SensorSettings) {
        self.tick.supervisor_mut().set_sensor_settings(settings);
    }

    /// The controller.
    pub fn controller(&self) -> &ChassisController {
        self.tick.supervisor().controller()
    }

    /// Replaces the thruster fault detector (`None`: detection off); by default the tick
    /// builds one on the params file's figures. Before the loop runs: building one allocates.
    pub fn set_fault_detector(&mut self, detector: Option<guppy_control::fault::FaultDetector>) {
        self.tick.set_fault_detector(detector);
    }

    /// The outputs of the last tick.
    pub fn last_outputs(&self) -> &LoopOutputs {
        &self.last
    }

    fn apply_commands(&mut self) {
        for _ in 0..COMMANDS_PER_TICK {
            let Ok(command) = self.ends.commands.pop() else {
                return;
            };
            match command {
                ControlCommand::Hold { id, command } => {
                    // A second request in the same tick replaces the first; acknowledge it.
                    if let Some((old, _)) = self.pending_hold.replace((id, command)) {
                        self.ack_hold(old, false);
                    }
                }
                ControlCommand::Controller(mut next) => {
                    // Built (and so allocated) on the ROS side; here it only takes over the
                    // running state and is swapped in.
                    self.tick.supervisor_mut().swap_controller(&mut next);
                    self.ends
                        .acks
                        .params_applied
                        .fetch_add(1, Ordering::Release);
                    // The old controller is freed on the ROS side; if its queue is full the
                    // box is dropped here.
                    let _ = self.ends.returned.push(Returned::Controller(next));
                }
                ControlCommand::Timeouts {
                    cmd_timeout_ns,
                    odom_timeout_ns,
                } => self
                    .tick
                    .supervisor_mut()
                    .set_timeouts(cmd_timeout_ns, odom_timeout_ns),
            }
        }
    }

    /// Acknowledges hold request `id`; the supervisor counts applied and dropped requests.
    fn ack_hold(&mut self, id: u64, applied: bool) {
        if !applied {
            self.counters.holds_superseded += 1;
        }
        self.ends
            .acks
            .hold
            .store((id << 1) | u64::from(applied), Ordering::Release);
    }

    /// One tick at monotonic time `now_ns`: commands, inputs, the supervisor's step,
    /// thrusters, outputs. Does not allocate, parameter updates included
    /// ([`ControlCommand::Controller`]). A tick that first uses a new `/cmd_vel` or odometry
    /// sample (the ROS side wrote it and notified [`ControlEnds::wake`]) expedites its CAN
    /// round and notifies [`ControlEnds::outputs_ready`], so its outputs go out at once.
    pub fn step(&mut self, now_ns: u64) -> &LoopOutputs {
        self.apply_commands();
        // Read before the cells (the writer bumps it after writing them): a sample that came
        // after this read is ticked again by the next wake-up.
        let sequence = self.ends.wake.sequence();
        let new_input = sequence != self.used_sequence;
        self.used_sequence = sequence;
        let state_msg = *self.ends.state.read();
        let inputs = TickInputs {
            cmd: *self.ends.cmd.read(),
            odometry: *self.ends.odom.read(),
            state: state_msg.value,
            hold_request: self.pending_hold.map(|(_, command)| command),
            new_input,
            sensors: *self.ends.sensors.read(),
        };
        let outcome = self.tick.step(now_ns, &inputs);
        let d = outcome.decision;
        if let (Some((id, _)), Some(applied)) = (self.pending_hold.take(), d.hold_applied) {
            self.ack_hold(id, applied);
        }
        self.counters.supervisor = *self.tick.supervisor().counters();
        self.counters.new_input_ticks += u64::from(new_input);
        self.last_fault = outcome.fault.or(self.last_fault);
        let monitor = self.tick.faults();
        let faults = FaultOutputs {
            detector_on: monitor.detector().is_some(),
            threshold: monitor.detector().map_or(0.0, |d| d.settings().threshold),
            detected: *monitor.detected(),
            detections: monitor.detection_count(),
            last: self.last_fault,
        };
        self.last = LoopOutputs {
            tick: self.counters.supervisor.ticks,
            stamp_ns: now_ns,
            motor_count: d.motor_count,
            thrust_n: d.thrust_n,
            throttle: d.throttle,
            wrench_desired: d.controller.wrench,
            wrench_achieved: d.controller.allocation.achieved,
            active: d.active(),
            state: d.state,
            state_received: state_msg.value.is_some(),
            odom_age_ns: d.odom_age_ns,
            cmd_age_ns: d.cmd_age_ns,
            odom_fresh: d.odom_fresh,
            cmd_fresh: d.cmd_fresh,
            fault: d.controller.fault,
            hold_target: d.controller.hold_target,
            holding: d.controller.hold_target_in_force().is_some(),
            saturated_motors: d.controller.allocation.saturated().count(),
            dt_s: d.dt_s,
            period_ns: self.period_ns(),
            counters: self.counters,
            output: outcome.status,
            axes: d.axes,
            sensor_age_ns: sensor_ages(&inputs.sensors, now_ns),
            stopped: false,
            faults,
        };
        self.ends.outputs.write(self.last);
        if new_input {
            self.ends.outputs_ready.notify();
        }
        &self.last
    }

    /// Zeroes every output, stops the thrusters (CAN zeros, PWM neutral) and publishes the
    /// final outputs.
    pub fn finish(&mut self) -> LoopOutputs {
        let output = self.tick.shutdown();
        let mut last = self.last;
        last.thrust_n = [0.0; MAX_MOTORS];
        last.throttle = [0.0; MAX_MOTORS];
        last.wrench_desired = Vector6::zeros();
        last.wrench_achieved = Vector6::zeros();
        last.active = false;
        last.holding = false;
        last.stopped = true;
        last.output = output.or(last.output);
        last.counters = self.counters;
        self.last = last;
        self.ends.outputs.write(last);
        last
    }

    /// Runs ticks on the absolute-deadline grid until the stop flag is set, then
    /// [`Self::finish`]es; a new input ([`ControlEnds::wake`]) is ticked at once in between,
    /// at most one tick per [`MIN_TICK_GAP_NS`], the grid unchanged. `on_tick` is called after
    /// each grid tick with the wake-up lateness and the tick's own duration (ns); it must not
    /// allocate either.
    pub fn run(&mut self, timing: LoopTiming, mut on_tick: impl FnMut(u64, u64)) -> LoopOutputs {
        let mut deadline = mono_ns() + self.period_ns();
        let mut last_tick = 0;
        // The wait is against the sequence the last tick used (0 at first, so anything
        // notified since the channel was made counts): an input a grid tick already took
        // does not wake a second tick.
        while !self.ends.stop.load(Ordering::Acquire) {
            if self.wait(deadline, timing, self.used_sequence) == Woken::Input {
                sleep_until_ns(last_tick + MIN_TICK_GAP_NS);
                last_tick = mono_ns();
                self.counters.input_ticks += 1;
                self.step(last_tick);
                continue;
            }
            let woke = mono_ns();
            let lateness = woke.saturating_sub(deadline);
            self.step(woke);
            last_tick = woke;
            let cost = mono_ns().saturating_sub(woke);
            if self
                .ends
                .lateness
                .push(u32::try_from(lateness).unwrap_or(u32::MAX))
                .is_err()
            {
                self.counters.lateness_dropped += 1;
            }
            on_tick(lateness, cost);
            deadline = self.next_deadline(deadline);
        }
        self.finish()
    }

    /// Sleeps until a new input or the deadline (busy-waiting its last `spin_ns`).
    fn wait(&self, deadline: u64, timing: LoopTiming, seen: u32) -> Woken {
        let woken = self
            .ends
            .wake
            .wait_until(seen, deadline.saturating_sub(timing.spin_ns));
        if woken == Woken::Deadline && timing.spin_ns > 0 {
            wait_until_ns(deadline, timing.spin_ns);
        }
        woken
    }

    /// The grid's next deadline after `deadline`; an overrun skips the deadlines already missed.
    fn next_deadline(&mut self, deadline: u64) -> u64 {
        let period = self.period_ns();
        let next = deadline + period;
        let done = mono_ns();
        if done <= next {
            return next;
        }
        self.counters.overruns += 1;
        let behind = (done - next) / period + 1;
        self.counters.skipped_deadlines += behind;
        next + behind * period
    }
}

/// The age (ns) of each sensor's latest sample at `now_ns`, in IMU, pressure, DVL order.
fn sensor_ages(sensors: &SensorInputs, now_ns: u64) -> [Option<u64>; 3] {
    [
        sensors.imu.age_ns(now_ns),
        sensors.pressure_pa.age_ns(now_ns),
        sensors.dvl_velocity.age_ns(now_ns),
    ]
}
