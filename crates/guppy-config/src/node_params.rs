//! The node's own parameters ([`NodeParams`], declared once in [`NODE`]): the watchdogs, the
//! topics and the thruster interface's settings. They live here, below both the node and the
//! simulator, so that the simulator's closed loop runs with the node's defaults from the same
//! declaration ([`NodeParams::supervisor_settings`], [`NodeParams::t200_config`]).
//!
//! They sit in the same `ros__parameters` block as the controller's; the controller's
//! "unknown parameter" warnings for them are dropped ([`without_node_parameters`]).

use std::time::Duration;

use guppy_can::T200Config;
use guppy_control::VehicleState;
use guppy_control::params::spec::{Length, Limits, Spec, Value};
use guppy_control::sources::{OdometryLoss, SensorSettings};
use guppy_control::supervisor::{SupervisorSettings, seconds_to_ns};
use nalgebra::{UnitQuaternion, Vector3};

use crate::{ParamMap, ParamValue, ReadWarning};

/// A node parameter that breaks its rule.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NodeParamError {
    /// The value is not allowed.
    #[error("{name} = {value} is invalid: {rule}")]
    Invalid {
        /// Parameter name.
        name: String,
        /// The value given.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// The motor count has no CAN throttle ids.
    #[error("{motors} motors: {reason}")]
    MotorCount {
        /// The number of motors asked for.
        motors: usize,
        /// Why there are no ids for them.
        reason: String,
    },
}

/// Default `cmd_timeout` (s).
pub const DEFAULT_CMD_TIMEOUT_S: f64 = 0.5;
/// Default `odom_timeout` (s).
pub const DEFAULT_ODOM_TIMEOUT_S: f64 = 0.25;
pub use guppy_msgs::topics::{
    DEFAULT_DVL_TOPIC, DEFAULT_IMU_TOPIC, DEFAULT_ODOM_TOPIC, DEFAULT_PRESSURE_TOPIC,
};
/// Default `imu_timeout` (s): a few samples of a 100 Hz IMU.
pub const DEFAULT_IMU_TIMEOUT_S: f64 = 0.1;
/// Default `pressure_timeout` (s).
pub const DEFAULT_PRESSURE_TIMEOUT_S: f64 = 0.25;
/// Default `dvl_timeout` (s): a few pings of a 5-10 Hz DVL.
pub const DEFAULT_DVL_TIMEOUT_S: f64 = 0.5;
/// Default `surface_pressure` (Pa): the standard atmosphere.
pub const DEFAULT_SURFACE_PRESSURE_PA: f64 = 101_325.0;
/// `odom_loss`'s choices, in [`OdometryLoss`] order.
const ODOM_LOSS_NAMES: &[&str] = &["DEGRADE", "ZERO_THRUST"];
/// Default `sim_publish_hz`.
pub const DEFAULT_SIM_PUBLISH_HZ: f64 = 100.0;
/// Default `can_interface`.
pub const DEFAULT_CAN_INTERFACE: &str = "can0";

/// The range any `*_hz` parameter accepts (Hz), the project's one rate range.
pub use guppy_control::{MAX_RATE_HZ, MIN_RATE_HZ};
/// Longest timeout, s.
const MAX_TIMEOUT_S: f64 = 3600.0;

const RATE: Limits = Limits::between(MIN_RATE_HZ, MAX_RATE_HZ);
const RATE_WHY: &str = "a rate in Hz";
const TIMEOUT_WHY: &str = "a number of seconds";

/// The State names in value order (0..6): `initial_state`'s choices (a test checks them
/// against [`VehicleState::ALL`]).
const STATE_NAMES: &[&str] = &[
    "STARTUP", "HOLDING", "NAV", "TASK", "TELEOP", "DISABLED", "FAULT",
];

fn set_odom_loss(params: &mut NodeParams, name: &str) -> bool {
    let loss = match name.to_ascii_uppercase().as_str() {
        "DEGRADE" => OdometryLoss::Degrade,
        "ZERO_THRUST" => OdometryLoss::ZeroThrust,
        _ => return false,
    };
    params.odom_loss = loss;
    true
}

fn odom_loss_name(params: &NodeParams) -> &'static str {
    match params.odom_loss {
        OdometryLoss::Degrade => ODOM_LOSS_NAMES[0],
        OdometryLoss::ZeroThrust => ODOM_LOSS_NAMES[1],
    }
}

fn set_state(params: &mut NodeParams, name: &str) -> bool {
    VehicleState::from_name(name)
        .map(|state| params.initial_state = state)
        .is_some()
}

guppy_control::parameter_table! {
    /// The node's own parameters (not the controller's), declared once.
    pub const NODE: [Spec<NodeParams>];

    CMD_TIMEOUT = "cmd_timeout" {
        description: "A /cmd_vel older than this is a zero command, so the vehicle holds",
        unit: "s",
        runtime: true,
        why: TIMEOUT_WHY,
        value: Value::Real {
            get: |p| p.cmd_timeout_s,
            set: |p, v| p.cmd_timeout_s = v,
            default: DEFAULT_CMD_TIMEOUT_S,
            limits: Limits::positive_up_to(MAX_TIMEOUT_S),
        },
        rule: None,
    },
    ODOM_TIMEOUT = "odom_timeout" {
        description: "Odometry older than this is stale: zero thrust and ERROR diagnostics until fresh odometry returns, unless a fresh IMU keeps attitude, heading and depth (odom_loss)",
        unit: "s",
        runtime: true,
        why: TIMEOUT_WHY,
        value: Value::Real {
            get: |p| p.odom_timeout_s,
            set: |p, v| p.odom_timeout_s = v,
            default: DEFAULT_ODOM_TIMEOUT_S,
            limits: Limits::positive_up_to(MAX_TIMEOUT_S),
        },
        rule: None,
    },
    SIM_PUBLISH_HZ = "sim_publish_hz" {
        description: "Keep-alive rate of the motor-force and wrench topics (they also go out right after each new cmd_vel / odometry sample; at most 2000 publications/s)",
        unit: "Hz",
        runtime: true,
        why: RATE_WHY,
        value: Value::Real {
            get: |p| p.sim_publish_hz,
            set: |p, v| p.sim_publish_hz = v,
            default: DEFAULT_SIM_PUBLISH_HZ,
            limits: RATE,
        },
        rule: None,
    },
    ODOM_TOPIC = "odom_topic" {
        description: "Topic of the nav_msgs/Odometry subscription",
        unit: "",
        runtime: false,
        why: "a topic name such as /odometry/filtered",
        value: Value::Text {
            get: |p| p.odom_topic.clone(),
            set: |p, v| p.odom_topic = v,
            default: DEFAULT_ODOM_TOPIC,
        },
        rule: None,
    },
    IMU_TOPIC = "imu_topic" {
        description: "Topic of the sensor_msgs/Imu subscription (REP-145: orientation world ENU <- base_link, rates in base_link)",
        unit: "",
        runtime: false,
        why: "a topic name such as /imu/data",
        value: Value::Text {
            get: |p| p.imu_topic.clone(),
            set: |p, v| p.imu_topic = v,
            default: DEFAULT_IMU_TOPIC,
        },
        rule: None,
    },
    PRESSURE_TOPIC = "pressure_topic" {
        description: "Topic of the sensor_msgs/FluidPressure subscription (absolute pressure, Pa)",
        unit: "",
        runtime: false,
        why: "a topic name such as /pressure",
        value: Value::Text {
            get: |p| p.pressure_topic.clone(),
            set: |p, v| p.pressure_topic = v,
            default: DEFAULT_PRESSURE_TOPIC,
        },
        rule: None,
    },
    DVL_TOPIC = "dvl_topic" {
        description: "Topic of the geometry_msgs/TwistWithCovarianceStamped DVL subscription (velocity in the DVL's frame)",
        unit: "",
        runtime: false,
        why: "a topic name such as /dvl/twist",
        value: Value::Text {
            get: |p| p.dvl_topic.clone(),
            set: |p, v| p.dvl_topic = v,
            default: DEFAULT_DVL_TOPIC,
        },
        rule: None,
    },
    IMU_TIMEOUT = "imu_timeout" {
        description: "An IMU sample older than this is stale (attitude from the IMU needs it fresh)",
        unit: "s",
        runtime: false,
        why: TIMEOUT_WHY,
        value: Value::Real {
            get: |p| p.imu_timeout_s,
            set: |p, v| p.imu_timeout_s = v,
            default: DEFAULT_IMU_TIMEOUT_S,
            limits: Limits::positive_up_to(MAX_TIMEOUT_S),
        },
        rule: None,
    },
    PRESSURE_TIMEOUT = "pressure_timeout" {
        description: "A pressure sample older than this is stale (depth hold without odometry needs it fresh)",
        unit: "s",
        runtime: false,
        why: TIMEOUT_WHY,
        value: Value::Real {
            get: |p| p.pressure_timeout_s,
            set: |p, v| p.pressure_timeout_s = v,
            default: DEFAULT_PRESSURE_TIMEOUT_S,
            limits: Limits::positive_up_to(MAX_TIMEOUT_S),
        },
        rule: None,
    },
    DVL_TIMEOUT = "dvl_timeout" {
        description: "A DVL sample older than this is stale (surge and sway fall back to feed-forward)",
        unit: "s",
        runtime: false,
        why: TIMEOUT_WHY,
        value: Value::Real {
            get: |p| p.dvl_timeout_s,
            set: |p, v| p.dvl_timeout_s = v,
            default: DEFAULT_DVL_TIMEOUT_S,
            limits: Limits::positive_up_to(MAX_TIMEOUT_S),
        },
        rule: None,
    },
    ODOM_LOSS = "odom_loss" {
        description: "Stale odometry: DEGRADE keeps attitude, heading and depth from a fresh IMU and pressure sensor; ZERO_THRUST cuts thrust (the vehicle surfaces if buoyant)",
        unit: "",
        runtime: false,
        why: "DEGRADE or ZERO_THRUST (any case) or its index 0..1",
        value: Value::Choice {
            get: odom_loss_name,
            set: set_odom_loss,
            default: "DEGRADE",
            choices: ODOM_LOSS_NAMES,
            by_index: true,
        },
        rule: None,
    },
    SURFACE_PRESSURE = "surface_pressure" {
        description: "Absolute pressure at the water's surface, for depth from sensor_msgs/FluidPressure (depth = (p - surface_pressure) / (water_density gravity))",
        unit: "Pa",
        runtime: false,
        why: "an absolute pressure in Pa (standard atmosphere 101325)",
        value: Value::Real {
            get: |p| p.surface_pressure_pa,
            set: |p, v| p.surface_pressure_pa = v,
            default: DEFAULT_SURFACE_PRESSURE_PA,
            limits: Limits::between(30_000.0, 200_000.0),
        },
        rule: None,
    },
    DVL_MOUNTING_RPY = "dvl_mounting_rpy" {
        description: "The DVL's mounting rotation base_link <- DVL frame as roll, pitch, yaw",
        unit: "deg",
        runtime: false,
        why: "roll, pitch, yaw in degrees",
        value: Value::Reals {
            get: |p| Some(p.dvl_mounting_rpy_deg.to_vec()),
            set: |p, v| p.dvl_mounting_rpy_deg.copy_from_slice(v),
            length: Length::Fixed(3, "roll, pitch, yaw in degrees"),
            default: Some(&[0.0; 3]),
            limits: Limits::between(-360.0, 360.0),
        },
        rule: None,
    },
    DVL_LEVER_ARM = "dvl_lever_arm" {
        description: "The DVL's position from the body origin, base_link FLU (its rotation's velocity is taken off)",
        unit: "m",
        runtime: false,
        why: "x, y, z in metres, base_link FLU",
        value: Value::Reals {
            get: |p| Some(p.dvl_lever_arm_m.to_vec()),
            set: |p, v| p.dvl_lever_arm_m.copy_from_slice(v),
            length: Length::Fixed(3, "x, y, z in metres, base_link FLU"),
            default: Some(&[0.0; 3]),
            limits: Limits::magnitude(10.0),
        },
        rule: None,
    },
    INITIAL_STATE = "initial_state" {
        description: "The state until a /state message arrives",
        unit: "",
        runtime: false,
        why: "a guppy_msgs/State name (any case) or its value 0..6",
        value: Value::Choice {
            get: |p| p.initial_state.name(),
            set: set_state,
            default: "DISABLED",
            choices: STATE_NAMES,
            by_index: true,
        },
        rule: None,
    },
    CAN_INTERFACE = "can_interface" {
        description: "SocketCAN interface of the thruster board",
        unit: "",
        runtime: false,
        why: "an interface name such as can0",
        value: Value::Text {
            get: |p| p.can_interface.clone(),
            set: |p, v| p.can_interface = v,
            default: DEFAULT_CAN_INTERFACE,
        },
        rule: None,
    },
    CAN_TX_HZ = "can_tx_hz" {
        description: "Throttle rounds per second on CAN",
        unit: "Hz",
        runtime: false,
        why: RATE_WHY,
        value: Value::Real {
            get: |p| p.can_tx_hz,
            set: |p, v| p.can_tx_hz = v,
            default: 100.0,
            limits: RATE,
        },
        rule: None,
    },
    CAN_BITRATE = "can_bitrate" {
        description: "CAN bit rate, for the bus budget",
        unit: "bit/s",
        runtime: false,
        why: "an integer bit rate",
        value: Value::Integer {
            get: |p| i64::from(p.can_bitrate),
            set: |p, v| p.can_bitrate = u32::try_from(v).unwrap_or(500_000),
            default: 500_000,
            min: 10_000,
            max: 1_000_000,
        },
        rule: None,
    },
    CAN_HEARTBEAT_TIMEOUT = "can_heartbeat_timeout" {
        description: "Board heartbeat watchdog (0 = ignore the heartbeat)",
        unit: "s",
        runtime: false,
        why: TIMEOUT_WHY,
        value: Value::Real {
            get: |p| p.can_heartbeat_timeout_s,
            set: |p, v| p.can_heartbeat_timeout_s = v,
            default: 2.0,
            limits: Limits::between(0.0, MAX_TIMEOUT_S),
        },
        rule: None,
    },
    CAN_BOARD_STATE_HZ = "can_board_state_hz" {
        description: "Board state frames (0x201) per second (0 = none)",
        unit: "Hz",
        runtime: false,
        why: RATE_WHY,
        value: Value::Real {
            get: |p| p.can_board_state_hz,
            set: |p, v| p.can_board_state_hz = v,
            default: 10.0,
            limits: RATE.or_zero(),
        },
        rule: None,
    },
    FAULT_MODEL_FILE = "fault_model_file" {
        description: "The thruster fault detector's vehicle model: a simulated-vehicle or guppy identify model file, or params (the params file's figures)",
        unit: "",
        runtime: false,
        why: "a file path without white space, or params",
        value: Value::Text {
            get: |p| p.fault_model_file.clone(),
            set: |p, v| p.fault_model_file = v,
            default: FAULT_MODEL_FROM_PARAMS,
        },
        rule: None,
    },
}

/// The node's entry for `name`, if it is a node parameter.
pub fn node_spec(name: &str) -> Option<&'static Spec<NodeParams>> {
    NODE.iter().find(|spec| spec.name == name)
}

/// The node's own parameters, validated. Each is declared in [`NODE`] (unit, default, limits).
#[derive(Clone, Debug, PartialEq)]
pub struct NodeParams {
    /// `cmd_timeout` (s): a `/cmd_vel` older than this is a zero command, so the vehicle
    /// holds.
    pub cmd_timeout_s: f64,
    /// `odom_timeout` (s): odometry older than this is stale: zero thrust and ERROR
    /// diagnostics until fresh odometry returns, unless a fresh IMU keeps attitude, heading
    /// and depth (`odom_loss`).
    pub odom_timeout_s: f64,
    /// `odom_topic`: the nav_msgs/Odometry subscription.
    pub odom_topic: String,
    /// `sim_publish_hz` (Hz): keep-alive rate of the motor-force and wrench topics. They are
    /// published right after each tick that used a new `/cmd_vel` or odometry sample, and
    /// again `1 / sim_publish_hz` after the last publication while no new input comes; never
    /// more than 2000 publications a second (one per 0.5 ms).
    pub sim_publish_hz: f64,
    /// `imu_topic`: the sensor_msgs/Imu subscription.
    pub imu_topic: String,
    /// `pressure_topic`: the sensor_msgs/FluidPressure subscription.
    pub pressure_topic: String,
    /// `dvl_topic`: the geometry_msgs/TwistWithCovarianceStamped DVL subscription.
    pub dvl_topic: String,
    /// `imu_timeout` (s): an IMU sample older than this is stale.
    pub imu_timeout_s: f64,
    /// `pressure_timeout` (s): a pressure sample older than this is stale.
    pub pressure_timeout_s: f64,
    /// `dvl_timeout` (s): a DVL sample older than this is stale.
    pub dvl_timeout_s: f64,
    /// `odom_loss`: what stale odometry does.
    pub odom_loss: OdometryLoss,
    /// `surface_pressure` (Pa): absolute pressure at the surface.
    pub surface_pressure_pa: f64,
    /// `dvl_mounting_rpy` (deg): the DVL's mounting base_link <- DVL as roll, pitch, yaw.
    pub dvl_mounting_rpy_deg: [f64; 3],
    /// `dvl_lever_arm` (m): the DVL's position from the body origin, base_link FLU.
    pub dvl_lever_arm_m: [f64; 3],
    /// `initial_state`: the state until a `/state` message arrives.
    pub initial_state: VehicleState,
    /// `can_interface`: SocketCAN interface of the thruster board.
    pub can_interface: String,
    /// `can_tx_hz` (Hz): throttle rounds per second on CAN.
    pub can_tx_hz: f64,
    /// `can_bitrate` (bit/s), for the bus budget.
    pub can_bitrate: u32,
    /// `can_heartbeat_timeout` (s; 0 = ignore the board's heartbeat).
    pub can_heartbeat_timeout_s: f64,
    /// `can_board_state_hz` (Hz; 0 = send no board state frames).
    pub can_board_state_hz: f64,
    /// `fault_model_file`: the file the thruster fault detector's model is read from, or
    /// [`FAULT_MODEL_FROM_PARAMS`] for the params file's figures.
    pub fault_model_file: String,
}

/// `fault_model_file`'s value for the params file's own figures (the default).
pub const FAULT_MODEL_FROM_PARAMS: &str = "params";

impl Default for NodeParams {
    /// Every parameter at its table default.
    fn default() -> Self {
        // Neutral values, then each entry's default: the defaults live in the table.
        let mut params = Self {
            cmd_timeout_s: 0.0,
            odom_timeout_s: 0.0,
            odom_topic: String::new(),
            sim_publish_hz: 0.0,
            imu_topic: String::new(),
            pressure_topic: String::new(),
            dvl_topic: String::new(),
            imu_timeout_s: 0.0,
            pressure_timeout_s: 0.0,
            dvl_timeout_s: 0.0,
            odom_loss: OdometryLoss::Degrade,
            surface_pressure_pa: 0.0,
            dvl_mounting_rpy_deg: [0.0; 3],
            dvl_lever_arm_m: [0.0; 3],
            initial_state: VehicleState::Disabled,
            can_interface: String::new(),
            can_tx_hz: 0.0,
            can_bitrate: 0,
            can_heartbeat_timeout_s: 0.0,
            can_board_state_hz: 0.0,
            fault_model_file: String::new(),
        };
        for spec in NODE {
            spec.reset(&mut params);
        }
        params
    }
}

impl NodeParams {
    /// The supervisor's watchdog timeouts and initial state (timeouts are validated finite
    /// and positive, so they convert; an absurd one saturates).
    pub fn supervisor_settings(&self) -> SupervisorSettings {
        let ns = |s: f64| seconds_to_ns(s).unwrap_or(u64::MAX);
        SupervisorSettings {
            cmd_timeout_ns: ns(self.cmd_timeout_s),
            odom_timeout_ns: ns(self.odom_timeout_s),
            initial_state: self.initial_state,
        }
    }

    /// The sensors' timeouts and conversions for the supervisor (timeouts are validated
    /// finite and positive, so they convert; an absurd one saturates).
    pub fn sensor_settings(&self) -> SensorSettings {
        let ns = |s: f64| seconds_to_ns(s).unwrap_or(u64::MAX);
        let [roll, pitch, yaw] = self.dvl_mounting_rpy_deg.map(f64::to_radians);
        SensorSettings {
            imu_timeout_ns: ns(self.imu_timeout_s),
            pressure_timeout_ns: ns(self.pressure_timeout_s),
            dvl_timeout_ns: ns(self.dvl_timeout_s),
            odometry_loss: self.odom_loss,
            surface_pressure_pa: self.surface_pressure_pa,
            dvl_mounting: UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            dvl_lever_arm_m: Vector3::from(self.dvl_lever_arm_m),
        }
    }

    /// The node parameters found in `map` (others keep their defaults), validated.
    pub fn from_param_map(map: &ParamMap) -> Result<Self, NodeParamError> {
        let mut params = Self::default();
        for (name, value) in map.iter() {
            if node_spec(name).is_some() {
                params.set(name, value)?;
            }
        }
        Ok(params)
    }

    /// Sets one node parameter after checking it (type, then its limits). `name` must be one
    /// of [`NODE`]; the error names the parameter, the value and the rule.
    pub fn set(&mut self, name: &str, value: &ParamValue) -> Result<(), NodeParamError> {
        let Some(spec) = node_spec(name) else {
            return Err(NodeParamError::Invalid {
                name: name.to_owned(),
                value: value.to_string(),
                rule: "is not a node parameter".to_owned(),
            });
        };
        let mut map = ParamMap::new();
        map.insert(name, value.clone());
        let mut changed = self.clone();
        // The node's errors give the whole rule whatever broke it (type, NaN, limits).
        let valid =
            crate::read_field(&map, spec, 0, &mut changed).is_ok() && spec.check(&changed).is_ok();
        if !valid {
            return Err(NodeParamError::Invalid {
                name: name.to_owned(),
                value: value.to_string(),
                rule: format!("must be {}: {}", spec.rule_text(), spec.why),
            });
        }
        *self = changed;
        Ok(())
    }

    /// The parameters as typed values, for declaring them to the parameter services.
    pub fn to_param_map(&self) -> ParamMap {
        crate::write_fields(NODE, self)
    }

    /// The T200 interface's configuration for `motors` motors on the board's throttle ids
    /// (0x411 on): the rate, bit rate, board state frames and heartbeat watchdog from these
    /// parameters (0 turns the last two off), everything else at the interface's defaults.
    pub fn t200_config(&self, motors: usize) -> Result<T200Config, NodeParamError> {
        let ids =
            guppy_can::frame::throttle_ids(motors).map_err(|e| NodeParamError::MotorCount {
                motors,
                reason: e.to_string(),
            })?;
        Ok(T200Config {
            ids,
            tx_hz: self.can_tx_hz,
            bitrate: self.can_bitrate,
            board_state_hz: (self.can_board_state_hz > 0.0).then_some(self.can_board_state_hz),
            heartbeat_timeout: (self.can_heartbeat_timeout_s > 0.0)
                .then(|| Duration::from_secs_f64(self.can_heartbeat_timeout_s)),
            ..T200Config::default()
        })
    }
}

/// Drops the "unknown parameter" warnings for names the node reads itself.
pub fn without_node_parameters(warnings: Vec<ReadWarning>) -> Vec<ReadWarning> {
    warnings
        .into_iter()
        .filter(|warning| {
            !matches!(warning, ReadWarning::UnknownParameter { name, .. }
                if node_spec(name).is_some())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_choices_are_the_states_in_value_order() {
        let names: Vec<&str> = VehicleState::ALL.iter().map(|s| s.name()).collect();
        assert_eq!(names, STATE_NAMES);
    }

    #[test]
    fn defaults_are_the_tables() {
        let params = NodeParams::default();
        assert_eq!(params.cmd_timeout_s, DEFAULT_CMD_TIMEOUT_S);
        assert_eq!(params.odom_topic, DEFAULT_ODOM_TOPIC);
        assert_eq!(params.initial_state, VehicleState::Disabled);
        assert_eq!(params.can_bitrate, 500_000);
        assert_eq!(params.can_board_state_hz, 10.0);
        assert_eq!(params.to_param_map().len(), NODE.len());
        let sensors = params.sensor_settings();
        assert_eq!(sensors, SensorSettings::default(), "one set of defaults");
    }

    #[test]
    fn odom_loss_and_the_dvl_mounting_are_read() {
        let mut map = ParamMap::new();
        map.insert(names::ODOM_LOSS, "zero_thrust");
        map.insert(names::DVL_MOUNTING_RPY, vec![0.0, 0.0, 90.0]);
        map.insert(names::DVL_LEVER_ARM, vec![0.2, 0.0, -0.1]);
        let params = NodeParams::from_param_map(&map).expect("valid");
        let sensors = params.sensor_settings();
        assert_eq!(sensors.odometry_loss, OdometryLoss::ZeroThrust);
        let forward = sensors.dvl_mounting * Vector3::x();
        assert!((forward - Vector3::y()).norm() < 1e-12, "{forward}");
        assert_eq!(sensors.dvl_lever_arm_m, Vector3::new(0.2, 0.0, -0.1));
        let mut map = ParamMap::new();
        map.insert(names::ODOM_LOSS, "SURFACE");
        let error = NodeParams::from_param_map(&map)
            .expect_err("not a choice")
            .to_string();
        assert!(
            error.contains("odom_loss") && error.contains("DEGRADE"),
            "{error}"
        );
    }

    #[test]
    fn the_interface_is_configured_from_the_parameters() {
        let mut params = NodeParams::default();
        let can = params.t200_config(8).expect("eight motors");
        assert_eq!(can.ids.len(), 8);
        assert_eq!(can.tx_hz, 100.0);
        assert_eq!(can.board_state_hz, Some(10.0));
        assert_eq!(can.heartbeat_timeout, Some(Duration::from_secs(2)));
        params.can_board_state_hz = 0.0;
        params.can_heartbeat_timeout_s = 0.0;
        let can = params.t200_config(8).expect("eight motors");
        assert_eq!((can.board_state_hz, can.heartbeat_timeout), (None, None));
        // Ids run from 0x411; 0x7FF is the last standard id.
        let error = params
            .t200_config(2000)
            .expect_err("ids beyond 0x7FF")
            .to_string();
        assert!(error.contains("2000 motors"), "{error}");
    }

    #[test]
    fn defaults_and_overrides() {
        let mut map = ParamMap::new();
        map.insert(names::CMD_TIMEOUT, 1i64);
        map.insert(names::INITIAL_STATE, "holding");
        map.insert("robot_mass", 3.0);
        let params = NodeParams::from_param_map(&map).expect("valid");
        assert_eq!(params.cmd_timeout_s, 1.0);
        assert_eq!(params.initial_state, VehicleState::Holding);
        assert_eq!(params.odom_timeout_s, DEFAULT_ODOM_TIMEOUT_S);
        let back = NodeParams::from_param_map(&params.to_param_map()).expect("round trip");
        assert_eq!(back, params);
    }

    #[test]
    fn errors_name_parameter_value_and_rule() {
        let cases: [(&str, ParamValue, &str); 5] = [
            (names::ODOM_TIMEOUT, (-1.0).into(), "> 0"),
            (names::SIM_PUBLISH_HZ, 0.0.into(), "[0.1, 10000]"),
            (
                names::INITIAL_STATE,
                "SLEEPING".into(),
                "guppy_msgs/State name",
            ),
            (names::INITIAL_STATE, 9i64.into(), "0..6"),
            (names::CAN_BITRATE, 5.0.into(), "integer bit rate"),
        ];
        for (name, value, rule) in cases {
            let mut map = ParamMap::new();
            map.insert(name, value.clone());
            let message = NodeParams::from_param_map(&map)
                .expect_err("invalid")
                .to_string();
            assert!(message.contains(name), "{message}");
            assert!(message.contains(&value.to_string()), "{message}");
            assert!(message.contains(rule), "{message}");
        }
    }

    #[test]
    fn node_parameter_warnings_are_dropped_and_others_kept() {
        let warnings = vec![
            ReadWarning::UnknownParameter {
                name: names::CMD_TIMEOUT.to_owned(),
                did_you_mean: None,
            },
            ReadWarning::UnknownParameter {
                name: "cmd_timeuot".to_owned(),
                did_you_mean: None,
            },
        ];
        let kept = without_node_parameters(warnings);
        assert_eq!(kept.len(), 1);
    }
}
