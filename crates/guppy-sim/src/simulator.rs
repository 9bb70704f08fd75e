//! [`Simulator`]: one simulated vehicle in the water, stepped at a fixed rate.
//!
//! One [`Simulator::step`] advances time by dt (default 1 ms):
//! 1. the thruster chain ([`crate::thrusters`]) turns the latest inputs into the body wrench
//!    applied during the step;
//! 2. the current's random variation advances;
//! 3. the rigid body is integrated with one RK4 step ([`crate::dynamics`]);
//! 4. time advances, and the odometry sensor samples the new true state when a sample is due.
//!
//! All evolving state is one [`SimState`] (clone it with [`Simulator::snapshot`], put it back
//! with [`Simulator::restore`]); the rest of the simulator is constants and last-step
//! diagnostics ([`StepDiagnostics`]), which are not state.

use nalgebra::{Vector3, Vector6};

use crate::SimError;
use crate::current::{CurrentSettings, CurrentState};
use crate::dynamics::{Dynamics, RigidBodyState};
use crate::model::VehicleModel;
use crate::odometry::{Odometry, OdometrySensor, OdometrySettings, OdometryState};
use crate::rng::SplitMix64;
use crate::sensors::{
    DvlReading, ImuReading, PressureReading, SensorSettings, Sensors, SensorsState,
};
use crate::thrusters::{
    ThrusterBank, ThrusterFault, ThrusterMode, ThrusterSettings, ThrusterState,
};

/// Default physics rate (Hz): 1 kHz, a 1 ms RK4 step.
pub const DEFAULT_PHYSICS_RATE_HZ: u32 = 1000;
/// Lowest accepted physics rate (Hz).
pub const MIN_PHYSICS_RATE_HZ: u32 = 1000;
/// The longest time any simulator parameter accepts (a latency, timeout or time constant),
/// s: an hour. Such times become integer nanoseconds added to the clock, which 1e300 s
/// would overflow.
pub const MAX_SIM_SECONDS: f64 = 3600.0;
/// The slowest rate any simulator parameter accepts (Hz): a 10 s period.
pub const MIN_SIM_RATE_HZ: f64 = 0.1;
/// The fastest physics rate accepted (Hz): a 10 us step, far finer than the model's fastest
/// time constant; 1 GHz (10^9 RK4 steps per simulated second) made 2 s take minutes.
pub const MAX_PHYSICS_RATE_HZ: u32 = 100_000;

const CURRENT_STREAM: u64 = 1;
const ODOMETRY_STREAM: u64 = 2;
const IMU_STREAM: u64 = 3;
const PRESSURE_STREAM: u64 = 4;
const DVL_STREAM: u64 = 5;

/// Everything a simulation is built from: the vehicle, its thrusters, the water, the sensor,
/// the step rate and the seed. Usually read from a simulated-vehicle file
/// ([`crate::config`]); change fields freely before [`Simulator::new`] (e.g. a scenario's
/// current or seed).
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// The vehicle's physical model.
    pub vehicle: VehicleModel,
    /// Thruster chain settings.
    pub thrusters: ThrusterSettings,
    /// Thruster faults the vehicle suffers at set times (the controller is not told).
    pub thruster_faults: Vec<ThrusterFault>,
    /// Water current.
    pub current: CurrentSettings,
    /// Odometry sensor.
    pub odometry: OdometrySettings,
    /// The IMU, pressure sensor and DVL (each off unless its file enables it).
    pub sensors: SensorSettings,
    /// Physics steps per second (Hz): 1000 to 100000, dividing 10^9 (the step is a whole
    /// number of nanoseconds). Default 1000.
    pub physics_rate_hz: u32,
    /// Seed of every random number (current variation, sensor noise). Same seed and inputs
    /// give a bit-identical run.
    pub seed: u64,
}

impl SimConfig {
    /// Checks every part; the error names the parameter.
    pub fn validate(&self) -> Result<(), SimError> {
        self.vehicle.validate()?;
        self.thrusters.validate()?;
        crate::thrusters::validate_faults(&self.thruster_faults, self.vehicle.motor_poses.len())?;
        self.current.validate()?;
        let rate = self.physics_rate_hz;
        if !(MIN_PHYSICS_RATE_HZ..=MAX_PHYSICS_RATE_HZ).contains(&rate) || 1_000_000_000 % rate != 0
        {
            return Err(SimError::InvalidParameter {
                name: "physics_rate_hz".to_owned(),
                value: rate.to_string(),
                rule: format!(
                    "must be in [{MIN_PHYSICS_RATE_HZ}, {MAX_PHYSICS_RATE_HZ}] and divide \
                     1000000000 (a whole number of nanoseconds per step)"
                ),
            });
        }
        self.odometry.validate(f64::from(rate))?;
        self.sensors.validate(f64::from(rate))
    }

    /// The physics step (ns).
    pub fn dt_ns(&self) -> u64 {
        1_000_000_000 / u64::from(self.physics_rate_hz.max(1))
    }
}

/// The complete evolving state of a simulation: restoring it reproduces the run from there
/// bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub struct SimState {
    /// Simulated time (ns since the start).
    pub time_ns: u64,
    /// True vehicle state.
    pub body: RigidBodyState,
    /// Thrusters and board.
    pub thrusters: ThrusterState,
    /// Current variation.
    pub current: CurrentState,
    /// Odometry sensor.
    pub odometry: OdometryState,
    /// The IMU, pressure sensor and DVL.
    pub sensors: SensorsState,
}

/// A copy of a simulation's state ([`Simulator::snapshot`]).
pub type SimSnapshot = SimState;

/// What the last step applied, for plots and checks (not state: cleared by a restore).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StepDiagnostics {
    /// Thruster wrench applied during the last step, body FLU about the body origin (N, N m).
    pub thrust_wrench_body: Vector6<f64>,
    /// Current during the last step, world ENU (m/s).
    pub current_world_m_s: Vector3<f64>,
}

/// One simulated vehicle. See the module docs for what a step does and the crate docs for how
/// to drive it.
#[derive(Clone, Debug)]
pub struct Simulator {
    config: SimConfig,
    dynamics: Dynamics,
    thrusters: ThrusterBank,
    odometry: OdometrySensor,
    sensors: Sensors,
    dt_ns: u64,
    dt_s: f64,
    state: SimState,
    diagnostics: StepDiagnostics,
    /// Scratch: the thrusters' state before the running step, to undo it on a non-finite
    /// result (`clone_from` reuses its buffers, so a step does not allocate).
    thrusters_before: ThrusterState,
}

impl Simulator {
    /// A simulation of `config` at time 0: the vehicle at rest at the world origin, upright,
    /// no throttle frame received yet (every motor at neutral).
    pub fn new(config: &SimConfig) -> Result<Self, SimError> {
        config.validate()?;
        let dynamics = Dynamics::new(&config.vehicle)?;
        let thrusters =
            ThrusterBank::new(&config.vehicle, &config.thrusters, &config.thruster_faults)?;
        let odometry = OdometrySensor::new(&config.odometry);
        let sensors = Sensors::new(
            &config.sensors,
            config.vehicle.water_density_kg_m3,
            config.vehicle.gravity_m_s2,
        );
        let stream = |id| SplitMix64::for_stream(config.seed, id);
        let dt_ns = config.dt_ns();
        let state = SimState {
            time_ns: 0,
            body: RigidBodyState::default(),
            thrusters: thrusters.initial_state(),
            current: CurrentState::new(SplitMix64::for_stream(config.seed, CURRENT_STREAM)),
            odometry: odometry.initial_state(SplitMix64::for_stream(config.seed, ODOMETRY_STREAM)),
            sensors: sensors.initial_state(
                stream(IMU_STREAM),
                stream(PRESSURE_STREAM),
                stream(DVL_STREAM),
            ),
        };
        let mut sim = Self {
            config: config.clone(),
            dynamics,
            thrusters,
            odometry,
            sensors,
            dt_ns,
            dt_s: dt_ns as f64 * 1e-9,
            thrusters_before: state.thrusters.clone(),
            state,
            diagnostics: StepDiagnostics::default(),
        };
        sim.observe();
        Ok(sim)
    }

    /// The configuration the simulation was built from.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The vehicle's equations of motion (energy, restoring wrench, accelerations).
    pub fn dynamics(&self) -> &Dynamics {
        &self.dynamics
    }

    /// Number of motors.
    pub fn motor_count(&self) -> usize {
        self.thrusters.motor_count()
    }

    /// Simulated time (ns since the start).
    pub fn time_ns(&self) -> u64 {
        self.state.time_ns
    }

    /// Simulated time (s since the start).
    pub fn time_s(&self) -> f64 {
        self.state.time_ns as f64 * 1e-9
    }

    /// The physics step (ns).
    pub fn dt_ns(&self) -> u64 {
        self.dt_ns
    }

    /// The physics step (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The true vehicle state now.
    pub fn body(&self) -> &RigidBodyState {
        &self.state.body
    }

    /// The thrusters' state: PWM, target and lagged thrust, applied thrust per motor.
    pub fn thrusters(&self) -> &ThrusterState {
        &self.state.thrusters
    }

    /// Force each motor applied during the last step (N), in motor order.
    pub fn applied_thrust_n(&self) -> &[f64] {
        &self.state.thrusters.applied_thrust_n
    }

    /// What the last step applied (thrust wrench, current).
    pub fn diagnostics(&self) -> &StepDiagnostics {
        &self.diagnostics
    }

    /// The water current now, world ENU (m/s).
    pub fn current_world_m_s(&self) -> Vector3<f64> {
        self.state.current.velocity_world_m_s(&self.config.current)
    }

    /// One CAN throttle frame for `motor` arriving now (throttle nominally in [-1, 1]; the
    /// board clamps it). Switches the thrusters to [`ThrusterMode::Throttle`]. The board
    /// uses it at its next PWM update.
    pub fn send_throttle_frame(&mut self, motor: usize, throttle: f64) -> Result<(), SimError> {
        let count = self.motor_count();
        if motor >= count {
            return Err(SimError::NoSuchMotor { motor, count });
        }
        if !throttle.is_finite() {
            return Err(SimError::NonFiniteInput {
                what: format!("throttle of motor {motor}"),
                value: throttle,
            });
        }
        let thrusters = &mut self.state.thrusters;
        thrusters.mode = ThrusterMode::Throttle;
        thrusters.last_throttle[motor] = throttle;
        thrusters.last_frame_ns[motor] = Some(self.state.time_ns);
        Ok(())
    }

    /// One throttle frame per motor arriving now, in motor order (what the controller sends
    /// to the board each CAN cycle). Nothing is applied if any value is rejected.
    pub fn send_throttles(&mut self, throttles: &[f64]) -> Result<(), SimError> {
        self.check_inputs("throttles", throttles)?;
        for (motor, throttle) in throttles.iter().enumerate() {
            self.send_throttle_frame(motor, *throttle)?;
        }
        Ok(())
    }

    /// Forces per motor (N, along each motor's thrust direction), applied from now on until
    /// replaced, with no lag, limits or timeout (Gazebo's thruster plugin). Switches the
    /// thrusters to [`ThrusterMode::DirectForce`].
    pub fn set_motor_forces(&mut self, forces_n: &[f64]) -> Result<(), SimError> {
        self.check_inputs("motor forces", forces_n)?;
        let thrusters = &mut self.state.thrusters;
        thrusters.mode = ThrusterMode::DirectForce;
        thrusters.direct_force_n.copy_from_slice(forces_n);
        Ok(())
    }

    /// Sets the share of its thrust `motor` gives from now on (1: healthy, 0: dead, whatever
    /// it is sent), as a scheduled fault does.
    pub fn set_thrust_fraction(&mut self, motor: usize, fraction: f64) -> Result<(), SimError> {
        let count = self.motor_count();
        if motor >= count {
            return Err(SimError::NoSuchMotor { motor, count });
        }
        if !(0.0..=1.0).contains(&fraction) {
            return Err(SimError::InvalidParameter {
                name: format!("thrust fraction of motor {motor}"),
                value: format!("{fraction:?}"),
                rule: "must be in [0, 1]".to_owned(),
            });
        }
        crate::thrusters::set_fraction(&mut self.state.thrusters, motor, fraction);
        Ok(())
    }

    fn check_inputs(&self, what: &'static str, values: &[f64]) -> Result<(), SimError> {
        if values.len() != self.motor_count() {
            return Err(SimError::MotorCount {
                what,
                expected: self.motor_count(),
                found: values.len(),
            });
        }
        if let Some((motor, value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SimError::NonFiniteInput {
                what: format!("{what}[{motor}]"),
                value: *value,
            });
        }
        Ok(())
    }

    /// Advances the simulation by one physics step (dt). On a non-finite result the whole
    /// state is left as it was before the step and [`SimError::NonFiniteState`] is returned.
    pub fn step(&mut self) -> Result<(), SimError> {
        self.thrusters_before.clone_from(&self.state.thrusters);
        let current_before = self.state.current.clone();
        let now = self.state.time_ns;
        let wrench = self
            .thrusters
            .advance(&mut self.state.thrusters, now, self.dt_s);
        let current_world = self.state.current.velocity_world_m_s(&self.config.current);
        self.state.current.advance(&self.config.current, self.dt_s);
        if let Err(error) =
            self.dynamics
                .rk4_step(&mut self.state.body, &wrench, &current_world, self.dt_s)
        {
            self.state.thrusters.clone_from(&self.thrusters_before);
            self.state.current = current_before;
            return Err(match error {
                SimError::NonFiniteState { what, .. } => SimError::NonFiniteState {
                    time_s: self.time_s(),
                    what,
                },
                other => other,
            });
        }
        self.diagnostics = StepDiagnostics {
            thrust_wrench_body: wrench,
            current_world_m_s: current_world,
        };
        self.state.time_ns += self.dt_ns;
        self.observe();
        Ok(())
    }

    fn observe(&mut self) {
        self.odometry.observe(
            &mut self.state.odometry,
            self.state.time_ns,
            &self.state.body,
        );
        self.sensors.observe(
            &mut self.state.sensors,
            self.state.time_ns,
            &self.state.body,
        );
    }

    /// The oldest IMU sample readable now and not yet popped.
    pub fn pop_imu(&mut self) -> Option<ImuReading> {
        self.state.sensors.imu.ready.pop_front()
    }

    /// The oldest pressure sample readable now and not yet popped.
    pub fn pop_pressure(&mut self) -> Option<PressureReading> {
        self.state.sensors.pressure.ready.pop_front()
    }

    /// The oldest DVL sample readable now and not yet popped.
    pub fn pop_dvl(&mut self) -> Option<DvlReading> {
        self.state.sensors.dvl.ready.pop_front()
    }

    /// The oldest odometry sample readable now and not yet popped (at most
    /// [`crate::odometry::READY_QUEUE_CAPACITY`] are kept).
    pub fn pop_odometry(&mut self) -> Option<Odometry> {
        self.state.odometry.ready.pop_front()
    }

    /// The newest odometry sample readable now (what a controller would hold as its latest
    /// input), popped or not.
    pub fn latest_odometry(&self) -> Option<&Odometry> {
        self.state.odometry.latest.as_ref()
    }

    /// A copy of the complete evolving state.
    pub fn snapshot(&self) -> SimSnapshot {
        self.state.clone()
    }

    /// Puts back a state from [`Self::snapshot`] of this simulator (or of one built from the
    /// same configuration). Clears the last-step diagnostics.
    pub fn restore(&mut self, snapshot: &SimSnapshot) -> Result<(), SimError> {
        if snapshot.thrusters.pwm_us.len() != self.motor_count() {
            return Err(SimError::MotorCount {
                what: "snapshot",
                expected: self.motor_count(),
                found: snapshot.thrusters.pwm_us.len(),
            });
        }
        self.state = snapshot.clone();
        self.diagnostics = StepDiagnostics::default();
        Ok(())
    }
}
