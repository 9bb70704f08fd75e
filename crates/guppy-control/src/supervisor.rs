//! The supervisor: the gate between the vehicle's inputs and the [`ChassisController`], shared
//! by the node's control thread and the simulator's closed loop, so what the simulator scores
//! is what runs in the water.
//!
//! Each [`Supervisor::step`] takes the latest inputs with the times they arrived and the present
//! time (ns of one monotonic clock, the caller's: `CLOCK_MONOTONIC` on the vehicle, simulated time
//! in the simulator) and decides:
//! - **vehicle state**: the latest `/state`, or `initial_state` until one arrives. STARTUP,
//!   DISABLED and FAULT give zero thrust ([`VehicleState::drives`]);
//! - **odometry watchdog**: odometry older than `odom_timeout` (or none yet) is stale. Each
//!   axis's mode then comes from the other sources that are fresh (IMU, pressure, DVL, each
//!   with its own timeout: [`crate::sources`]): with a fresh IMU the vehicle keeps its
//!   attitude, heading and depth; with no fresh attitude source (or with
//!   [`OdometryLoss::ZeroThrust`]) thrust is zero;
//! - **cmd_vel watchdog**: a command older than `cmd_timeout` (or none yet) counts as a zero
//!   command, so the vehicle stops and holds where it is;
//! - **the thruster board's disable reasons** (e-stop engaged, heartbeat lost) give zero thrust;
//! - **hold requests** are applied when the controller drives this tick and dropped otherwise
//!   (thrust is off: there is no pose to hold from); the step says which;
//! - **a fresh start** after any of these: the controller's PIDs restart and the hold target is
//!   captured where the vehicle is ([`ChassisController::tick`] on re-enabling).
//!
//! The controller gets the measured time since the previous step as its dt. A step does not
//! allocate.

use nalgebra::Vector6;

use crate::MAX_MOTORS;
use crate::controller::{ChassisController, Inputs, Odometry, Outputs};
pub use crate::sources::OdometryLoss;
use crate::sources::{AxisSource, SensorInputs, SensorSettings, SourceFusion, Water};
use crate::station_keeping::HoldCommand;
use crate::vehicle_state::VehicleState;

/// Seconds to whole nanoseconds, for timeouts and periods; `None` when `seconds` is negative,
/// not finite or beyond `u64` nanoseconds (about 584 years).
pub fn seconds_to_ns(seconds: f64) -> Option<u64> {
    let ns = (seconds * 1e9).round();
    (seconds.is_finite() && seconds >= 0.0 && ns < u64::MAX as f64).then_some(ns as u64)
}

/// A value with the time it arrived (ns of the caller's monotonic clock); `received_ns == 0`
/// means it never did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stamped<T> {
    /// The value.
    pub value: T,
    /// When it arrived (ns), 0 if never.
    pub received_ns: u64,
}

impl<T> Stamped<T> {
    /// `value` arrived at `received_ns` (which must not be 0: 0 means never).
    pub fn new(value: T, received_ns: u64) -> Self {
        Self { value, received_ns }
    }

    /// Its age at `now_ns`, `None` if it never arrived.
    pub fn age_ns(&self, now_ns: u64) -> Option<u64> {
        (self.received_ns != 0).then(|| now_ns.saturating_sub(self.received_ns))
    }
}

/// The watchdog timeouts and the state until `/state` speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SupervisorSettings {
    /// A cmd_vel older than this (ns) is a zero command.
    pub cmd_timeout_ns: u64,
    /// Odometry older than this (ns) gives zero thrust.
    pub odom_timeout_ns: u64,
    /// The state until the first `/state` message.
    pub initial_state: VehicleState,
}

impl Default for SupervisorSettings {
    /// The node's defaults: `cmd_timeout` 0.5 s, `odom_timeout` 0.25 s, DISABLED.
    fn default() -> Self {
        Self {
            cmd_timeout_ns: 500_000_000,
            odom_timeout_ns: 250_000_000,
            initial_state: VehicleState::Disabled,
        }
    }
}

/// Why the thruster board refuses to drive, as its interface last saw it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoardStatus {
    /// The board's e-stop is engaged.
    pub estop_engaged: bool,
    /// The board's heartbeat is missing or lost.
    pub heartbeat_lost: bool,
}

impl BoardStatus {
    /// Whether the board blocks thrust.
    pub fn blocks(self) -> bool {
        self.estop_engaged || self.heartbeat_lost
    }
}

/// The latest inputs, as the vehicle's I/O delivered them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SupervisorInputs {
    /// The latest `/cmd_vel` (body twist: m/s, rad/s).
    pub cmd: Stamped<Vector6<f64>>,
    /// The latest odometry.
    pub odometry: Stamped<Odometry>,
    /// The latest `/state`, `None` if none arrived.
    pub state: Option<VehicleState>,
    /// The thruster board's disable reasons.
    pub board: BoardStatus,
    /// A hold request to apply this step (answered in [`Decision::hold_applied`]).
    pub hold_request: Option<HoldCommand>,
}

/// Counts since the supervisor was built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SupervisorCounters {
    /// Steps run.
    pub ticks: u64,
    /// Steps in which at least one motor was at a thrust bound.
    pub saturated_ticks: u64,
    /// Steps the controller refused its inputs.
    pub fault_ticks: u64,
    /// Steps in a driving state with the odometry stale or missing (zero thrust unless the
    /// other sources drove: [`Self::degraded_ticks`]).
    pub odom_stale_ticks: u64,
    /// Times the odometry went stale (fresh -> stale transitions).
    pub odom_lost: u64,
    /// Steps in which cmd_vel was stale (a zero command was used).
    pub cmd_stale_ticks: u64,
    /// Steps with zero thrust because the thruster board blocked (e-stop, heartbeat).
    pub board_disabled_ticks: u64,
    /// Hold requests applied.
    pub holds_applied: u64,
    /// Hold requests dropped because thrust was off.
    pub holds_dropped: u64,
    /// Steps driven without odometry, from the other sources (a driving state).
    pub degraded_ticks: u64,
    /// Times the axes' modes changed ([`Decision::axes`]).
    pub mode_changes: u64,
}

/// What one step decided, with the controller's outputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// The controller's outputs (every term, the allocation, the hold target, any fault).
    pub controller: Outputs,
    /// The state in force.
    pub state: VehicleState,
    /// Age of the cmd_vel used (ns), `None` if none arrived.
    pub cmd_age_ns: Option<u64>,
    /// Age of the odometry used (ns), `None` if none arrived.
    pub odom_age_ns: Option<u64>,
    /// The cmd_vel was fresh (else a zero command was used).
    pub cmd_fresh: bool,
    /// The odometry was fresh.
    pub odom_fresh: bool,
    /// The board blocked thrust.
    pub board_blocked: bool,
    /// For a hold request in this step's inputs: whether it was applied.
    pub hold_applied: Option<bool>,
    /// The dt given to the controller (s): the measured time since the previous step.
    pub dt_s: f64,
    /// Thrust per motor (N): the allocation while driving, exactly zero otherwise.
    pub thrust_n: [f64; MAX_MOTORS],
    /// Throttle per motor in [-1, 1]: zero unless driving.
    pub throttle: [f64; MAX_MOTORS],
    /// Number of motors (the length of the meaningful part of `thrust_n` and `throttle`).
    pub motor_count: usize,
    /// Each axis's mode and source `[x, y, z, roll, pitch, yaw]` ([`crate::sources`]).
    pub axes: [AxisSource; 6],
    /// The axes' modes differ from the previous step's.
    pub mode_changed: bool,
}

impl Decision {
    /// True when the controller drove the thrusters this step.
    pub fn active(&self) -> bool {
        self.controller.active
    }

    /// The thrusts (N), in motor order.
    pub fn thrust(&self) -> &[f64] {
        &self.thrust_n[..self.motor_count]
    }

    /// The throttles, in motor order.
    pub fn throttles(&self) -> &[f64] {
        &self.throttle[..self.motor_count]
    }
}

/// The controller with its gate: watchdogs, vehicle state, board reasons, hold requests.
#[derive(Debug)]
pub struct Supervisor {
    controller: ChassisController,
    settings: SupervisorSettings,
    last_step_ns: Option<u64>,
    odom_was_fresh: bool,
    counters: SupervisorCounters,
    sensor_settings: SensorSettings,
    fusion: SourceFusion,
    last_axes: Option<[AxisSource; 6]>,
}

impl Supervisor {
    /// A supervisor around `controller` (built and validated by the caller).
    pub fn new(controller: ChassisController, settings: SupervisorSettings) -> Self {
        Self {
            controller,
            settings,
            last_step_ns: None,
            odom_was_fresh: false,
            counters: SupervisorCounters::default(),
            sensor_settings: SensorSettings::default(),
            fusion: SourceFusion::default(),
            last_axes: None,
        }
    }

    /// The sensors' timeouts and conversions in force.
    pub fn sensor_settings(&self) -> &SensorSettings {
        &self.sensor_settings
    }

    /// New sensor timeouts and conversions, from the next step on.
    pub fn set_sensor_settings(&mut self, settings: SensorSettings) {
        self.sensor_settings = settings;
    }

    /// The controller.
    pub fn controller(&self) -> &ChassisController {
        &self.controller
    }

    /// The controller, to change its disabled motors or parameters between steps.
    pub fn controller_mut(&mut self) -> &mut ChassisController {
        &mut self.controller
    }

    /// Swaps in `next` (which takes over the running controller's state); `next` then holds the
    /// old controller, for the caller to free where freeing is allowed.
    pub fn swap_controller(&mut self, next: &mut ChassisController) {
        next.adopt_state(&self.controller);
        std::mem::swap(next, &mut self.controller);
    }

    /// The settings in force.
    pub fn settings(&self) -> &SupervisorSettings {
        &self.settings
    }

    /// New watchdog timeouts (ns), from the next step on.
    pub fn set_timeouts(&mut self, cmd_timeout_ns: u64, odom_timeout_ns: u64) {
        self.settings.cmd_timeout_ns = cmd_timeout_ns;
        self.settings.odom_timeout_ns = odom_timeout_ns;
    }

    /// The control period the controller was built for (ns).
    pub fn period_ns(&self) -> u64 {
        u64::from(self.controller.params().dt_us) * 1000
    }

    /// Counts since start.
    pub fn counters(&self) -> &SupervisorCounters {
        &self.counters
    }

    /// One step at `now_ns` with odometry as the only source (no IMU, pressure or DVL): as
    /// [`Self::step_with_sensors`] with none of them.
    pub fn step(&mut self, now_ns: u64, inputs: &SupervisorInputs) -> Decision {
        self.step_with_sensors(now_ns, inputs, &SensorInputs::default())
    }

    /// One step at `now_ns`: gate, each axis's mode from the fresh sources, controller tick
    /// with the measured dt, zeroed outputs unless driving. Does not allocate.
    pub fn step_with_sensors(
        &mut self,
        now_ns: u64,
        inputs: &SupervisorInputs,
        sensors: &SensorInputs,
    ) -> Decision {
        let dt_ns = match self.last_step_ns {
            Some(last) => now_ns.saturating_sub(last),
            None => self.period_ns(),
        };
        self.last_step_ns = Some(now_ns);
        let dt_s = dt_ns as f64 * 1e-9;

        let state = inputs.state.unwrap_or(self.settings.initial_state);
        let cmd_age_ns = inputs.cmd.age_ns(now_ns);
        let odom_age_ns = inputs.odometry.age_ns(now_ns);
        let cmd_fresh = cmd_age_ns.is_some_and(|age| age <= self.settings.cmd_timeout_ns);
        let odom_fresh = odom_age_ns.is_some_and(|age| age <= self.settings.odom_timeout_ns);
        let board_blocked = inputs.board.blocks();
        let params = self.controller.params();
        let water = Water {
            density: params.water_density,
            gravity: params.gravity,
        };
        let fused = self.fusion.update(
            now_ns,
            &inputs.odometry,
            odom_fresh,
            sensors,
            &self.sensor_settings,
            water,
        );
        self.controller.set_feedback(fused.feedback());
        self.controller.recapture(fused.recapture);
        let enabled = state.drives() && fused.drives() && !board_blocked;
        let tick_inputs = Inputs {
            command: if cmd_fresh {
                inputs.cmd.value
            } else {
                Vector6::zeros()
            },
            odometry: fused.odometry,
            enabled,
            hold_command: inputs.hold_request.filter(|_| enabled),
        };
        let controller = self.controller.tick(&tick_inputs, dt_s);
        let hold_applied = inputs
            .hold_request
            .map(|_| tick_inputs.hold_command.is_some() && controller.active);

        let decision = Decision {
            state,
            cmd_age_ns,
            odom_age_ns,
            cmd_fresh,
            odom_fresh,
            board_blocked,
            hold_applied,
            dt_s,
            motor_count: self.controller.motor_count().min(MAX_MOTORS),
            thrust_n: [0.0; MAX_MOTORS],
            throttle: [0.0; MAX_MOTORS],
            controller,
            axes: fused.axes,
            mode_changed: self.last_axes.is_some_and(|last| last != fused.axes),
        };
        self.last_axes = Some(fused.axes);
        let decision = with_thrusts(decision);
        self.count(&decision);
        decision
    }

    fn count(&mut self, d: &Decision) {
        let c = &mut self.counters;
        c.ticks += 1;
        if self.odom_was_fresh && !d.odom_fresh {
            c.odom_lost += 1;
        }
        self.odom_was_fresh = d.odom_fresh;
        c.cmd_stale_ticks += u64::from(!d.cmd_fresh);
        c.odom_stale_ticks += u64::from(d.state.drives() && !d.odom_fresh);
        c.board_disabled_ticks += u64::from(d.board_blocked);
        c.degraded_ticks += u64::from(d.state.drives() && !d.odom_fresh && d.active());
        c.mode_changes += u64::from(d.mode_changed);
        c.fault_ticks += u64::from(d.controller.fault.is_some());
        c.saturated_ticks += u64::from(d.controller.allocation.any_saturated());
        match d.hold_applied {
            Some(true) => c.holds_applied += 1,
            Some(false) => c.holds_dropped += 1,
            None => {}
        }
    }
}

/// Copies the controller's thrusts and throttles when it drove; leaves exact zeros otherwise.
fn with_thrusts(mut d: Decision) -> Decision {
    if d.controller.active {
        let n = d.motor_count;
        d.thrust_n[..n].copy_from_slice(&d.controller.thrust()[..n]);
        d.throttle[..n].copy_from_slice(&d.controller.throttle()[..n]);
    }
    d
}
