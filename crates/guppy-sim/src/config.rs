//! Simulated-vehicle files: ROS 2 params YAML for the node [`SIM_NODE_NAME`] (`guppy_sim`),
//! read through guppy-config's generic YAML -> [`ParamMap`] reader, so that a later ROS node
//! playing the vehicle takes the same file as its parameters.
//!
//! ## Parameters
//! Frames: body FLU (x forward, y left, z up) from the body origin; world ENU. SI units except
//! the motor angles (degrees). Matrices row-major.
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | `robot_mass` | double | required | mass (kg) |
//! | `robot_volume` | double | required | displaced volume (m^3) |
//! | `water_density` | double | 1000 | kg/m^3 |
//! | `gravity` | double | 9.80665 | m/s^2 |
//! | `inertia` | 3 or 9 doubles | required | about the centre of gravity (kg m^2): `[Ixx, Iyy, Izz]` or the full 3 x 3 tensor |
//! | `center_of_gravity` | 3 doubles | 0 | m from the body origin |
//! | `center_of_buoyancy` | 3 doubles | 0 | m from the body origin |
//! | `added_mass` | 6 or 36 doubles | 0 | M_A, positive magnitudes: the diagonal or the full 6 x 6 |
//! | `linear_damping` | 6 or 36 doubles | 0 | D_lin, positive magnitudes |
//! | `quadratic_damping` | 6 doubles | 0 | diagonal of D_quad, positive magnitudes |
//! | `motor_positions` | 5 N doubles | required | x, y, z (m), phi, theta (deg) per motor, as in the controller's params |
//! | `thrusters.supply_voltage_v` | double | 16 | V |
//! | `thrusters.time_constant_s` | double | 0.1 | s, first-order lag |
//! | `thrusters.pwm_rate_hz` | double | 50 | Hz, the board's PWM updates (`pwm_output: board`) |
//! | `thrusters.frame_timeout_s` | double | 0.5 | s |
//! | `thrusters.pwm_output` | string | `board` | what puts out the ESCs' pulses: `board` (the thruster board, exact pulses at `pwm_rate_hz`) or `pca9685` (rounded to the chip's 12-bit counts, about 4.88 us at 50 Hz, updated at the chip's actual frequency; `pwm_rate_hz` is then not used) |
//! | `thrusters.pca9685_frequency_hz` | double | 50 | Hz asked of the PCA9685: > 0, at most 400, within the prescale's reach (3 to 255) from the oscillator; checked whichever output is chosen |
//! | `thrusters.pca9685_oscillator_hz` | double | 25000000 | the PCA9685's oscillator (Hz), > 0 and at most 50 MHz |
//! | `thrusters.faults` | 3 K doubles | none | per fault: motor index, time (s), thrust fraction left in [0, 1] (0: dead); the controller is not told |
//! | `current.velocity_m_s` | 3 doubles | 0 | world ENU (m/s) |
//! | `current.variation_sigma_m_s` | 3 doubles | 0 | Gauss-Markov spread per world axis (m/s) |
//! | `current.variation_time_constant_s` | double | 30 | s |
//! | `odometry.rate_hz` | double | 50 | Hz |
//! | `odometry.latency_s` | double | 0.02 | s |
//! | `odometry.position_noise_m` | 3 doubles | 0.01 | world x, y, z (m) |
//! | `odometry.position_drift_sigma_m` | double | 0.02 | m |
//! | `odometry.position_drift_time_constant_s` | double | 60 | s |
//! | `odometry.attitude_noise_rad` | 3 doubles | 0.1, 0.1, 0.3 deg | roll, pitch, yaw (rad) |
//! | `odometry.linear_velocity_noise_m_s` | 3 doubles | 0.01 | body (m/s) |
//! | `odometry.angular_velocity_noise_rad_s` | 3 doubles | 0.002 | body (rad/s) |
//! | `imu.enabled` | bool | false | publish the simulated IMU (crates/guppy-sim/src/sensors.rs) |
//! | `imu.rate_hz`, `imu.latency_s` | double | 100, 0.005 | Hz, s |
//! | `imu.attitude_noise_rad` | 3 doubles | 0.05, 0.05, 0.1 deg | white, about body x, y, z (rad) |
//! | `imu.tilt_bias_sigma_rad` | double | 0.1 deg | spread of the constant roll and pitch bias (rad) |
//! | `imu.heading_offset_rad` | double | 0.3 | the IMU's heading at the start minus the world's (rad) |
//! | `imu.heading_drift_sigma_rad_s` | double | 5 deg/h | spread of the constant heading drift (rad/s) |
//! | `imu.gyro_noise_rad_s`, `imu.gyro_bias_sigma_rad_s` | double | 0.002, 0.05 deg/s | white and constant bias spread per axis (rad/s) |
//! | `pressure.enabled` | bool | false | publish the simulated pressure sensor |
//! | `pressure.rate_hz`, `pressure.latency_s` | double | 25, 0.04 | Hz, s |
//! | `pressure.noise_pa` | double | 20 | white, Pa (2 mm of water) |
//! | `pressure.surface_pressure_pa` | double | 101325 | absolute, Pa |
//! | `pressure.surface_z_m` | double | 2 | world z of the surface (m): the start depth |
//! | `dvl.enabled` | bool | false | publish the simulated DVL |
//! | `dvl.rate_hz`, `dvl.latency_s` | double | 10, 0.05 | Hz, s |
//! | `dvl.noise_m_s` | double | 0.005 | white, per axis of the DVL's frame (m/s) |
//! | `dvl.dropout_probability` | double | 0.02 | probability a ping gives no velocity |
//! | `dvl.mounting_rpy_deg` | 3 doubles | 0 | body <- DVL as roll, pitch, yaw (deg) |
//! | `dvl.lever_arm_m` | 3 doubles | 0 | the DVL's position from the body origin, body FLU (m) |
//! | `physics_rate_hz` | integer | 1000 | RK4 steps per second, 1000 to 100000, dividing 10^9 |
//! | `seed` | integer | 0 | >= 0 |
//!
//! An integer is accepted where a double is expected. Unknown names are warnings, not errors.

use std::collections::BTreeSet;
use std::fmt;
use std::path::Path;

use guppy_config::read_param_map;
use guppy_config::{ParamMap, ParamValue};
use guppy_control::geometry::MotorPose;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::SimError;
use crate::current::CurrentSettings;
use crate::model::{STANDARD_GRAVITY_M_S2, VehicleModel};
use crate::odometry::OdometrySettings;
use crate::sensors::{DvlSettings, ImuSettings, PressureSettings, SensorSettings};
use crate::simulator::{DEFAULT_PHYSICS_RATE_HZ, SimConfig};
use crate::thrusters::{PwmOutput, ThrusterFault, ThrusterSettings};

/// The node name simulated-vehicle files file their parameters under.
pub const SIM_NODE_NAME: &str = "guppy_sim";

/// Something usable but suspicious in a simulated-vehicle file.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SimWarning {
    /// A parameter the simulator does not know (probably a typo); ignored.
    UnknownParameter {
        /// Its name.
        name: String,
    },
    /// The centre of buoyancy is not above the centre of gravity: the vehicle does not right
    /// itself.
    NotSelfRighting {
        /// Height of the centre of buoyancy above the centre of gravity (m, body z).
        height_m: f64,
    },
}

impl fmt::Display for SimWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownParameter { name } => {
                write!(f, "unknown parameter {name} (ignored; a typo?)")
            }
            Self::NotSelfRighting { height_m } => write!(
                f,
                "center_of_buoyancy is {height_m} m above center_of_gravity: a vehicle rights \
                 itself only with it above (z up)"
            ),
        }
    }
}

/// A simulated-vehicle file read.
#[derive(Clone, Debug)]
pub struct LoadedSimConfig {
    /// The configuration (validated).
    pub config: SimConfig,
    /// What looked wrong but was usable.
    pub warnings: Vec<SimWarning>,
    /// The parameters as read.
    pub map: ParamMap,
}

/// Reads and validates the simulated-vehicle file at `path`.
pub fn load_sim_file(path: impl AsRef<Path>) -> Result<LoadedSimConfig, SimError> {
    let path = path.as_ref();
    let text = guppy_config::read_yaml_file(path)?;
    parse_sim_str(&text, &path.display().to_string())
}

/// Parses and validates simulated-vehicle file `text`; `source_name` prefixes errors.
pub fn parse_sim_str(text: &str, source_name: &str) -> Result<LoadedSimConfig, SimError> {
    let map = read_param_map(text, SIM_NODE_NAME, source_name)?;
    let (config, warnings) = SimConfig::from_param_map(&map, source_name)?;
    Ok(LoadedSimConfig {
        config,
        warnings,
        map,
    })
}

impl SimConfig {
    /// Reads the parameters of [`crate::config`]'s table from `map` and validates them.
    /// `source_name` prefixes errors about missing or mistyped parameters.
    pub fn from_param_map(
        map: &ParamMap,
        source_name: &str,
    ) -> Result<(Self, Vec<SimWarning>), SimError> {
        let mut reader = Reader {
            map,
            source_name,
            used: BTreeSet::new(),
        };
        let config = read_config(&mut reader)?;
        config.validate()?;
        let mut warnings: Vec<SimWarning> = map
            .names()
            .filter(|name| !reader.used.contains(name))
            .map(|name| SimWarning::UnknownParameter {
                name: name.to_owned(),
            })
            .collect();
        let height = config.vehicle.center_of_buoyancy_m.z - config.vehicle.center_of_gravity_m.z;
        if height <= 0.0 {
            warnings.push(SimWarning::NotSelfRighting { height_m: height });
        }
        Ok((config, warnings))
    }
}

fn read_config(r: &mut Reader<'_>) -> Result<SimConfig, SimError> {
    // Read in this order so that the first fault reported is the same as before the split.
    let vehicle = read_vehicle(r)?;
    let thrusters = read_thrusters(r)?;
    let thruster_faults = read_faults(r)?;
    let current = read_current(r)?;
    let odometry = read_odometry(r)?;
    let sensors = read_sensors(r)?;
    let (physics_rate_hz, seed) = read_counts(r)?;
    Ok(SimConfig {
        vehicle,
        thrusters,
        thruster_faults,
        current,
        odometry,
        sensors,
        physics_rate_hz,
        seed,
    })
}

/// The IMU, pressure sensor and DVL, defaults where absent.
fn read_sensors(r: &mut Reader<'_>) -> Result<SensorSettings, SimError> {
    let (i, p, d) = (
        ImuSettings::default(),
        PressureSettings::default(),
        DvlSettings::default(),
    );
    let imu = ImuSettings {
        enabled: r.boolean("imu.enabled")?.unwrap_or(i.enabled),
        rate_hz: r.double("imu.rate_hz")?.unwrap_or(i.rate_hz),
        latency_s: r.double("imu.latency_s")?.unwrap_or(i.latency_s),
        attitude_noise_rad: r
            .vector3("imu.attitude_noise_rad")?
            .unwrap_or(i.attitude_noise_rad),
        tilt_bias_sigma_rad: r
            .double("imu.tilt_bias_sigma_rad")?
            .unwrap_or(i.tilt_bias_sigma_rad),
        heading_offset_rad: r
            .double("imu.heading_offset_rad")?
            .unwrap_or(i.heading_offset_rad),
        heading_drift_sigma_rad_s: r
            .double("imu.heading_drift_sigma_rad_s")?
            .unwrap_or(i.heading_drift_sigma_rad_s),
        gyro_noise_rad_s: r
            .double("imu.gyro_noise_rad_s")?
            .unwrap_or(i.gyro_noise_rad_s),
        gyro_bias_sigma_rad_s: r
            .double("imu.gyro_bias_sigma_rad_s")?
            .unwrap_or(i.gyro_bias_sigma_rad_s),
    };
    let pressure = PressureSettings {
        enabled: r.boolean("pressure.enabled")?.unwrap_or(p.enabled),
        rate_hz: r.double("pressure.rate_hz")?.unwrap_or(p.rate_hz),
        latency_s: r.double("pressure.latency_s")?.unwrap_or(p.latency_s),
        noise_pa: r.double("pressure.noise_pa")?.unwrap_or(p.noise_pa),
        surface_pressure_pa: r
            .double("pressure.surface_pressure_pa")?
            .unwrap_or(p.surface_pressure_pa),
        surface_z_m: r.double("pressure.surface_z_m")?.unwrap_or(p.surface_z_m),
    };
    let mounting = r.vector3("dvl.mounting_rpy_deg")?.map(|rpy| {
        let rpy = rpy.map(f64::to_radians);
        nalgebra::UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z)
    });
    let dvl = DvlSettings {
        enabled: r.boolean("dvl.enabled")?.unwrap_or(d.enabled),
        rate_hz: r.double("dvl.rate_hz")?.unwrap_or(d.rate_hz),
        latency_s: r.double("dvl.latency_s")?.unwrap_or(d.latency_s),
        noise_m_s: r.double("dvl.noise_m_s")?.unwrap_or(d.noise_m_s),
        dropout_probability: r
            .double("dvl.dropout_probability")?
            .unwrap_or(d.dropout_probability),
        mounting: mounting.unwrap_or(d.mounting),
        lever_arm_m: r.vector3("dvl.lever_arm_m")?.unwrap_or(d.lever_arm_m),
    };
    Ok(SensorSettings { imu, pressure, dvl })
}

/// The rigid body, hydrostatics, hydrodynamics and motor poses (SI units, body frame FLU).
fn read_vehicle(r: &mut Reader<'_>) -> Result<VehicleModel, SimError> {
    let inertia = match r.list("inertia", &[3, 9], "kg m^2")? {
        Some(values) if values.len() == 3 => {
            Matrix3::from_diagonal(&Vector3::from_column_slice(&values))
        }
        Some(values) => Matrix3::from_row_slice(&values),
        None => {
            return Err(r.missing(
                "inertia",
                "the inertia tensor about the centre of gravity, kg m^2",
            ));
        }
    };
    let poses = r
        .list("motor_positions", &[], "5 per motor")?
        .ok_or_else(|| r.missing("motor_positions", "x, y, z (m), phi, theta (deg) per motor"))?;
    if poses.len() % 5 != 0 || poses.is_empty() {
        return Err(r.type_error(
            "motor_positions",
            format!("a list of {} doubles", poses.len()),
            "5 doubles per motor (x, y, z, phi, theta)",
        ));
    }
    Ok(VehicleModel {
        mass_kg: r
            .double("robot_mass")?
            .ok_or_else(|| r.missing("robot_mass", "mass, kg"))?,
        volume_m3: r
            .double("robot_volume")?
            .ok_or_else(|| r.missing("robot_volume", "displaced volume, m^3"))?,
        water_density_kg_m3: r.double("water_density")?.unwrap_or(1000.0),
        gravity_m_s2: r.double("gravity")?.unwrap_or(STANDARD_GRAVITY_M_S2),
        inertia_cg_kg_m2: inertia,
        center_of_gravity_m: r.vector3("center_of_gravity")?.unwrap_or_default(),
        center_of_buoyancy_m: r.vector3("center_of_buoyancy")?.unwrap_or_default(),
        added_mass: r.matrix6("added_mass")?.unwrap_or_default(),
        linear_damping: r.matrix6("linear_damping")?.unwrap_or_default(),
        quadratic_damping: r
            .list("quadratic_damping", &[6], "per axis")?
            .map(|v| Vector6::from_column_slice(&v))
            .unwrap_or_default(),
        motor_poses: poses
            .chunks_exact(5)
            .map(|row| MotorPose::from_row([row[0], row[1], row[2], row[3], row[4]]))
            .collect(),
    })
}

/// The thruster model's settings, defaults where absent.
fn read_thrusters(r: &mut Reader<'_>) -> Result<ThrusterSettings, SimError> {
    let t = ThrusterSettings::default();
    Ok(ThrusterSettings {
        supply_voltage_v: r
            .double("thrusters.supply_voltage_v")?
            .unwrap_or(t.supply_voltage_v),
        time_constant_s: r
            .double("thrusters.time_constant_s")?
            .unwrap_or(t.time_constant_s),
        pwm_rate_hz: r.double("thrusters.pwm_rate_hz")?.unwrap_or(t.pwm_rate_hz),
        frame_timeout_s: r
            .double("thrusters.frame_timeout_s")?
            .unwrap_or(t.frame_timeout_s),
        pwm_output: read_pwm_output(r)?.unwrap_or(t.pwm_output),
        pca9685_frequency_hz: r
            .double("thrusters.pca9685_frequency_hz")?
            .unwrap_or(t.pca9685_frequency_hz),
        pca9685_oscillator_hz: r
            .double("thrusters.pca9685_oscillator_hz")?
            .unwrap_or(t.pca9685_oscillator_hz),
    })
}

/// `thrusters.pwm_output`: `board` or `pca9685`; `None` when absent.
fn read_pwm_output(r: &mut Reader<'_>) -> Result<Option<PwmOutput>, SimError> {
    const NAME: &str = "thrusters.pwm_output";
    let Some(value) = r.get(NAME) else {
        return Ok(None);
    };
    let names: Vec<&str> = PwmOutput::ALL.iter().map(|o| o.name()).collect();
    let rule = format!("must be one of {}", names.join(", "));
    match value {
        ParamValue::String(name) => {
            PwmOutput::from_name(name)
                .map(Some)
                .ok_or_else(|| SimError::InvalidParameter {
                    name: NAME.to_owned(),
                    value: format!("{name:?}"),
                    rule,
                })
        }
        other => Err(r.type_error(
            NAME,
            other.to_string(),
            &format!("a string ({})", names.join(" or ")),
        )),
    }
}

/// The scheduled thruster faults: `thrusters.faults`, three numbers per fault (motor index,
/// time in s, thrust fraction left); none when absent. The vehicle's checks follow.
fn read_faults(r: &mut Reader<'_>) -> Result<Vec<ThrusterFault>, SimError> {
    const NAME: &str = "thrusters.faults";
    let Some(values) = r.list(NAME, &[], "3 per fault: motor, time s, thrust fraction")? else {
        return Ok(Vec::new());
    };
    if values.len() % 3 != 0 {
        return Err(r.type_error(
            NAME,
            format!("a list of {} numbers", values.len()),
            "3 numbers per fault (motor, time s, thrust fraction)",
        ));
    }
    values
        .chunks_exact(3)
        .map(|fault| {
            let motor = fault[0];
            // A motor index is a whole number (the list reads every entry as a double).
            if !(motor >= 0.0 && motor.fract() == 0.0 && motor <= 1e6) {
                return Err(r.type_error(NAME, format!("{fault:?}"), "a motor index first"));
            }
            Ok(ThrusterFault {
                motor: motor as usize,
                at_s: fault[1],
                thrust_fraction: fault[2],
            })
        })
        .collect()
}

/// The water current (world ENU, m/s), defaults where absent.
fn read_current(r: &mut Reader<'_>) -> Result<CurrentSettings, SimError> {
    let c = CurrentSettings::default();
    Ok(CurrentSettings {
        velocity_world_m_s: r
            .vector3("current.velocity_m_s")?
            .unwrap_or(c.velocity_world_m_s),
        variation_sigma_m_s: r
            .vector3("current.variation_sigma_m_s")?
            .unwrap_or(c.variation_sigma_m_s),
        variation_time_constant_s: r
            .double("current.variation_time_constant_s")?
            .unwrap_or(c.variation_time_constant_s),
    })
}

/// The odometry sensor's rate, latency and noise, defaults where absent.
fn read_odometry(r: &mut Reader<'_>) -> Result<OdometrySettings, SimError> {
    let o = OdometrySettings::default();
    Ok(OdometrySettings {
        rate_hz: r.double("odometry.rate_hz")?.unwrap_or(o.rate_hz),
        latency_s: r.double("odometry.latency_s")?.unwrap_or(o.latency_s),
        position_noise_m: r
            .vector3("odometry.position_noise_m")?
            .unwrap_or(o.position_noise_m),
        position_drift_sigma_m: r
            .double("odometry.position_drift_sigma_m")?
            .unwrap_or(o.position_drift_sigma_m),
        position_drift_time_constant_s: r
            .double("odometry.position_drift_time_constant_s")?
            .unwrap_or(o.position_drift_time_constant_s),
        attitude_noise_rad: r
            .vector3("odometry.attitude_noise_rad")?
            .unwrap_or(o.attitude_noise_rad),
        linear_velocity_noise_m_s: r
            .vector3("odometry.linear_velocity_noise_m_s")?
            .unwrap_or(o.linear_velocity_noise_m_s),
        angular_velocity_noise_rad_s: r
            .vector3("odometry.angular_velocity_noise_rad_s")?
            .unwrap_or(o.angular_velocity_noise_rad_s),
    })
}

/// The physics rate (steps per second) and the seed.
fn read_counts(r: &mut Reader<'_>) -> Result<(u32, u64), SimError> {
    let physics_rate_hz = match r.integer("physics_rate_hz")? {
        None => DEFAULT_PHYSICS_RATE_HZ,
        Some(rate) => u32::try_from(rate).map_err(|_| SimError::InvalidParameter {
            name: "physics_rate_hz".to_owned(),
            value: rate.to_string(),
            rule: "must be a positive number of steps per second".to_owned(),
        })?,
    };
    let seed = match r.integer("seed")? {
        None => 0,
        Some(seed) => u64::try_from(seed).map_err(|_| SimError::InvalidParameter {
            name: "seed".to_owned(),
            value: seed.to_string(),
            rule: "must be >= 0".to_owned(),
        })?,
    };
    Ok((physics_rate_hz, seed))
}

/// Typed access to a [`ParamMap`] that remembers which names were read.
struct Reader<'a> {
    map: &'a ParamMap,
    source_name: &'a str,
    used: BTreeSet<&'a str>,
}

impl<'a> Reader<'a> {
    fn get(&mut self, name: &'static str) -> Option<&'a ParamValue> {
        self.used.insert(name);
        self.map.get(name)
    }

    fn missing(&self, name: &'static str, what: &'static str) -> SimError {
        SimError::MissingParameter {
            source_name: self.source_name.to_owned(),
            name,
            what,
        }
    }

    fn type_error(&self, name: &str, value: String, expected: &str) -> SimError {
        SimError::ParameterType {
            source_name: self.source_name.to_owned(),
            name: name.to_owned(),
            value,
            expected: expected.to_owned(),
        }
    }

    fn double(&mut self, name: &'static str) -> Result<Option<f64>, SimError> {
        match self.get(name) {
            None => Ok(None),
            Some(value) => value
                .as_f64()
                .map(Some)
                .ok_or_else(|| self.type_error(name, value.to_string(), "a double")),
        }
    }

    fn boolean(&mut self, name: &'static str) -> Result<Option<bool>, SimError> {
        match self.get(name) {
            None => Ok(None),
            Some(ParamValue::Bool(value)) => Ok(Some(*value)),
            Some(value) => Err(self.type_error(name, value.to_string(), "true or false")),
        }
    }

    fn integer(&mut self, name: &'static str) -> Result<Option<i64>, SimError> {
        match self.get(name) {
            None => Ok(None),
            Some(value) => value
                .as_i64()
                .map(Some)
                .ok_or_else(|| self.type_error(name, value.to_string(), "an integer")),
        }
    }

    /// A list of doubles whose length is one of `lengths` (any length when empty).
    fn list(
        &mut self,
        name: &'static str,
        lengths: &[usize],
        what: &str,
    ) -> Result<Option<Vec<f64>>, SimError> {
        let Some(value) = self.get(name) else {
            return Ok(None);
        };
        let expected = || {
            let lengths: Vec<String> = lengths.iter().map(usize::to_string).collect();
            if lengths.is_empty() {
                format!("a list of doubles ({what})")
            } else {
                format!("a list of {} doubles ({what})", lengths.join(" or "))
            }
        };
        let values = value
            .as_f64_list()
            .ok_or_else(|| self.type_error(name, value.to_string(), &expected()))?;
        if !lengths.is_empty() && !lengths.contains(&values.len()) {
            return Err(self.type_error(name, value.to_string(), &expected()));
        }
        Ok(Some(values))
    }

    fn vector3(&mut self, name: &'static str) -> Result<Option<Vector3<f64>>, SimError> {
        Ok(self
            .list(name, &[3], "x, y, z")?
            .map(|v| Vector3::from_column_slice(&v)))
    }

    /// 6 values: a diagonal; 36: a full matrix, row-major.
    fn matrix6(&mut self, name: &'static str) -> Result<Option<Matrix6<f64>>, SimError> {
        Ok(self
            .list(
                name,
                &[6, 36],
                "a diagonal over u, v, w, p, q, r, or a 6 x 6 row-major",
            )?
            .map(|values| {
                if values.len() == 6 {
                    Matrix6::from_diagonal(&Vector6::from_column_slice(&values))
                } else {
                    Matrix6::from_row_slice(&values)
                }
            }))
    }
}
