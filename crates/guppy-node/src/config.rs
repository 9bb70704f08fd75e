//! The node's configuration: the controller's parameters and the node's own
//! ([`NodeParams`]), read from one or more ROS 2 params files.
//!
//! The node's parameters live in the same `ros__parameters` block as the controller's. They
//! are read here, validated (errors name the parameter, the value and the rule), and the
//! controller's "unknown parameter" warnings for them are dropped. Several files may be
//! given; later files override earlier ones parameter by parameter (as `--params-file` given
//! twice does in ROS 2), so a small file such as `config/guppy_sim.yaml` can be layered on
//! `config/guppy.yaml`.

use std::path::{Path, PathBuf};

use guppy_config::{ParamMap, ParamMapExt, ParamValue, ReadWarning};
use guppy_control::params::ChassisControllerParams;

use crate::error::NodeError;
use guppy_control::VehicleState;
use guppy_control::supervisor::{SupervisorSettings, seconds_to_ns};

/// Parameter names of the node itself (not the controller's).
pub mod names {
    /// cmd_vel older than this (s) counts as a zero command.
    pub const CMD_TIMEOUT: &str = "cmd_timeout";
    /// Odometry older than this (s) zeroes the thrust.
    pub const ODOM_TIMEOUT: &str = "odom_timeout";
    /// Topic of the odometry subscription.
    pub const ODOM_TOPIC: &str = "odom_topic";
    /// Rate of the `/sim/motor_forces/m_i` and wrench topics (Hz).
    pub const SIM_PUBLISH_HZ: &str = "sim_publish_hz";
    /// State until a `/state` message arrives.
    pub const INITIAL_STATE: &str = "initial_state";
    /// SocketCAN interface.
    pub const CAN_INTERFACE: &str = "can_interface";
    /// Throttle rounds per second on CAN (Hz).
    pub const CAN_TX_HZ: &str = "can_tx_hz";
    /// CAN bit rate (bit/s), for the bus budget.
    pub const CAN_BITRATE: &str = "can_bitrate";
    /// Board heartbeat timeout (s); 0 ignores the heartbeat.
    pub const CAN_HEARTBEAT_TIMEOUT: &str = "can_heartbeat_timeout";
    /// Board state frames (0x201) per second; 0 sends none.
    pub const CAN_BOARD_STATE_HZ: &str = "can_board_state_hz";

    /// Every node parameter.
    pub const ALL: [&str; 10] = [
        CMD_TIMEOUT,
        ODOM_TIMEOUT,
        ODOM_TOPIC,
        SIM_PUBLISH_HZ,
        INITIAL_STATE,
        CAN_INTERFACE,
        CAN_TX_HZ,
        CAN_BITRATE,
        CAN_HEARTBEAT_TIMEOUT,
        CAN_BOARD_STATE_HZ,
    ];

    /// Those that `ros2 param set` may change while the node runs.
    pub const RUNTIME: [&str; 3] = [CMD_TIMEOUT, ODOM_TIMEOUT, SIM_PUBLISH_HZ];
}

/// Default `cmd_timeout` (s).
pub const DEFAULT_CMD_TIMEOUT_S: f64 = 0.5;
/// Default `odom_timeout` (s).
pub const DEFAULT_ODOM_TIMEOUT_S: f64 = 0.25;
pub use guppy_msgs::topics::DEFAULT_ODOM_TOPIC;
/// Default `sim_publish_hz`.
pub const DEFAULT_SIM_PUBLISH_HZ: f64 = 100.0;
/// Default `can_interface`.
pub const DEFAULT_CAN_INTERFACE: &str = "can0";

/// The node's own parameters, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeParams {
    /// `cmd_timeout` (s, > 0, default 0.5): a `/cmd_vel` older than this is a zero command,
    /// so the vehicle holds.
    pub cmd_timeout_s: f64,
    /// `odom_timeout` (s, > 0, default 0.25): odometry older than this gives zero thrust and
    /// ERROR diagnostics until fresh odometry returns.
    pub odom_timeout_s: f64,
    /// `odom_topic` (default `/odometry/filtered`): the nav_msgs/Odometry subscription.
    pub odom_topic: String,
    /// `sim_publish_hz` (Hz, in [0.1, 10000], default 100): keep-alive rate of the motor-force
    /// and wrench topics. They are published right after each tick that used a new `/cmd_vel`
    /// or odometry sample, and again `1 / sim_publish_hz` after the last publication while no
    /// new input comes; never more than 2000 publications a second (one per 0.5 ms).
    pub sim_publish_hz: f64,
    /// `initial_state` (a State name such as `"DISABLED"` or its value, default DISABLED): the
    /// state until a `/state` message arrives.
    pub initial_state: VehicleState,
    /// `can_interface` (default `can0`): SocketCAN interface of the thruster board.
    pub can_interface: String,
    /// `can_tx_hz` (Hz, in [0.1, 10000], default 100): throttle rounds per second on CAN.
    pub can_tx_hz: f64,
    /// `can_bitrate` (bit/s, default 500000), for the bus budget.
    pub can_bitrate: u32,
    /// `can_heartbeat_timeout` (s, >= 0, default 2; 0 = ignore the board's heartbeat).
    pub can_heartbeat_timeout_s: f64,
    /// `can_board_state_hz` (Hz, 0 or in [0.1, 10000], default 10; 0 = send no board state
    /// frames).
    pub can_board_state_hz: f64,
}

impl Default for NodeParams {
    fn default() -> Self {
        Self {
            cmd_timeout_s: DEFAULT_CMD_TIMEOUT_S,
            odom_timeout_s: DEFAULT_ODOM_TIMEOUT_S,
            odom_topic: DEFAULT_ODOM_TOPIC.to_owned(),
            sim_publish_hz: DEFAULT_SIM_PUBLISH_HZ,
            initial_state: VehicleState::Disabled,
            can_interface: DEFAULT_CAN_INTERFACE.to_owned(),
            can_tx_hz: 100.0,
            can_bitrate: 500_000,
            can_heartbeat_timeout_s: 2.0,
            can_board_state_hz: 10.0,
        }
    }
}

fn invalid(name: &str, value: &ParamValue, rule: &str) -> NodeError {
    NodeError::Parameter {
        name: name.to_owned(),
        value: value.to_string(),
        rule: rule.to_owned(),
    }
}

fn positive_seconds(name: &str, value: &ParamValue, allow_zero: bool) -> Result<f64, NodeError> {
    let rule = if allow_zero {
        "must be a number of seconds >= 0 and at most 3600"
    } else {
        "must be a number of seconds > 0 and at most 3600"
    };
    match value.as_f64() {
        Some(v) if v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0)) && v <= 3600.0 => Ok(v),
        _ => Err(invalid(name, value, rule)),
    }
}

/// The range any `*_hz` parameter accepts (Hz), the project's one rate range.
pub use guppy_control::{MAX_RATE_HZ, MIN_RATE_HZ};

fn rate_hz(name: &str, value: &ParamValue, allow_zero: bool) -> Result<f64, NodeError> {
    let rule = if allow_zero {
        "must be a rate in Hz, 0 (off) or in [0.1, 10000]"
    } else {
        "must be a rate in Hz in [0.1, 10000]"
    };
    let in_range = |v: f64| (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&v) || (allow_zero && v == 0.0);
    match value.as_f64() {
        Some(v) if in_range(v) => Ok(v),
        _ => Err(invalid(name, value, rule)),
    }
}

fn text(name: &str, value: &ParamValue, rule: &str) -> Result<String, NodeError> {
    match value {
        ParamValue::String(s) if !s.trim().is_empty() => Ok(s.trim().to_owned()),
        _ => Err(invalid(name, value, rule)),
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

    /// The node parameters found in `map` (others keep their defaults), validated.
    pub fn from_param_map(map: &ParamMap) -> Result<Self, NodeError> {
        let mut params = Self::default();
        for (name, value) in map.iter() {
            if names::ALL.contains(&name) {
                params.set(name, value)?;
            }
        }
        Ok(params)
    }

    /// Sets one node parameter after checking it. `name` must be one of [`names::ALL`].
    pub fn set(&mut self, name: &str, value: &ParamValue) -> Result<(), NodeError> {
        match name {
            names::CMD_TIMEOUT => self.cmd_timeout_s = positive_seconds(name, value, false)?,
            names::ODOM_TIMEOUT => self.odom_timeout_s = positive_seconds(name, value, false)?,
            names::ODOM_TOPIC => {
                let topic = text(
                    name,
                    value,
                    "must be a topic name such as /odometry/filtered",
                )?;
                if topic.contains(char::is_whitespace) {
                    return Err(invalid(name, value, "a topic name has no spaces"));
                }
                self.odom_topic = topic;
            }
            names::SIM_PUBLISH_HZ => self.sim_publish_hz = rate_hz(name, value, false)?,
            names::INITIAL_STATE => {
                let rule = "must be a guppy_msgs/State name (STARTUP, HOLDING, NAV, TASK, \
                            TELEOP, DISABLED, FAULT) or its value 0..6";
                self.initial_state = match value {
                    ParamValue::String(s) => VehicleState::from_name(s),
                    ParamValue::Integer(v) => u8::try_from(*v).ok().and_then(VehicleState::from_u8),
                    _ => None,
                }
                .ok_or_else(|| invalid(name, value, rule))?;
            }
            names::CAN_INTERFACE => {
                self.can_interface = text(name, value, "must be an interface name such as can0")?
            }
            names::CAN_TX_HZ => self.can_tx_hz = rate_hz(name, value, false)?,
            names::CAN_BITRATE => {
                self.can_bitrate = value
                    .as_i64()
                    .and_then(|v| u32::try_from(v).ok())
                    .filter(|v| (10_000..=1_000_000).contains(v))
                    .ok_or_else(|| {
                        invalid(name, value, "must be an integer bit rate, 10000..=1000000")
                    })?
            }
            names::CAN_HEARTBEAT_TIMEOUT => {
                self.can_heartbeat_timeout_s = positive_seconds(name, value, true)?
            }
            names::CAN_BOARD_STATE_HZ => self.can_board_state_hz = rate_hz(name, value, true)?,
            other => {
                return Err(NodeError::Parameter {
                    name: other.to_owned(),
                    value: value.to_string(),
                    rule: "is not a node parameter".to_owned(),
                });
            }
        }
        Ok(())
    }

    /// The parameters as typed values, for declaring them to the parameter services.
    pub fn to_param_map(&self) -> ParamMap {
        let mut map = ParamMap::new();
        map.insert(names::CMD_TIMEOUT, self.cmd_timeout_s);
        map.insert(names::ODOM_TIMEOUT, self.odom_timeout_s);
        map.insert(names::ODOM_TOPIC, self.odom_topic.as_str());
        map.insert(names::SIM_PUBLISH_HZ, self.sim_publish_hz);
        map.insert(names::INITIAL_STATE, self.initial_state.name());
        map.insert(names::CAN_INTERFACE, self.can_interface.as_str());
        map.insert(names::CAN_TX_HZ, self.can_tx_hz);
        map.insert(names::CAN_BITRATE, i64::from(self.can_bitrate));
        map.insert(names::CAN_HEARTBEAT_TIMEOUT, self.can_heartbeat_timeout_s);
        map.insert(names::CAN_BOARD_STATE_HZ, self.can_board_state_hz);
        map
    }
}

/// Everything the node is configured with.
#[derive(Clone, Debug)]
pub struct NodeConfig {
    /// The controller's parameters, validated.
    pub controller: ChassisControllerParams,
    /// The node's own parameters, validated.
    pub node: NodeParams,
    /// The controller's warnings, without the unknown-parameter warnings for node parameters.
    pub warnings: Vec<ReadWarning>,
    /// The files read, in order.
    pub sources: Vec<PathBuf>,
}

/// Reads the params files (later ones override earlier ones) for node `node_name`, then
/// applies `overrides` (e.g. from the command line).
pub fn load_config(
    paths: &[PathBuf],
    node_name: &str,
    overrides: &ParamMap,
) -> Result<NodeConfig, NodeError> {
    let mut map = ParamMap::new();
    for path in paths {
        map.merge(read_file_map(path, node_name)?);
    }
    map.merge(overrides.clone());
    let mut source = display_sources(paths);
    if !overrides.is_empty() {
        source.push_str(" + --param");
    }
    config_from_map(&map, &source, paths.to_vec())
}

/// Parameters given as `NAME=VALUE` (or ROS's `NAME:=VALUE`), each value read as YAML
/// (`0.5`, `HOLDING`, `[1.0, 0.0, 0.0]`).
pub fn parse_overrides(items: &[String]) -> Result<ParamMap, NodeError> {
    let mut text = String::from("overrides:\n  ros__parameters:\n");
    for item in items {
        let (name, value) = item
            .split_once(":=")
            .or_else(|| item.split_once('='))
            .ok_or_else(|| NodeError::Config {
                message: format!("--param {item}: expected NAME=VALUE"),
            })?;
        let name = name.trim();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
        {
            return Err(NodeError::Config {
                message: format!("--param {item}: {name:?} is not a parameter name"),
            });
        }
        text.push_str(&format!("    {name}: {}\n", value.trim()));
    }
    guppy_config::read_param_map(&text, "overrides", "--param").map_err(|e| NodeError::Config {
        message: e.to_string(),
    })
}

fn read_file_map(path: &Path, node_name: &str) -> Result<ParamMap, NodeError> {
    let text = guppy_config::read_yaml_file(path).map_err(|error| NodeError::Config {
        message: error.to_string(),
    })?;
    guppy_config::read_param_map(&text, node_name, &path.display().to_string()).map_err(|error| {
        NodeError::Config {
            message: error.to_string(),
        }
    })
}

fn display_sources(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(" + ")
}

/// Builds the configuration from typed parameters (`source` names them in errors).
pub fn config_from_map(
    map: &ParamMap,
    source: &str,
    sources: Vec<PathBuf>,
) -> Result<NodeConfig, NodeError> {
    let (controller, warnings) =
        ChassisControllerParams::from_param_map(map).map_err(|error| NodeError::Config {
            message: format!("{source}: {error}"),
        })?;
    let node = NodeParams::from_param_map(map).map_err(|error| NodeError::Config {
        message: format!("{source}: {error}"),
    })?;
    Ok(NodeConfig {
        controller,
        node,
        warnings: without_node_parameters(warnings),
        sources,
    })
}

/// Drops the "unknown parameter" warnings for names the node reads itself.
pub fn without_node_parameters(warnings: Vec<ReadWarning>) -> Vec<ReadWarning> {
    warnings
        .into_iter()
        .filter(|warning| {
            !matches!(warning, ReadWarning::UnknownParameter { name, .. }
                if names::ALL.contains(&name.as_str()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn overrides_parse_as_yaml_values() {
        let map = parse_overrides(&[
            "cmd_timeout=1.5".to_owned(),
            "initial_state:=HOLDING".to_owned(),
            "pid_gains_vel_linear=[1.0, 0.0, 0.0]".to_owned(),
        ])
        .expect("valid");
        assert_eq!(map.get("cmd_timeout"), Some(&ParamValue::Double(1.5)));
        assert_eq!(
            map.get("initial_state"),
            Some(&ParamValue::String("HOLDING".into()))
        );
        assert_eq!(
            map.get("pid_gains_vel_linear"),
            Some(&ParamValue::DoubleArray(vec![1.0, 0.0, 0.0]))
        );
        assert!(parse_overrides(&["no_value".to_owned()]).is_err());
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
