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

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_config::ParamValue;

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
