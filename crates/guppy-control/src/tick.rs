//! The one tick the vehicle runs, shared by the node's control thread and the simulator's
//! closed loop: the thruster output's board status, the [`Supervisor`]'s step (watchdogs,
//! vehicle state, the controller), then the output's update with the tick's throttles. The
//! node's thread and the simulator's clock only feed it the time and the latest inputs, so
//! what a scenario scores is what runs in the water, to each frame's send time.
//!
//! The output is a [`ThrusterOutput`]: the CAN board's interface (guppy-can), or none. It is
//! told whether the tick is the first to use a new `/cmd_vel` or odometry sample
//! ([`TickInputs::new_input`]), so that it can send the new throttles early instead of at the
//! next slot of its own schedule.

use nalgebra::Vector6;

use crate::VehicleState;
use crate::controller::{ChassisController, Odometry};
use crate::fault::{Detection, FaultDetector, FaultMonitor};
use crate::sources::SensorInputs;
use crate::station_keeping::HoldCommand;
use crate::supervisor::{
    BoardStatus, Decision, Stamped, Supervisor, SupervisorInputs, SupervisorSettings,
};

/// What the tick hands the thruster output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputCommand<'a> {
    /// Throttle per motor in [-1, 1] (zeros when not driving).
    pub throttles: &'a [f64],
    /// Whether thrust is enabled this tick.
    pub enabled: bool,
    /// The vehicle state in force.
    pub state: VehicleState,
    /// The tick is the first to use a new input: send early rather than at the next slot of
    /// the output's schedule, as far as its rate limit allows.
    pub new_input: bool,
}

/// Where the throttles go: the thruster board (CAN), a PWM chip, or nowhere.
///
/// Implementations run on the control thread: no blocking, no allocation, no locks, no logs,
/// except in [`Self::shutdown`].
pub trait ThrusterOutput {
    /// What the output reports after each call (counters, disable reasons), handed to the
    /// node's diagnostics; `Copy`, so that it crosses threads without allocating.
    type Status: Copy;

    /// Before the tick: takes in what the board sent and says whether it blocks thrust
    /// (e-stop, heartbeat).
    fn board_status(&mut self, now_ns: u64) -> BoardStatus;

    /// Once per tick, after [`Self::board_status`] (which has already taken in what the board
    /// sent: this does not look again).
    fn update(&mut self, now_ns: u64, command: &OutputCommand<'_>) -> Self::Status;

    /// Zeros on every motor and stop (at shutdown; may block for a bounded time).
    fn shutdown(&mut self) -> Self::Status;
}

/// An optional output: `None` drives nothing and reports `None`.
impl<T: ThrusterOutput> ThrusterOutput for Option<T> {
    type Status = Option<T::Status>;

    fn board_status(&mut self, now_ns: u64) -> BoardStatus {
        self.as_mut()
            .map_or_else(BoardStatus::default, |output| output.board_status(now_ns))
    }

    fn update(&mut self, now_ns: u64, command: &OutputCommand<'_>) -> Self::Status {
        self.as_mut().map(|output| output.update(now_ns, command))
    }

    fn shutdown(&mut self) -> Self::Status {
        self.as_mut().map(ThrusterOutput::shutdown)
    }
}

impl<T: ThrusterOutput + ?Sized> ThrusterOutput for Box<T> {
    type Status = T::Status;

    fn board_status(&mut self, now_ns: u64) -> BoardStatus {
        (**self).board_status(now_ns)
    }

    fn update(&mut self, now_ns: u64, command: &OutputCommand<'_>) -> Self::Status {
        (**self).update(now_ns, command)
    }

    fn shutdown(&mut self) -> Self::Status {
        (**self).shutdown()
    }
}

/// The latest inputs a tick reads, as the node's cells or the simulator's sensors hold them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickInputs {
    /// The latest `/cmd_vel` (body twist: m/s, rad/s) and when it arrived.
    pub cmd: Stamped<Vector6<f64>>,
    /// The latest odometry and when it arrived.
    pub odometry: Stamped<Odometry>,
    /// The latest `/state`, `None` if none arrived.
    pub state: Option<VehicleState>,
    /// A hold request to apply this tick (answered in [`Decision::hold_applied`]).
    pub hold_request: Option<HoldCommand>,
    /// This tick is the first to use a new `/cmd_vel` or odometry sample.
    pub new_input: bool,
    /// The latest IMU, pressure and DVL samples (none by default: odometry alone).
    pub sensors: SensorInputs,
}

/// What one tick decided and what the output reported.
#[derive(Clone, Copy, Debug)]
pub struct TickOutcome<S> {
    /// The supervisor's decision (state, thrusts, throttles, the controller's terms).
    pub decision: Decision,
    /// The output's status after its update.
    pub status: S,
    /// A thruster fault found this tick (the motor is disabled from the next tick on).
    pub fault: Option<Detection>,
}

/// The supervisor (and the controller it gates) and the thruster output, ticked together.
pub struct VehicleTick<T> {
    supervisor: Supervisor,
    output: T,
    faults: FaultMonitor,
}

impl<T: ThrusterOutput> VehicleTick<T> {
    /// A tick around `controller` (built and validated by the caller) with the watchdogs and
    /// initial state of `settings`, driving `output`, with thruster fault detection on the
    /// controller's own model ([`FaultDetector::from_params`]; off if that cannot be built).
    pub fn new(controller: ChassisController, settings: SupervisorSettings, output: T) -> Self {
        let detector = FaultDetector::from_params(controller.params()).ok();
        let faults = FaultMonitor::new(detector, &controller);
        Self {
            supervisor: Supervisor::new(controller, settings),
            output,
            faults,
        }
    }

    /// Replaces the fault detector (`None`: detection off); the motors it found stay disabled.
    pub fn set_fault_detector(&mut self, detector: Option<FaultDetector>) {
        let mut faults = FaultMonitor::new(detector, self.supervisor.controller());
        std::mem::swap(&mut faults, &mut self.faults);
        self.faults.keep_detected(&faults);
    }

    /// The fault monitor: the detector and the motors it found.
    pub fn faults(&self) -> &FaultMonitor {
        &self.faults
    }

    /// Gives a motor the fault detector disabled back to the controller.
    pub fn restore_motor(&mut self, motor: usize) {
        self.faults.restore(motor, self.supervisor.controller_mut());
    }

    /// One tick at `now_ns` (the caller's monotonic clock, ns): the board's status is read
    /// before the supervisor steps, so an e-stop frame zeroes thrust in the tick it arrives;
    /// the output gets the tick's throttles after. Allocates nothing.
    pub fn step(&mut self, now_ns: u64, inputs: &TickInputs) -> TickOutcome<T::Status> {
        let board = self.output.board_status(now_ns);
        let decision = self.supervisor.step_with_sensors(
            now_ns,
            &SupervisorInputs {
                cmd: inputs.cmd,
                odometry: inputs.odometry,
                state: inputs.state,
                board,
                hold_request: inputs.hold_request,
            },
            &inputs.sensors,
        );
        let fault = self.faults.after_step(
            now_ns,
            &inputs.odometry,
            &decision,
            self.supervisor.controller_mut(),
        );
        let status = self.output.update(
            now_ns,
            &OutputCommand {
                throttles: decision.throttles(),
                enabled: decision.active(),
                state: decision.state,
                new_input: inputs.new_input,
            },
        );
        TickOutcome {
            decision,
            status,
            fault,
        }
    }

    /// Zeros every output and stops it (at shutdown).
    pub fn shutdown(&mut self) -> T::Status {
        self.output.shutdown()
    }

    /// The supervisor (its counters, timeouts, the controller).
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }

    /// The supervisor, to change its timeouts or swap its controller.
    pub fn supervisor_mut(&mut self) -> &mut Supervisor {
        &mut self.supervisor
    }

    /// The thruster output.
    pub fn output(&self) -> &T {
        &self.output
    }

    /// The thruster output, mutably (the simulator's board test hooks).
    pub fn output_mut(&mut self) -> &mut T {
        &mut self.output
    }
}
