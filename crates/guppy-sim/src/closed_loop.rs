//! The vehicle's control loop against the simulated vehicle: the same tick the node's control
//! thread runs ([`VehicleTick`]: the board's status, the supervisor's step, the thruster
//! output's update, early rounds on new input included), driving the same [`T200Interface`]
//! (its schedule, its zero rounds, its e-stop and heartbeat watchdog) on an in-memory bus to
//! the simulated board ([`SimBoard`]).
//!
//! Each controller tick, at simulated time `now`:
//! 1. the odometry samples that have arrived (50 Hz, 20 ms late, noisy) become the latest
//!    odometry, stamped with their arrival time, unless an outage holds them back;
//! 2. cmd_vel is "published" when it changes and at [`CMD_VEL_HZ`] while a publisher runs;
//! 3. the board's frames (heartbeat, e-stop) go onto the bus, the vehicle tick runs (the
//!    interface polls them, the supervisor steps with the board's reasons, the interface sends
//!    its round when one is due, early when the tick is the first to use a new odometry or
//!    cmd_vel sample), and the board applies the frames to the thrusters;
//! 4. the physics steps the tick spans run.
//!
//! Everything is deterministic from the seed.

use guppy_can::{CanFrame, LoopbackBus, MonoTime, T200Config, T200Interface};
use guppy_config::node_params::NodeParams;
use guppy_control::VehicleState;
use guppy_control::controller::{ChassisController, Odometry};
use guppy_control::fault::Detection;
use guppy_control::params::ChassisControllerParams;
use guppy_control::sources::{ImuSample, SensorInputs, SensorSettings};
use guppy_control::station_keeping::HoldCommand;
use guppy_control::supervisor::{Decision, Stamped, Supervisor, SupervisorSettings};
use guppy_control::tick::{TickInputs, VehicleTick};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

use crate::board::SimBoard;
use crate::scenario::{Sample, Trace};
use crate::{SimConfig, SimError, Simulator};

/// Rate at which the trace is sampled, Hz.
pub const TRACE_HZ: f64 = 50.0;
/// Rate at which a running cmd_vel publisher repeats its command, Hz (a teleop node's).
pub const CMD_VEL_HZ: f64 = 20.0;

/// The node's settings a closed loop runs with: the supervisor's watchdogs and initial state,
/// and the CAN interface's configuration (rate, e-stop, heartbeat timeout, board state frames).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSettings {
    /// Watchdog timeouts and the state until `/state` speaks.
    pub supervisor: SupervisorSettings,
    /// The T200 interface's configuration; its throttle ids must be one per motor.
    pub can: T200Config,
    /// The IMU, pressure and DVL timeouts and conversions, and what stale odometry does.
    pub sensors: SensorSettings,
}

impl LoopSettings {
    /// The node's defaults (every entry of `guppy_config::node_params::NODE` at its default:
    /// `cmd_timeout` 0.5 s, `odom_timeout` 0.25 s, CAN at 100 Hz with board state frames at
    /// 10 Hz, e-stop and a 2 s heartbeat timeout) for `motors` motors on ids 0x411 on.
    pub fn defaults(motors: usize) -> Result<Self, SimError> {
        Self::from_node(&NodeParams::default(), motors)
    }

    /// The settings the node runs with for these node parameters: the supervisor's watchdogs
    /// and the CAN interface, built by the same functions the node calls. One difference: the
    /// zero rounds at start and shutdown go without the 10 ms pause the vehicle makes between
    /// them. That pause is a real-time sleep in the interface (it lets a real adapter's queue
    /// drain); the simulated board takes every frame at once, so it would only stall the
    /// simulation, and the rounds and frames sent are the node's.
    pub fn from_node(node: &NodeParams, motors: usize) -> Result<Self, SimError> {
        let can = node
            .t200_config(motors)
            .map_err(|e| invalid("motor count", motors.to_string(), &e.to_string()))?;
        Ok(Self {
            supervisor: node.supervisor_settings(),
            sensors: node.sensor_settings(),
            can: T200Config {
                zero_round_gap: std::time::Duration::ZERO,
                ..can
            },
        })
    }
}

fn invalid(name: &str, value: String, rule: &str) -> SimError {
    SimError::InvalidParameter {
        name: name.to_owned(),
        value,
        rule: rule.to_owned(),
    }
}

/// One tick as the vehicle's tick saw it, for comparing the simulator's loop with the node's:
/// the inputs it read, the board's frames that arrived since the tick before, and the frames
/// the interface sent.
#[derive(Clone, Debug, PartialEq)]
pub struct TickRecord {
    /// The tick's time (simulated ns).
    pub now_ns: u64,
    /// What the tick read.
    pub inputs: TickInputs,
    /// Frames the board put on the bus since the previous tick, oldest first.
    pub board_frames: Vec<CanFrame>,
    /// Frames the interface sent in this tick, in order.
    pub sent_frames: Vec<CanFrame>,
    /// The throttles the tick decided (zeros when not driving).
    pub throttles: Vec<f64>,
}

/// The vehicle's loop and the simulator, ticking together.
pub struct ClosedLoop {
    sim: Simulator,
    vehicle: VehicleTick<T200Interface<LoopbackBus>>,
    board: SimBoard,
    /// Physics steps per controller tick.
    steps_per_tick: u64,
    /// Controller ticks per trace sample.
    ticks_per_sample: u64,
    tick: u64,
    last_tick_ns: u64,
    /// Commanded body twist (m/s, rad/s), what the cmd_vel publisher sends.
    pub command: Vector6<f64>,
    cmd_publisher: bool,
    cmd: Stamped<Vector6<f64>>,
    odometry: Stamped<Odometry>,
    /// The sensor's sample behind `odometry` (with its stamps), for the trace.
    odometry_sample: Option<crate::Odometry>,
    odometry_outage: bool,
    /// The latest IMU, pressure and DVL samples, stamped with their arrival.
    sensors: SensorInputs,
    state: Option<VehicleState>,
    pending_hold: Option<HoldCommand>,
    trace: Trace,
    last: Option<Decision>,
    /// A clone of the bus, to log the ticks' frames.
    bus: LoopbackBus,
    /// Frames left in the bus's inbox after the last tick.
    inbox_left: usize,
    tick_log: Option<Vec<TickRecord>>,
    /// Thruster faults the vehicle's tick found, with the simulated time (s) of each.
    detections: Vec<(f64, Detection)>,
}

impl ClosedLoop {
    /// The controller built from `params` driving the simulator built from `sim_config`, with
    /// the node's default settings and HOLDING published at start.
    pub fn new(params: &ChassisControllerParams, sim_config: &SimConfig) -> Result<Self, SimError> {
        let settings = LoopSettings::defaults(params.motor_count())?;
        Self::with_settings(params, sim_config, &settings)
    }

    /// As [`Self::new`] with the node's `settings`.
    pub fn with_settings(
        params: &ChassisControllerParams,
        sim_config: &SimConfig,
        settings: &LoopSettings,
    ) -> Result<Self, SimError> {
        let sim = Simulator::new(sim_config)?;
        let controller = ChassisController::new(params)
            .map_err(|e| invalid("controller params", String::new(), &e.to_string()))?;
        let motors = controller.motor_count();
        if motors != sim.motor_count() || settings.can.ids.len() != motors {
            return Err(invalid(
                "motor count",
                format!(
                    "controller {motors}, vehicle {}, CAN ids {}",
                    sim.motor_count(),
                    settings.can.ids.len()
                ),
                "the controller's params, the simulated vehicle and the CAN ids must agree",
            ));
        }
        let tick_ns = u64::from(params.dt_us) * 1000;
        let step_ns = sim.dt_ns();
        if !tick_ns.is_multiple_of(step_ns) {
            return Err(invalid(
                "dt_us",
                params.dt_us.to_string(),
                &format!("the control period must be a multiple of the {step_ns} ns physics step"),
            ));
        }
        let bus = LoopbackBus::new();
        let ids = settings.can.ids.iter().map(|id| id.as_raw()).collect();
        let mut board = SimBoard::new(bus.clone(), ids, settings.can.estop_polarity);
        board.transmit(0);
        let can = T200Interface::new(bus.clone(), settings.can.clone(), MonoTime::ZERO)
            .map_err(|e| invalid("CAN settings", String::new(), &e.to_string()))?;
        let tick_s = tick_ns as f64 * 1e-9;
        let mut closed_loop = Self {
            steps_per_tick: tick_ns / step_ns,
            ticks_per_sample: ((1.0 / TRACE_HZ) / tick_s).round().max(1.0) as u64,
            tick: 0,
            last_tick_ns: 0,
            command: Vector6::zeros(),
            cmd_publisher: true,
            cmd: Stamped::default(),
            odometry: Stamped::default(),
            odometry_sample: None,
            odometry_outage: false,
            sensors: SensorInputs::default(),
            state: Some(VehicleState::Holding),
            pending_hold: None,
            trace: Trace {
                label: String::new(),
                samples: Vec::new(),
                odometry: Vec::new(),
                lower: params.motor_lower_bounds.iter().copied().collect(),
                upper: params.motor_upper_bounds.iter().copied().collect(),
                detections: Vec::new(),
            },
            last: None,
            bus,
            inbox_left: 0,
            tick_log: None,
            detections: Vec::new(),
            vehicle: {
                let mut tick = VehicleTick::new(controller, settings.supervisor, can);
                tick.supervisor_mut().set_sensor_settings(settings.sensors);
                tick
            },
            board,
            sim,
        };
        closed_loop.board.receive(&mut closed_loop.sim)?;
        Ok(closed_loop)
    }

    /// The simulator (true state, thrusters, failures).
    pub fn sim(&mut self) -> &mut Simulator {
        &mut self.sim
    }

    /// The simulator, to look at.
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// The simulated thruster board (e-stop, heartbeat).
    pub fn board(&mut self) -> &mut SimBoard {
        &mut self.board
    }

    /// The simulated thruster board, to look at.
    pub fn board_ref(&self) -> &SimBoard {
        &self.board
    }

    /// Whether every thrust is off: none allocated and a zero throttle in the board's last
    /// frame for every motor.
    pub fn thrust_off(&self, decision: &Decision) -> bool {
        decision.thrust().iter().all(|&f| f == 0.0)
            && self.sim.thrusters().last_throttle.iter().all(|&t| t == 0.0)
    }

    /// The controller.
    pub fn controller(&mut self) -> &mut ChassisController {
        self.vehicle.supervisor_mut().controller_mut()
    }

    /// The supervisor.
    pub fn supervisor(&self) -> &Supervisor {
        self.vehicle.supervisor()
    }

    /// The CAN interface.
    pub fn can(&self) -> &T200Interface<LoopbackBus> {
        self.vehicle.output()
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.sim.time_s()
    }

    /// Simulated time of the last tick (s): when its inputs were read and its outputs sent.
    pub fn last_tick_s(&self) -> f64 {
        self.last_tick_ns as f64 * 1e-9
    }

    /// The latest cmd_vel the loop has received and when.
    pub fn cmd_vel(&self) -> &Stamped<Vector6<f64>> {
        &self.cmd
    }

    /// The last tick's decision.
    pub fn last_decision(&self) -> Option<&Decision> {
        self.last.as_ref()
    }

    /// Sends a SetHoldPose request, handled at the next tick.
    pub fn request_hold(&mut self, command: HoldCommand) {
        self.pending_hold = Some(command);
    }

    /// Publishes `/state` (latched: it stays until the next one).
    pub fn publish_state(&mut self, state: VehicleState) {
        self.state = Some(state);
    }

    /// Starts or stops the cmd_vel publisher (stopped, the last command ages past
    /// `cmd_timeout`).
    pub fn set_cmd_vel_publisher(&mut self, running: bool) {
        self.cmd_publisher = running;
    }

    /// Holds back (true) or lets through (false) the odometry, as a dropped link would.
    pub fn set_odometry_outage(&mut self, outage: bool) {
        self.odometry_outage = outage;
    }

    /// The latest odometry the loop has received and when, as the supervisor sees it.
    pub fn odometry(&self) -> &Stamped<Odometry> {
        &self.odometry
    }

    /// Runs until simulated time `t_end_s`, calling `each_tick` after every controller tick.
    pub fn run_until(
        &mut self,
        t_end_s: f64,
        mut each_tick: impl FnMut(&Self, &Decision),
    ) -> Result<(), SimError> {
        while self.sim.time_s() < t_end_s - 1e-12 {
            let decision = self.tick()?;
            each_tick(self, &decision);
        }
        Ok(())
    }

    /// One controller tick and the physics steps it spans.
    pub fn tick(&mut self) -> Result<Decision, SimError> {
        let now_ns = self.sim.time_ns();
        self.last_tick_ns = now_ns;
        let new_odometry = self.receive_odometry();
        self.receive_sensors();
        let new_cmd = self.publish_cmd_vel(now_ns);
        self.board.transmit(now_ns);
        let inputs = TickInputs {
            cmd: self.cmd,
            odometry: self.odometry,
            state: self.state,
            hold_request: self.pending_hold.take(),
            // As on the vehicle, only odometry and cmd_vel expedite a CAN round.
            new_input: new_odometry || new_cmd,
            sensors: self.sensors,
        };
        let board_frames = self.tick_log.as_ref().map(|_| self.arrived_frames());
        let outcome = self.vehicle.step(now_ns, &inputs);
        let decision = outcome.decision;
        if let Some(found) = outcome.fault {
            self.detections.push((now_ns as f64 * 1e-9, found));
        }
        if let (Some(log), Some(board_frames)) = (self.tick_log.as_mut(), board_frames) {
            let bus = self.bus.state();
            log.push(TickRecord {
                now_ns,
                inputs,
                board_frames,
                sent_frames: bus.sent.clone(),
                throttles: decision.throttles().to_vec(),
            });
        }
        self.inbox_left = self.bus.state().inbox.len();
        self.board.receive(&mut self.sim)?;
        if self.tick.is_multiple_of(self.ticks_per_sample) {
            self.record(&decision);
        }
        for _ in 0..self.steps_per_tick {
            self.sim.step()?;
        }
        self.tick += 1;
        self.last = Some(decision);
        Ok(decision)
    }

    /// The thruster faults the vehicle's tick found so far, with the simulated time (s).
    pub fn detections(&self) -> &[(f64, Detection)] {
        &self.detections
    }

    /// The vehicle's tick (its fault monitor, a detector to replace, a motor to restore).
    pub fn vehicle(&mut self) -> &mut VehicleTick<T200Interface<LoopbackBus>> {
        &mut self.vehicle
    }

    /// Starts logging every tick ([`TickRecord`]; allocates per tick: for tests).
    pub fn log_ticks(&mut self) {
        self.tick_log.get_or_insert_with(Vec::new);
    }

    /// The ticks logged since [`Self::log_ticks`].
    pub fn tick_log(&self) -> &[TickRecord] {
        self.tick_log.as_deref().unwrap_or_default()
    }

    /// The board's frames that arrived since the last tick.
    fn arrived_frames(&self) -> Vec<CanFrame> {
        let bus = self.bus.state();
        bus.inbox.iter().skip(self.inbox_left).copied().collect()
    }

    /// Takes in the odometry samples that have arrived; true when one got through.
    fn receive_odometry(&mut self) -> bool {
        let mut received = false;
        while let Some(sample) = self.sim.pop_odometry() {
            if !self.odometry_outage {
                let odometry = Odometry {
                    position: sample.position_world_m,
                    orientation: *sample.orientation.quaternion(),
                    twist: sample.twist_body,
                };
                self.odometry = Stamped::new(odometry, sample.available_ns.max(1));
                self.odometry_sample = Some(sample);
                self.trace.odometry.push(sample);
                received = true;
            }
        }
        received
    }

    /// Takes in the IMU, pressure and DVL samples that have arrived; true when one did.
    fn receive_sensors(&mut self) -> bool {
        let mut received = false;
        while let Some(imu) = self.sim.pop_imu() {
            let sample = ImuSample {
                orientation: *imu.orientation.quaternion(),
                angular_velocity: imu.angular_velocity,
            };
            self.sensors.imu = Stamped::new(sample, imu.available_ns.max(1));
            received = true;
        }
        while let Some(pressure) = self.sim.pop_pressure() {
            self.sensors.pressure_pa =
                Stamped::new(pressure.pressure_pa, pressure.available_ns.max(1));
            received = true;
        }
        while let Some(dvl) = self.sim.pop_dvl() {
            self.sensors.dvl_velocity = Stamped::new(dvl.velocity, dvl.available_ns.max(1));
            received = true;
        }
        received
    }

    /// Publishes cmd_vel when the command changed or the publisher's period passed; true when
    /// it did.
    fn publish_cmd_vel(&mut self, now_ns: u64) -> bool {
        let period_ns = (1e9 / CMD_VEL_HZ) as u64;
        let due = self.cmd.received_ns == 0
            || now_ns >= self.cmd.received_ns + period_ns
            || self.cmd.value != self.command;
        if self.cmd_publisher && due {
            self.cmd = Stamped::new(self.command, now_ns.max(1));
        }
        self.cmd_publisher && due
    }

    fn record(&mut self, decision: &Decision) {
        let body = self.sim.body();
        let target = decision.controller.hold_target;
        self.trace.samples.push(Sample {
            t: self.sim.time_s(),
            position: body.position_world_m,
            rpy_deg: rpy_deg(&body.orientation),
            target_position: target.position,
            target_rpy_deg: rpy_deg(&target.orientation),
            hold_target: decision.controller.hold_target_in_force(),
            twist: body.twist_body,
            command: self.command,
            thrust: decision.thrust().to_vec(),
            applied_thrust: self.sim.applied_thrust_n().to_vec(),
            saturated: decision.controller.allocation.any_saturated(),
            desired_wrench: decision.controller.wrench,
            achieved_wrench: decision.controller.allocation.achieved,
            measured: self.odometry_sample,
            state: decision.state,
            active: decision.active(),
        });
    }

    /// The trace so far, labelled.
    pub fn into_trace(self, label: &str) -> Trace {
        Trace {
            label: label.to_owned(),
            detections: self.detections,
            ..self.trace
        }
    }
}

pub(crate) fn rpy_deg(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (r, p, y) = q.euler_angles();
    Vector3::new(r, p, y).map(f64::to_degrees)
}
