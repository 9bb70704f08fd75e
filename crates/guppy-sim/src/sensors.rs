//! The simulated IMU, pressure sensor and DVL, each switchable per vehicle file
//! (`imu.enabled`, `pressure.enabled`, `dvl.enabled`), sampled from the true state at their
//! own rates with noise, bias and latency, as the messages `sensor_msgs/Imu`,
//! `sensor_msgs/FluidPressure` and `geometry_msgs/TwistWithCovarianceStamped` carry them.
//! Figures and their sources: docs/sensors.md.
//!
//! - **IMU** (a MEMS AHRS without magnetometer): orientation world <- body with white noise
//!   and a constant roll and pitch bias (the accelerometers' alignment), and a heading that
//!   starts `heading_offset_rad` away from the world's and drifts at a constant rate (the
//!   gyro's residual bias integrated: no magnetometer corrects it); angular velocity with
//!   white noise and a constant bias. 100 Hz, 5 ms latency.
//! - **Pressure** (Bar30-class, MS5837-30BA at its finest oversampling): absolute pressure
//!   `surface_pressure_pa + rho g depth` with white noise of 20 Pa (2 mm of water); the
//!   surface is at world `z = surface_z_m`, so the depth is `surface_z_m - z`. 25 Hz (two
//!   conversions of about 18 ms), 40 ms latency.
//! - **DVL**: the velocity of the sensor in its own frame (`mounting` body <- DVL, at
//!   `lever_arm_m`), with white noise, 10 Hz, 50 ms latency, and each ping lost with
//!   probability `dropout_probability` (bottom lock lost).
//!
//! Each sensor draws from its own seeded stream, so turning one on changes no other's noise.

use std::collections::VecDeque;

use nalgebra::{UnitQuaternion, Vector3};

use crate::SimError;
use crate::dynamics::RigidBodyState;
use crate::rng::SplitMix64;
use crate::simulator::{MAX_SIM_SECONDS, MIN_SIM_RATE_HZ};
use crate::thrusters::seconds_to_ns;

/// Most samples a sensor keeps ready; older ones are dropped.
pub const SENSOR_QUEUE_CAPACITY: usize = 256;

/// The simulated IMU's settings (1-sigma figures).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSettings {
    /// Whether the IMU publishes. Default false.
    pub enabled: bool,
    /// Output rate (Hz). Default 100.
    pub rate_hz: f64,
    /// Delay from a sample's time to when it can be read (s). Default 0.005.
    pub latency_s: f64,
    /// White attitude noise about body x, y, z (rad). Default 0.05, 0.05, 0.1 deg.
    pub attitude_noise_rad: Vector3<f64>,
    /// Spread of the constant roll and pitch bias (rad). Default 0.1 deg.
    pub tilt_bias_sigma_rad: f64,
    /// The heading's offset from the world's at the start (rad). Default 0.3.
    pub heading_offset_rad: f64,
    /// Spread of the heading's constant drift rate (rad/s). Default 5 deg/h.
    pub heading_drift_sigma_rad_s: f64,
    /// White angular velocity noise per body axis (rad/s). Default 0.002.
    pub gyro_noise_rad_s: f64,
    /// Spread of the constant gyro bias per axis (rad/s). Default 0.05 deg/s.
    pub gyro_bias_sigma_rad_s: f64,
}

impl Default for ImuSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            rate_hz: 100.0,
            latency_s: 0.005,
            attitude_noise_rad: Vector3::new(0.05, 0.05, 0.1).map(f64::to_radians),
            tilt_bias_sigma_rad: 0.1_f64.to_radians(),
            heading_offset_rad: 0.3,
            heading_drift_sigma_rad_s: (5.0_f64 / 3600.0).to_radians(),
            gyro_noise_rad_s: 0.002,
            gyro_bias_sigma_rad_s: 0.05_f64.to_radians(),
        }
    }
}

/// The simulated pressure sensor's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureSettings {
    /// Whether it publishes. Default false.
    pub enabled: bool,
    /// Output rate (Hz). Default 25.
    pub rate_hz: f64,
    /// Latency (s). Default 0.04.
    pub latency_s: f64,
    /// White pressure noise (Pa, 1-sigma). Default 20 (2 mm of water).
    pub noise_pa: f64,
    /// Absolute pressure at the surface (Pa). Default 101325.
    pub surface_pressure_pa: f64,
    /// World z of the water's surface (m, ENU): the vehicle starts `surface_z_m` deep.
    /// Default 2.
    pub surface_z_m: f64,
}

impl Default for PressureSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            rate_hz: 25.0,
            latency_s: 0.04,
            noise_pa: 20.0,
            surface_pressure_pa: 101_325.0,
            surface_z_m: 2.0,
        }
    }
}

/// The simulated DVL's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DvlSettings {
    /// Whether it publishes. Default false.
    pub enabled: bool,
    /// Ping rate (Hz). Default 10.
    pub rate_hz: f64,
    /// Latency (s). Default 0.05.
    pub latency_s: f64,
    /// White velocity noise per axis (m/s). Default 0.005.
    pub noise_m_s: f64,
    /// Probability that a ping gives no velocity (bottom lock lost), in [0, 1]. Default 0.02.
    pub dropout_probability: f64,
    /// Mounting, body <- DVL. Default identity.
    pub mounting: UnitQuaternion<f64>,
    /// Position from the body origin, body FLU (m). Default zero.
    pub lever_arm_m: Vector3<f64>,
}

impl Default for DvlSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            rate_hz: 10.0,
            latency_s: 0.05,
            noise_m_s: 0.005,
            dropout_probability: 0.02,
            mounting: UnitQuaternion::identity(),
            lever_arm_m: Vector3::zeros(),
        }
    }
}

/// The three sensors' settings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorSettings {
    /// The IMU.
    pub imu: ImuSettings,
    /// The pressure sensor.
    pub pressure: PressureSettings,
    /// The DVL.
    pub dvl: DvlSettings,
}

impl SensorSettings {
    /// Checks the figures against a physics rate of `physics_rate_hz`.
    pub fn validate(&self, physics_rate_hz: f64) -> Result<(), SimError> {
        let timing = [
            ("imu", self.imu.rate_hz, self.imu.latency_s),
            ("pressure", self.pressure.rate_hz, self.pressure.latency_s),
            ("dvl", self.dvl.rate_hz, self.dvl.latency_s),
        ];
        for (sensor, rate, latency) in timing {
            if !(MIN_SIM_RATE_HZ..=physics_rate_hz).contains(&rate) {
                return Err(bad(
                    &format!("{sensor}.rate_hz"),
                    rate,
                    &format!("must be at least {MIN_SIM_RATE_HZ} and at most physics_rate_hz"),
                ));
            }
            if !(0.0..=MAX_SIM_SECONDS).contains(&latency) {
                return Err(bad(
                    &format!("{sensor}.latency_s"),
                    latency,
                    &format!("must be >= 0 and at most {MAX_SIM_SECONDS} s"),
                ));
            }
        }
        let i = &self.imu;
        let spreads = [
            ("imu.attitude_noise_rad", i.attitude_noise_rad.x),
            ("imu.attitude_noise_rad", i.attitude_noise_rad.y),
            ("imu.attitude_noise_rad", i.attitude_noise_rad.z),
            ("imu.tilt_bias_sigma_rad", i.tilt_bias_sigma_rad),
            ("imu.heading_drift_sigma_rad_s", i.heading_drift_sigma_rad_s),
            ("imu.gyro_noise_rad_s", i.gyro_noise_rad_s),
            ("imu.gyro_bias_sigma_rad_s", i.gyro_bias_sigma_rad_s),
            ("pressure.noise_pa", self.pressure.noise_pa),
            ("dvl.noise_m_s", self.dvl.noise_m_s),
        ];
        for (name, value) in spreads {
            if !(value.is_finite() && value >= 0.0) {
                return Err(bad(name, value, "must be finite and >= 0"));
            }
        }
        if !i.heading_offset_rad.is_finite() {
            return Err(bad(
                "imu.heading_offset_rad",
                i.heading_offset_rad,
                "must be finite",
            ));
        }
        let p = &self.pressure;
        if !(p.surface_pressure_pa.is_finite() && p.surface_pressure_pa > 0.0) {
            return Err(bad(
                "pressure.surface_pressure_pa",
                p.surface_pressure_pa,
                "must be > 0",
            ));
        }
        if !self.dvl.lever_arm_m.iter().all(|v| v.is_finite()) {
            return Err(bad(
                "dvl.lever_arm_m",
                self.dvl.lever_arm_m.amax(),
                "must be finite",
            ));
        }
        if !p.surface_z_m.is_finite() {
            return Err(bad("pressure.surface_z_m", p.surface_z_m, "must be finite"));
        }
        if !(0.0..=1.0).contains(&self.dvl.dropout_probability) {
            return Err(bad(
                "dvl.dropout_probability",
                self.dvl.dropout_probability,
                "must be in [0, 1]",
            ));
        }
        Ok(())
    }
}

fn bad(name: &str, value: f64, rule: &str) -> SimError {
    SimError::InvalidParameter {
        name: name.to_owned(),
        value: format!("{value:?}"),
        rule: rule.to_owned(),
    }
}

/// One IMU output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuReading {
    /// Time the measurement refers to (ns): the header stamp.
    pub stamp_ns: u64,
    /// Time from which it can be read (ns).
    pub available_ns: u64,
    /// Orientation world (the IMU's ENU, heading offset and drifting) <- body.
    pub orientation: UnitQuaternion<f64>,
    /// Angular velocity, body FLU (rad/s).
    pub angular_velocity: Vector3<f64>,
}

/// One pressure output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureReading {
    /// Header stamp (ns).
    pub stamp_ns: u64,
    /// Readable from (ns).
    pub available_ns: u64,
    /// Absolute pressure (Pa).
    pub pressure_pa: f64,
}

/// One DVL output (pings that lost bottom lock give none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DvlReading {
    /// Header stamp (ns).
    pub stamp_ns: u64,
    /// Readable from (ns).
    pub available_ns: u64,
    /// The sensor's velocity in its own frame (m/s).
    pub velocity: Vector3<f64>,
}

/// A sensor's sampling clock and its samples in flight and ready.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel<T> {
    next_sample_ns: u64,
    in_flight: VecDeque<(u64, T)>,
    /// Readable samples not yet popped, oldest first.
    pub ready: VecDeque<T>,
}

impl<T: Copy> Channel<T> {
    fn new() -> Self {
        Self {
            next_sample_ns: 0,
            in_flight: VecDeque::new(),
            ready: VecDeque::new(),
        }
    }

    /// Whether a sample is due at `now_ns` (and moves the clock on if so).
    fn due(&mut self, now_ns: u64, period_ns: u64) -> bool {
        if now_ns < self.next_sample_ns {
            return false;
        }
        while self.next_sample_ns <= now_ns {
            self.next_sample_ns += period_ns;
        }
        true
    }

    fn send(&mut self, available_ns: u64, sample: T) {
        self.in_flight.push_back((available_ns, sample));
    }

    fn release(&mut self, now_ns: u64) {
        while self.in_flight.front().is_some_and(|(at, _)| *at <= now_ns) {
            if let Some((_, sample)) = self.in_flight.pop_front() {
                if self.ready.len() == SENSOR_QUEUE_CAPACITY {
                    self.ready.pop_front();
                }
                self.ready.push_back(sample);
            }
        }
    }
}

/// The sensors' evolving state (part of a simulation snapshot).
#[derive(Clone, Debug, PartialEq)]
pub struct SensorsState {
    /// IMU samples.
    pub imu: Channel<ImuReading>,
    /// Pressure samples.
    pub pressure: Channel<PressureReading>,
    /// DVL samples.
    pub dvl: Channel<DvlReading>,
    tilt_bias_rad: Vector3<f64>,
    heading_drift_rad_s: f64,
    gyro_bias_rad_s: Vector3<f64>,
    imu_rng: SplitMix64,
    pressure_rng: SplitMix64,
    dvl_rng: SplitMix64,
}

/// The three sensors' constants.
#[derive(Clone, Debug)]
pub struct Sensors {
    settings: SensorSettings,
    periods_ns: [u64; 3],
    latencies_ns: [u64; 3],
    water_density: f64,
    gravity: f64,
}

impl Sensors {
    /// Sensors with `settings` (validated by the caller) in water of `water_density`
    /// (kg/m^3) under `gravity` (m/s^2).
    pub fn new(settings: &SensorSettings, water_density: f64, gravity: f64) -> Self {
        let period = |rate: f64| seconds_to_ns(1.0 / rate).max(1);
        Self {
            settings: *settings,
            periods_ns: [
                period(settings.imu.rate_hz),
                period(settings.pressure.rate_hz),
                period(settings.dvl.rate_hz),
            ],
            latencies_ns: [
                seconds_to_ns(settings.imu.latency_s),
                seconds_to_ns(settings.pressure.latency_s),
                seconds_to_ns(settings.dvl.latency_s),
            ],
            water_density,
            gravity,
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &SensorSettings {
        &self.settings
    }

    /// A fresh state: the biases drawn from `imu_rng`, the first samples at time 0.
    pub fn initial_state(
        &self,
        mut imu_rng: SplitMix64,
        pressure_rng: SplitMix64,
        dvl_rng: SplitMix64,
    ) -> SensorsState {
        let i = &self.settings.imu;
        let tilt_bias_rad = Vector3::new(
            i.tilt_bias_sigma_rad * imu_rng.gaussian(),
            i.tilt_bias_sigma_rad * imu_rng.gaussian(),
            0.0,
        );
        let heading_drift_rad_s = i.heading_drift_sigma_rad_s * imu_rng.gaussian();
        let gyro_bias_rad_s = Vector3::from_fn(|_, _| i.gyro_bias_sigma_rad_s * imu_rng.gaussian());
        SensorsState {
            imu: Channel::new(),
            pressure: Channel::new(),
            dvl: Channel::new(),
            tilt_bias_rad,
            heading_drift_rad_s,
            gyro_bias_rad_s,
            imu_rng,
            pressure_rng,
            dvl_rng,
        }
    }

    /// Called with the true state at `now_ns`: takes the samples that are due and releases
    /// those whose latency has passed.
    pub fn observe(&self, state: &mut SensorsState, now_ns: u64, truth: &RigidBodyState) {
        let s = &self.settings;
        if s.imu.enabled && state.imu.due(now_ns, self.periods_ns[0]) {
            let reading = self.imu(state, now_ns, truth);
            state.imu.send(reading.available_ns, reading);
        }
        if s.pressure.enabled && state.pressure.due(now_ns, self.periods_ns[1]) {
            let reading = self.pressure(state, now_ns, truth);
            state.pressure.send(reading.available_ns, reading);
        }
        if s.dvl.enabled && state.dvl.due(now_ns, self.periods_ns[2]) {
            let lost = state.dvl_rng.uniform(0.0, 1.0) < s.dvl.dropout_probability;
            let reading = self.dvl(state, now_ns, truth);
            if !lost {
                state.dvl.send(reading.available_ns, reading);
            }
        }
        state.imu.release(now_ns);
        state.pressure.release(now_ns);
        state.dvl.release(now_ns);
    }

    fn imu(&self, state: &mut SensorsState, now_ns: u64, truth: &RigidBodyState) -> ImuReading {
        let i = &self.settings.imu;
        let rng = &mut state.imu_rng;
        let noise = Vector3::from_fn(|k, _| i.attitude_noise_rad[k] * rng.gaussian());
        let t = now_ns as f64 * 1e-9;
        let heading = i.heading_offset_rad + state.heading_drift_rad_s * t;
        let world = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading);
        let orientation = world
            * truth.orientation
            * UnitQuaternion::from_scaled_axis(state.tilt_bias_rad + noise);
        let gyro_noise = Vector3::from_fn(|_, _| i.gyro_noise_rad_s * rng.gaussian());
        let rate = truth.twist_body.fixed_rows::<3>(3).into_owned();
        ImuReading {
            stamp_ns: now_ns,
            available_ns: now_ns + self.latencies_ns[0],
            orientation,
            angular_velocity: rate + state.gyro_bias_rad_s + gyro_noise,
        }
    }

    fn pressure(
        &self,
        state: &mut SensorsState,
        now_ns: u64,
        truth: &RigidBodyState,
    ) -> PressureReading {
        let p = &self.settings.pressure;
        let depth = p.surface_z_m - truth.position_world_m.z;
        let noise = p.noise_pa * state.pressure_rng.gaussian();
        PressureReading {
            stamp_ns: now_ns,
            available_ns: now_ns + self.latencies_ns[1],
            pressure_pa: p.surface_pressure_pa + self.water_density * self.gravity * depth + noise,
        }
    }

    fn dvl(&self, state: &mut SensorsState, now_ns: u64, truth: &RigidBodyState) -> DvlReading {
        let d = &self.settings.dvl;
        let linear = truth.twist_body.fixed_rows::<3>(0).into_owned();
        let omega = truth.twist_body.fixed_rows::<3>(3).into_owned();
        // Its own velocity, in its own frame: the inverse of what the node undoes.
        let at_sensor = linear + omega.cross(&d.lever_arm_m);
        let rng = &mut state.dvl_rng;
        let noise = Vector3::from_fn(|_, _| d.noise_m_s * rng.gaussian());
        DvlReading {
            stamp_ns: now_ns,
            available_ns: now_ns + self.latencies_ns[2],
            velocity: d.mounting.inverse() * at_sensor + noise,
        }
    }
}
