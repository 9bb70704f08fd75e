//! # guppy-config
//!
//! Reads a ROS 2 params YAML file into validated [`ChassisControllerParams`].
//!
//! ## Format
//! ```yaml
//! control_chassis:            # the node name (or /control_chassis, /ns/control_chassis, /**)
//!   ros__parameters:
//!     motor_positions: [0.2789, 0.2461, -0.0191, 0.0, -45.0, ...]
//!     robot_mass: 35          # an integer is accepted where a double is expected
//!     group:
//!       value: 1.0            # nested maps flatten to dotted names: parameter group.value
//! ```
//!
//! ## Which top-level keys apply to a node
//! From least to most specific; a more specific entry overrides a less specific one, parameter
//! by parameter:
//! 1. `/**` (or `**`): parameters for every node.
//! 2. `/**/<name>` for any namespace; and, when the node is asked for without a namespace
//!    (e.g. `control_chassis`), any `/<namespace>/control_chassis`.
//! 3. The node's own name, with or without the leading `/` (`control_chassis`,
//!    `/control_chassis`; `/ns/control_chassis` when asked for as `/ns/control_chassis`).
//!
//! Two keys at the same level (say `/a/control_chassis` and `/b/control_chassis` for
//! `control_chassis`) are an error rather than a silent choice. Namespaces written as nested
//! maps (`ns: {control_chassis: ...}`) are not supported.
//!
//! ## Values
//! YAML integers, floats (including `.inf` and `.nan`, which validation then rejects), bools
//! and strings become the ROS 2 scalar types; a flat list of one kind becomes the matching
//! array type, and a list mixing integers and floats a double array. Empty lists, nested lists,
//! nulls and mixed lists of strings and numbers are errors naming the parameter.
//!
//! The built-in vehicles' files are embedded here, in one registry: [`Vehicle`].
//!
//! The line-oriented inputs are here too: [`lines`] (the one line reader and number parser)
//! and [`replay`] (`guppy replay`'s JSON lines in and out); [`rewrite`] replaces parameters'
//! values in a params file where the YAML parser places them, keeping every other byte
//! (`guppy tune`); [`output_file`] checks a tool's output path before its work and writes it
//! atomically.
//!
//! The node's own parameters are declared here too ([`node_params::NODE`]), below both the
//! node and the simulator, which configure their watchdogs and thruster interface from them;
//! the PCA9685 output's are read here through guppy-pwm's table ([`pwm_params`]).
//!
//! No logging: warnings come back in [`LoadedParams::warnings`] for the caller to report.

mod convert;
mod error;
pub mod fault_model;
mod guard;
pub mod lines;
mod node;
pub mod node_params;
pub mod output_file;
pub mod param_map;
pub mod pwm_params;
pub mod replay;
pub mod rewrite;
pub mod vehicles;

use std::path::Path;

use guppy_control::params::ChassisControllerParams;
use yaml_rust2::{Yaml, YamlLoader};

pub use error::{ConfigError, ConfigErrorKind};
pub use guard::{
    MAX_DEPTH, MAX_EXPANDED_BYTES, MAX_EXPANDED_NODES, MAX_FILE_BYTES, check_structure, check_text,
    read_yaml_file,
};
pub use param_map::{
    ParamMap, ParamMapExt, ParamReadError, ParamReadErrorKind, ParamValue, ReadWarning,
    markdown_table, names, read_field, write_fields,
};
pub use vehicles::Vehicle;

pub use guppy_msgs::topics::DEFAULT_NODE_NAME;
/// The key under a node's entry that holds its parameters.
pub const ROS_PARAMETERS_KEY: &str = "ros__parameters";

/// A params file read and validated.
#[derive(Clone, Debug)]
pub struct LoadedParams {
    /// The validated controller parameters.
    pub params: ChassisControllerParams,
    /// What is usable but suspicious (unknown names, unreachable wrench directions, ...).
    pub warnings: Vec<ReadWarning>,
    /// Every parameter that applied to the node, as typed values (after wildcard merging).
    pub map: ParamMap,
    /// The top-level keys whose parameters were used, least specific first.
    pub node_keys: Vec<String>,
}

/// Reads the params file at `path` and validates the parameters of node `node_name`
/// (usually [`DEFAULT_NODE_NAME`]).
pub fn load_params_file(
    path: impl AsRef<Path>,
    node_name: &str,
) -> Result<LoadedParams, ConfigError> {
    let path = path.as_ref();
    let text = read_yaml_file(path)?;
    parse_params_str(&text, node_name, &path.display().to_string())
}

/// Parses params-file `text` and validates the parameters of node `node_name`.
/// `source_name` (a path, or e.g. `<stdin>`) prefixes every error message.
pub fn parse_params_str(
    text: &str,
    node_name: &str,
    source_name: &str,
) -> Result<LoadedParams, ConfigError> {
    let (map, node_keys) = node_param_map(text, node_name, source_name)?;
    let (params, warnings) =
        ChassisControllerParams::from_param_map(&map).map_err(|error| ConfigError::Params {
            source_name: source_name.to_owned(),
            error,
        })?;
    Ok(LoadedParams {
        params,
        warnings,
        map,
        node_keys,
    })
}

/// The typed parameters that apply to node `node_name` in params-file `text`, not validated
/// (for tools that show or edit a file, and for parameters other than the controller's).
pub fn read_param_map(
    text: &str,
    node_name: &str,
    source_name: &str,
) -> Result<ParamMap, ConfigError> {
    node_param_map(text, node_name, source_name).map(|(map, _)| map)
}

fn node_param_map(
    text: &str,
    node_name: &str,
    source_name: &str,
) -> Result<(ParamMap, Vec<String>), ConfigError> {
    let document = single_document(text, source_name)?;
    let Some(Yaml::Hash(top)) = &document else {
        return Err(ConfigError::NotAMap {
            source_name: source_name.to_owned(),
            what: "the top level (node name: ros__parameters: ...)".to_owned(),
            found: document
                .as_ref()
                .map_or("nothing (the file has no YAML content)", convert::yaml_kind),
        });
    };
    let mut map = ParamMap::new();
    let mut node_keys = Vec::new();
    for (key, parameters) in node::node_parameter_maps(top, node_name, source_name)? {
        if let Some(parameters) = parameters {
            convert::add_parameters(&mut map, parameters, source_name)?;
        }
        node_keys.push(key);
    }
    Ok((map, node_keys))
}

/// The one YAML document of `text`, `None` when it has none (empty, or only comments).
/// The text passes [`check_text`] and [`check_structure`] before anything is built from it.
fn single_document(text: &str, source_name: &str) -> Result<Option<Yaml>, ConfigError> {
    check_text(text, source_name)?;
    check_structure(text, source_name)?;
    let mut documents =
        YamlLoader::load_from_str(text).map_err(|error| syntax_error(&error, source_name))?;
    match documents.len() {
        0 => Ok(None),
        1 => Ok(documents.pop()),
        count => Err(ConfigError::MultipleDocuments {
            source_name: source_name.to_owned(),
            count,
        }),
    }
}

fn syntax_error(error: &yaml_rust2::ScanError, source_name: &str) -> ConfigError {
    ConfigError::Syntax {
        source_name: source_name.to_owned(),
        line: error.marker().line(),
        column: error.marker().col() + 1,
        message: error.info().to_owned(),
    }
}
