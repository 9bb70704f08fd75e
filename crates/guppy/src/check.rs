//! `guppy check`: validate a params file and describe what the vehicle can do with it
//! ([`guppy_design::analysis`] computes the figures; the CAN bus budget is the node's own,
//! [`guppy_can::T200Config::bus_load`], board state frames included), and the loops' gain
//! and phase margins per axis on a simulated vehicle's nominal model and on the worst of 100
//! models of its robustness set, the set `guppy tune` ranks gains by ([`guppy_lab::margins`]);
//! with `thruster_output: pca9685` the PWM table per motor ([`guppy_pwm::report`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use guppy_can::{BusLoad, BusVerdict};
use guppy_control::params::ChassisControllerParams;
use guppy_design::analysis::{Report, thruster_curve_excess};
use guppy_design::margins::{MIN_GAIN_MARGIN_DB, MIN_PHASE_MARGIN_DEG};
use guppy_lab::margins::{
    SET_MODELS, axis_margins, margins_table, margins_table_on, poor_loops, worst_set_model,
};
use guppy_sim::{SimConfig, SimVehicle};

use guppy_node::config::NodeParams;

use crate::{InputError, vehicles};

/// Which simulated vehicle the margins are computed on.
#[derive(Clone, Debug)]
pub enum Plant {
    /// The built-in vehicle whose mass is the params' `robot_mass`, if one is.
    ByMass,
    /// A built-in vehicle.
    Builtin(SimVehicle),
    /// A simulated-vehicle file.
    File(PathBuf),
}

impl Plant {
    /// The simulated-vehicle file, if the plant is one.
    fn file(&self) -> Option<&Path> {
        match self {
            Self::File(path) => Some(path),
            _ => None,
        }
    }

    /// From `--vehicle` and `--model` (at most one given).
    pub fn new(vehicle: Option<SimVehicle>, model: Option<PathBuf>) -> Self {
        match (vehicle, model) {
            (_, Some(path)) => Self::File(path),
            (Some(vehicle), None) => Self::Builtin(vehicle),
            (None, None) => Self::ByMass,
        }
    }

    /// The model and its name; `None` when no built-in vehicle has this mass.
    fn load(
        &self,
        params: &ChassisControllerParams,
    ) -> anyhow::Result<Option<(String, SimConfig)>> {
        let builtin = |v: SimVehicle| -> anyhow::Result<(String, SimConfig)> {
            let (_, config) = crate::sim_cmd::vehicle_config(None, Some(v))?;
            Ok((v.sim_file_name().to_owned(), config))
        };
        match self {
            Self::File(path) => crate::sim_cmd::vehicle_config(Some(path), None).map(Some),
            Self::Builtin(vehicle) => builtin(*vehicle).map(Some),
            Self::ByMass => {
                for vehicle in SimVehicle::ALL {
                    let (name, config) = builtin(vehicle)?;
                    let mass = config.vehicle.mass_kg;
                    if (mass - params.robot_mass).abs() <= 1e-6 * mass {
                        return Ok(Some((format!("{name}, same robot_mass"), config)));
                    }
                }
                Ok(None)
            }
        }
    }
}

/// Runs `guppy check` on the parameters of `node_name` in `path`, the margins on `plant`.
pub fn run(path: &Path, node_name: &str, plant: Plant) -> anyhow::Result<()> {
    let source = path.display();
    let loaded = vehicles::load(path, node_name)?;
    let node = guppy_node::config::NodeParams::from_param_map(&loaded.map)
        .with_context(|| source.to_string())?;
    let mut warnings = loaded.warnings.len();
    if let Some(excess) = thruster_curve_excess(&loaded.params) {
        tracing::warn!("{source}: {excess}");
        warnings += 1;
    }
    let (budget, load) = can_section(&node, &loaded.params, &source.to_string())?;
    let verdict = load.verdict();
    if verdict == BusVerdict::Warn {
        tracing::warn!("{source}: CAN bus load above 50 %: {load}");
        warnings += 1;
    }
    let output = output_section(&loaded, &source.to_string())?;
    let (margins, poor) = margins_section(&loaded.params, &node, plant, &source.to_string())?;
    warnings += poor;
    let report = Report {
        params: &loaded.params,
        extra: &[budget, output, margins],
    };
    let ok = if warnings == 0 {
        "OK: the parameters are valid.".to_owned()
    } else {
        format!("OK with {warnings} warning(s) (printed above): the parameters are valid.")
    };
    // Through io::Write: a closed pipe or a full disk comes back as an error.
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "guppy check: {source} (node {node_name})\n{report}\n{ok}"
    )
    .and_then(|()| out.flush())
    .map_err(crate::output::write_error)?;
    if verdict == BusVerdict::Refuse {
        return Err(InputError(format!(
            "{source}: CAN bus load above 90 %, the node would refuse to start: {load}; lower \
             can_tx_hz"
        ))
        .into());
    }
    Ok(())
}

/// The CAN bus budget line, and the load it judges.
fn can_section(
    node: &NodeParams,
    params: &ChassisControllerParams,
    source: &str,
) -> anyhow::Result<(String, BusLoad)> {
    let can =
        guppy_node::node::can_config(node, params.motor_count()).context(source.to_owned())?;
    let load = can.bus_load();
    let line = format!(
        "CAN bus (can_interface {}, can_tx_hz {}, can_bitrate {}, can_board_state_hz {}): {load}",
        node.can_interface, node.can_tx_hz, node.can_bitrate, node.can_board_state_hz
    );
    Ok((line, load))
}

/// The thruster output: its name, and with a PCA9685 the PWM table per motor.
fn output_section(loaded: &guppy_config::LoadedParams, source: &str) -> anyhow::Result<String> {
    let motors = loaded.params.motor_count();
    let (pwm, pwm_config) = guppy_config::pwm_params::pwm_settings(&loaded.map, motors, source)?;
    Ok(match pwm.output {
        guppy_pwm::params::OutputKind::Pca9685 => {
            let timing = pwm_config.validate()?;
            format!(
                "Thruster output: pca9685 on {} at {:#04x}\n{}",
                pwm.i2c_device,
                pwm.address,
                guppy_pwm::report::pwm_table(&pwm_config, &timing, &loaded.params)
            )
        }
        other => format!("Thruster output: {}", other.name()),
    })
}

/// The loop margins on `plant` (or why there are none), and how many loops are poor (each
/// logged as a warning).
fn margins_section(
    params: &ChassisControllerParams,
    node: &NodeParams,
    plant: Plant,
    source: &str,
) -> anyhow::Result<(String, usize)> {
    let Some((name, config)) = plant.load(params)? else {
        let text = format!(
            "Loop margins: no built-in vehicle weighs robot_mass {} kg; give --vehicle or --model",
            params.robot_mass
        );
        return Ok((text, 0));
    };
    let axes = axis_margins(params, &config, node.can_tx_hz);
    let poor = poor_loops(&axes);
    for what in &poor {
        tracing::warn!(
            "{source}: {what} under {MIN_PHASE_MARGIN_DEG} deg / {MIN_GAIN_MARGIN_DB} dB"
        );
    }
    let mut text = margins_table(&name, &axes);
    // The worst of the set guppy tune ranks gains by (drawn as guppy sim --robust draws it,
    // seed 0): what the nominal margins leave out.
    let (spread, spread_source) = guppy_lab::tune::plan::spread(plant.file())?;
    if let Some((index, worst)) =
        worst_set_model(params, &config, &spread, 0, SET_MODELS, node.can_tx_hz)
    {
        text.push('\n');
        text.push_str(&margins_table_on(
            &format!(
                "the worst of {SET_MODELS} models of the set around it (model {index}, seed 0, \
                 {spread_source}; least phase margin)"
            ),
            &worst,
        ));
    }
    Ok((text, poor.len()))
}
