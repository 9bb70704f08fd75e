//! The node's configuration: the controller's parameters and the node's own
//! ([`NodeParams`]), read from one or more ROS 2 params files.
//!
//! The node's parameters live in the same `ros__parameters` block as the controller's; they
//! are declared in `guppy_config::node_params` (re-exported here), where the simulator reads
//! them too. They are validated (errors name the parameter, the value and the rule), and the
//! controller's "unknown parameter" warnings for them are dropped. Several files may be
//! given; later files override earlier ones parameter by parameter (as `--params-file` given
//! twice does in ROS 2), so a small file such as `config/guppy_sim.yaml` can be layered on
//! `config/guppy.yaml`.

use std::path::{Path, PathBuf};

use guppy_config::{ParamMap, ParamMapExt, ReadWarning};
use guppy_control::params::ChassisControllerParams;

use guppy_config::pwm_params::{pwm_settings, without_pwm_parameters};
use guppy_pwm::PwmConfig;
use guppy_pwm::params::PwmParams;

use crate::error::NodeError;

pub use guppy_config::node_params::{
    DEFAULT_CAN_INTERFACE, DEFAULT_CMD_TIMEOUT_S, DEFAULT_ODOM_TIMEOUT_S, DEFAULT_ODOM_TOPIC,
    DEFAULT_SIM_PUBLISH_HZ, MAX_RATE_HZ, MIN_RATE_HZ, NODE, NodeParamError, NodeParams, names,
    node_spec, without_node_parameters,
};

/// Everything the node is configured with.
#[derive(Clone, Debug)]
pub struct NodeConfig {
    /// The controller's parameters, validated.
    pub controller: ChassisControllerParams,
    /// The node's own parameters, validated.
    pub node: NodeParams,
    /// The thruster output (`thruster_output`) and the PCA9685's settings (`pwm_*`), validated.
    pub pwm: PwmParams,
    /// The PCA9685's settings for the controller's motors (also the pulse-width topic's map).
    pub pwm_config: PwmConfig,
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
    let (pwm, pwm_config) = pwm_settings(map, controller.motor_count(), source)?;
    Ok(NodeConfig {
        controller,
        node,
        pwm,
        pwm_config,
        warnings: without_pwm_parameters(without_node_parameters(warnings)),
        sources,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_config::ParamValue;
    use guppy_pwm::params::OutputKind;

    #[test]
    fn the_thruster_output_and_pwm_settings_are_read() {
        let guppy = guppy_config::vehicles::Vehicle::Guppy;
        let mut map = guppy_config::read_param_map(guppy.params_text(), "control_chassis", "guppy")
            .expect("the built-in file");
        map.insert("pwm_channels", vec![7i64, 6, 5, 4, 3, 2, 1, 0]);
        for (name, output) in [
            ("CAN", OutputKind::Can),
            ("pca9685", OutputKind::Pca9685),
            ("none", OutputKind::None),
        ] {
            map.insert("thruster_output", name);
            let config = config_from_map(&map, "test", Vec::new()).expect("valid");
            assert!(config.warnings.is_empty(), "{:?}", config.warnings);
            assert_eq!(config.pwm.output, output);
            assert_eq!(config.pwm_config.motors[0].channel, 7);
        }
        map.insert("pwm_channels", vec![0i64, 1, 2, 3, 4, 5, 6, 6]);
        let error = config_from_map(&map, "test", Vec::new()).expect_err("refused");
        assert!(error.kind().is_input());
        let cause = std::error::Error::source(&error)
            .expect("the rule")
            .to_string();
        assert!(cause.contains("pwm_channels"), "{error}: {cause}");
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
}
