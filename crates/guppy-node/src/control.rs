//! The control thread: every `dt_us` it reads the latest inputs, applies the watchdogs and the
//! vehicle state, ticks the controller with the measured dt, drives the thrusters (CAN) and
//! publishes its outputs. It never allocates, locks, logs or waits on the network: inputs and
//! outputs pass through the lock-free cells and queues of [`crate::shared`].
//!
//! Timing: absolute deadlines on `CLOCK_MONOTONIC` ([`crate::clock`]). A tick that ends after
//! the next deadline is an overrun; the missed deadlines are skipped (the grid stays, nothing is
//! made up in a burst), so overruns never accumulate.
//!
//! Thrust is zero (on every output: the sim topics get the zeros from [`LoopOutputs`], CAN
//! through [`ThrusterOutput`]) when the state is STARTUP, DISABLED or FAULT, when the odometry
//! is older than `odom_timeout` or missing, or when the controller refuses its inputs. A
//! cmd_vel older than `cmd_timeout` counts as a zero command (the vehicle holds). When thrust
//! comes back on, the controller starts afresh: the hold target is taken at the current pose.

use std::sync::atomic::Ordering;
use std::time::Instant;

use guppy_can::{BoardState, CanBus, T200Interface};
use guppy_control::MAX_MOTORS;
use guppy_control::controller::{ChassisController, Inputs};
use nalgebra::Vector6;

use crate::clock::{mono_ns, wait_until_ns};
use crate::shared::{CanStatus, ControlCommand, ControlEnds, LoopCounters, LoopOutputs, Returned};
use crate::vehicle_state::VehicleState;

/// Most commands taken from the queue per tick (the rest wait for the next tick).
const COMMANDS_PER_TICK: usize = 4;

/// Where the throttles go besides the ROS topics: the T200 board over CAN, or nowhere.
pub trait ThrusterOutput: Send {
    /// One call per tick: `throttles` (zeros when not driving) and whether output is enabled.
    /// Must not block or allocate. Returns the CAN status, if any.
    fn update(
        &mut self,
        now: Instant,
        throttles: &[f64],
        enabled: bool,
        state: VehicleState,
    ) -> Option<CanStatus>;

    /// Sends zeros and stops (at shutdown; may block briefly).
    fn shutdown(&mut self) -> Option<CanStatus>;
}

/// No thrusters besides the topics (`--no-can`).
#[derive(Debug, Default)]
pub struct NoThrusters;

impl ThrusterOutput for NoThrusters {
    fn update(&mut self, _: Instant, _: &[f64], _: bool, _: VehicleState) -> Option<CanStatus> {
        None
    }

    fn shutdown(&mut self) -> Option<CanStatus> {
        None
    }
}

impl<T: ThrusterOutput + ?Sized> ThrusterOutput for Box<T> {
    fn update(
        &mut self,
        now: Instant,
        throttles: &[f64],
        enabled: bool,
        state: VehicleState,
    ) -> Option<CanStatus> {
        (**self).update(now, throttles, enabled, state)
    }

    fn shutdown(&mut self) -> Option<CanStatus> {
        (**self).shutdown()
    }
}

impl From<VehicleState> for BoardState {
    fn from(state: VehicleState) -> BoardState {
        match state {
            VehicleState::Startup => BoardState::Startup,
            VehicleState::Holding => BoardState::Holding,
            VehicleState::Nav => BoardState::Nav,
            VehicleState::Task => BoardState::Task,
            VehicleState::Teleop => BoardState::Teleop,
            VehicleState::Disabled => BoardState::Disabled,
            VehicleState::Fault => BoardState::Fault,
        }
    }
}

impl<B: CanBus + Send> ThrusterOutput for T200Interface<B> {
    fn update(
        &mut self,
        now: Instant,
        throttles: &[f64],
        enabled: bool,
        state: VehicleState,
    ) -> Option<CanStatus> {
        self.set_output_enabled(enabled);
        self.set_board_state(state.into());
        // Errors here are the caller's (wrong count, use after shutdown) and are counted in
        // the interface; the loop carries on.
        let _ = T200Interface::update(self, now, throttles);
        Some(CanStatus {
            counters: *self.counters(),
            disable_reasons: self.disable_reasons(),
        })
    }

    fn shutdown(&mut self) -> Option<CanStatus> {
        let counters = T200Interface::shutdown(self);
        Some(CanStatus {
            counters,
            disable_reasons: self.disable_reasons(),
        })
    }
}

/// Timing options of the loop.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoopTiming {
    /// Busy-wait this long before each deadline (ns; 0 = sleep only).
    pub spin_ns: u64,
}

/// The control loop: the controller, its inputs and outputs, the watchdogs.
pub struct ControlLoop<T: ThrusterOutput> {
    controller: ChassisController,
    ends: ControlEnds,
    thrusters: T,
    initial_state: VehicleState,
    cmd_timeout_ns: u64,
    odom_timeout_ns: u64,
    last_tick_ns: Option<u64>,
    odom_was_fresh: bool,
    counters: LoopCounters,
    pending_hold: Option<(u64, guppy_control::station_keeping::HoldCommand)>,
    last: LoopOutputs,
}

fn seconds_to_ns(s: f64) -> u64 {
    (s * 1e9).round() as u64
}

impl<T: ThrusterOutput> ControlLoop<T> {
    /// A loop around `controller` (built and validated by the caller).
    pub fn new(
        controller: ChassisController,
        ends: ControlEnds,
        thrusters: T,
        initial_state: VehicleState,
        cmd_timeout_s: f64,
        odom_timeout_s: f64,
    ) -> Self {
        let period_ns = u64::from(controller.params().dt_us) * 1000;
        let last = LoopOutputs::initial(controller.motor_count(), initial_state, period_ns);
        Self {
            controller,
            ends,
            thrusters,
            initial_state,
            cmd_timeout_ns: seconds_to_ns(cmd_timeout_s),
            odom_timeout_ns: seconds_to_ns(odom_timeout_s),
            last_tick_ns: None,
            odom_was_fresh: false,
            counters: LoopCounters::default(),
            pending_hold: None,
            last,
        }
    }

    /// The control period in force (ns), from the controller's `dt_us`.
    pub fn period_ns(&self) -> u64 {
        u64::from(self.controller.params().dt_us) * 1000
    }

    /// The controller.
    pub fn controller(&self) -> &ChassisController {
        &self.controller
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
                    next.adopt_state(&self.controller);
                    std::mem::swap(&mut *next, &mut self.controller);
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
                } => {
                    self.cmd_timeout_ns = cmd_timeout_ns;
                    self.odom_timeout_ns = odom_timeout_ns;
                }
            }
        }
    }

    fn ack_hold(&mut self, id: u64, applied: bool) {
        if applied {
            self.counters.holds_applied += 1;
        } else {
            self.counters.holds_dropped += 1;
        }
        self.ends
            .acks
            .hold
            .store((id << 1) | u64::from(applied), Ordering::Release);
    }

    /// One tick at monotonic time `now_ns`: commands, inputs, watchdogs, controller, thrusters,
    /// outputs. Does not allocate, parameter updates included ([`ControlCommand::Controller`]).
    pub fn step(&mut self, now_ns: u64) -> &LoopOutputs {
        self.apply_commands();
        let period_ns = self.period_ns();
        let dt_ns = match self.last_tick_ns {
            Some(last) => now_ns.saturating_sub(last),
            None => period_ns,
        };
        self.last_tick_ns = Some(now_ns);
        let dt_s = dt_ns as f64 * 1e-9;

        let cmd = *self.ends.cmd.read();
        let odom = *self.ends.odom.read();
        let state_msg = *self.ends.state.read();
        let state = state_msg.value.unwrap_or(self.initial_state);

        let cmd_age = cmd.age_ns(now_ns);
        let odom_age = odom.age_ns(now_ns);
        let cmd_fresh = cmd_age.is_some_and(|age| age <= self.cmd_timeout_ns);
        let odom_fresh = odom_age.is_some_and(|age| age <= self.odom_timeout_ns);
        if self.odom_was_fresh && !odom_fresh {
            self.counters.odom_lost += 1;
        }
        self.odom_was_fresh = odom_fresh;

        let command = if cmd_fresh {
            cmd.value
        } else {
            Vector6::zeros()
        };
        // The thruster board's own reasons (e-stop engaged, heartbeat lost), as its interface
        // saw them last tick, disable the controller too: zero on every output, sim topics
        // included, and the PIDs start afresh when it comes back.
        let board_blocks = self.last.can.is_some_and(|can| {
            can.disable_reasons.estop_engaged || can.disable_reasons.heartbeat.is_some()
        });
        if board_blocks {
            self.counters.board_disabled_ticks += 1;
        }
        let enabled = state.drives() && odom_fresh && !board_blocks;
        let hold_command = if enabled {
            self.pending_hold.map(|(_, c)| c)
        } else {
            None
        };
        let inputs = Inputs {
            command,
            odometry: odom.value,
            enabled,
            hold_command,
        };
        let out = self.controller.tick(&inputs, dt_s);
        if let Some((id, _)) = self.pending_hold.take() {
            let applied = hold_command.is_some() && out.active;
            self.ack_hold(id, applied);
        }

        self.counters.ticks += 1;
        if !cmd_fresh {
            self.counters.cmd_stale_ticks += 1;
        }
        if state.drives() && !odom_fresh {
            self.counters.odom_stale_ticks += 1;
        }
        if out.fault.is_some() {
            self.counters.fault_ticks += 1;
        }
        let saturated = out.allocation.saturated().count();
        if saturated > 0 {
            self.counters.saturated_ticks += 1;
        }

        let n = self.controller.motor_count().min(MAX_MOTORS);
        let mut thrust_n = [0.0; MAX_MOTORS];
        let mut throttle = [0.0; MAX_MOTORS];
        if out.active {
            thrust_n[..n].copy_from_slice(&out.thrust()[..n]);
            throttle[..n].copy_from_slice(&out.throttle()[..n]);
        }
        let can = self
            .thrusters
            .update(Instant::now(), &throttle[..n], out.active, state);

        self.last = LoopOutputs {
            tick: self.counters.ticks,
            stamp_ns: now_ns,
            motor_count: n,
            thrust_n,
            throttle,
            wrench_desired: out.wrench,
            wrench_achieved: out.allocation.achieved,
            active: out.active,
            state,
            state_received: state_msg.value.is_some(),
            odom_age_ns: odom_age,
            cmd_age_ns: cmd_age,
            odom_fresh,
            cmd_fresh,
            fault: out.fault,
            hold_target: out.hold_target,
            saturated_motors: saturated,
            dt_s,
            period_ns,
            counters: self.counters,
            can,
            stopped: false,
        };
        self.ends.outputs.write(self.last);
        &self.last
    }

    /// Zeroes every output, stops the thrusters (CAN zeros) and publishes the final outputs.
    pub fn finish(&mut self) -> LoopOutputs {
        let can = self.thrusters.shutdown();
        let mut last = self.last;
        last.thrust_n = [0.0; MAX_MOTORS];
        last.throttle = [0.0; MAX_MOTORS];
        last.wrench_desired = Vector6::zeros();
        last.wrench_achieved = Vector6::zeros();
        last.active = false;
        last.stopped = true;
        last.can = can.or(last.can);
        last.counters = self.counters;
        self.last = last;
        self.ends.outputs.write(last);
        last
    }

    /// Runs ticks on the absolute-deadline grid until the stop flag is set, then
    /// [`Self::finish`]es. `on_tick` is called after each tick with the wake-up lateness and
    /// the tick's own duration (ns); it must not allocate either.
    pub fn run(&mut self, timing: LoopTiming, mut on_tick: impl FnMut(u64, u64)) -> LoopOutputs {
        let mut deadline = mono_ns() + self.period_ns();
        while !self.ends.stop.load(Ordering::Acquire) {
            wait_until_ns(deadline, timing.spin_ns);
            let woke = mono_ns();
            let lateness = woke.saturating_sub(deadline);
            self.step(woke);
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
            let period = self.period_ns();
            deadline += period;
            let done = mono_ns();
            if done > deadline {
                // Overrun: skip the deadlines already missed, keep the grid.
                self.counters.overruns += 1;
                let behind = (done - deadline) / period + 1;
                self.counters.skipped_deadlines += behind;
                deadline += behind * period;
            }
        }
        self.finish()
    }
}
