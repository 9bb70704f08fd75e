//! `--vehicle` (the registry is [`guppy_config::Vehicle`]) and loading of params files.

use anyhow::Context;
use guppy_config::{DEFAULT_NODE_NAME, LoadedParams, load_params_file};
use std::path::{Path, PathBuf};

pub use guppy_config::Vehicle;

/// `--vehicle NAME`: a built-in vehicle of the registry.
pub fn parse(name: &str) -> Result<Vehicle, String> {
    Vehicle::from_name(name)
        .ok_or_else(|| format!("no such vehicle {name:?} (built in: {})", Vehicle::names()))
}

/// The built-in vehicle's node parameters (timeouts, initial state, CAN settings), from its
/// params file.
pub fn node_params(vehicle: Vehicle) -> anyhow::Result<guppy_node::config::NodeParams> {
    let map = guppy_config::read_param_map(
        vehicle.params_text(),
        DEFAULT_NODE_NAME,
        vehicle.params_file_name(),
    )
    .with_context(|| format!("built-in vehicle {}", vehicle.name()))?;
    guppy_node::config::NodeParams::from_param_map(&map)
        .with_context(|| format!("built-in vehicle {}", vehicle.name()))
}

/// Loads a params file for `node_name`, reporting its warnings through `tracing`. The node's
/// own parameters (guppy-node reads them from the same file) and the PWM output's are not
/// unknown.
pub fn load(path: &Path, node_name: &str) -> anyhow::Result<LoadedParams> {
    let mut loaded = load_params_file(path, node_name)?;
    loaded.warnings = guppy_node::config::without_node_parameters(loaded.warnings);
    loaded.warnings = guppy_config::pwm_params::without_pwm_parameters(loaded.warnings);
    crate::output::warn_each(&path.display().to_string(), &loaded.warnings);
    Ok(loaded)
}

/// The node's own parameters in a params file, for node `node_name`.
pub fn load_node_params(
    path: &Path,
    node_name: &str,
) -> anyhow::Result<guppy_node::config::NodeParams> {
    let config = guppy_node::config::load_config(
        &[path.to_path_buf()],
        node_name,
        &guppy_config::ParamMap::new(),
    )?;
    Ok(config.node)
}

/// The closed loop's settings from the node's parameters (as the node configures itself).
pub fn loop_settings(
    node: &guppy_node::config::NodeParams,
    motors: usize,
) -> anyhow::Result<guppy_sim::scenario::LoopSettings> {
    Ok(guppy_sim::scenario::LoopSettings::from_node(node, motors)?)
}

/// The parameter sets a command runs on, each with its name: a params file, one built-in
/// vehicle, or all of them.
pub fn param_sets(
    params: Option<PathBuf>,
    vehicle: Option<Vehicle>,
) -> anyhow::Result<Vec<(String, guppy_control::params::ChassisControllerParams)>> {
    if let Some(path) = params {
        let loaded = load(&path, DEFAULT_NODE_NAME)?;
        return Ok(vec![(path.display().to_string(), loaded.params)]);
    }
    let chosen = vehicle.map_or(Vehicle::ALL.to_vec(), |v| vec![v]);
    chosen
        .into_iter()
        .map(|v| {
            let loaded = v
                .params()
                .with_context(|| format!("built-in vehicle {}", v.name()))?;
            Ok((v.name().to_string(), loaded.params))
        })
        .collect()
}

/// The vehicles a bench command runs on.
#[derive(clap::Args)]
pub struct Vehicles {
    /// Params file; default: the built-in vehicles.
    #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
    params: Option<PathBuf>,
    /// Built-in vehicle: guppy or bluerov2-heavy.
    #[arg(long, value_parser = parse)]
    vehicle: Option<Vehicle>,
}

impl Vehicles {
    /// The parameter sets chosen (see [`param_sets`]).
    pub fn param_sets(
        self,
    ) -> anyhow::Result<Vec<(String, guppy_control::params::ChassisControllerParams)>> {
        param_sets(self.params, self.vehicle)
    }
}
