//! `guppy sim`'s closed-loop scenarios ([`guppy_sim::scenario`]): what they run on, from the
//! arguments (the simulated vehicle, the controller's parameters and the node's settings from a
//! params file or the vehicle's shipped one), then the runs, the table or JSON, the report and
//! the recording; exit status 1 if a threshold fails.

use std::io::Write;
use std::time::Instant;

use anyhow::Context;
use guppy_sim::scenario::{self, ScenarioKind};
use guppy_sim::{SimConfig, SimVehicle};

use crate::sim_cmd::{Args, vehicle_config};

/// What the closed-loop runs need, from the command line.
pub struct Setup {
    /// The scenarios to run.
    pub kinds: Vec<ScenarioKind>,
    /// The vehicle's name (or model file).
    pub vehicle_name: String,
    /// The simulated vehicle.
    pub sim_config: SimConfig,
    /// The controller's parameters.
    pub params: guppy_control::params::ChassisControllerParams,
    /// The node's settings (watchdogs, CAN).
    pub settings: scenario::LoopSettings,
}

/// The [`Setup`] of `args`: the scenario given or all, `--seed` over the vehicle's own.
pub fn setup(args: &Args) -> anyhow::Result<Setup> {
    let kinds = args
        .scenario
        .map_or(ScenarioKind::ALL.to_vec(), |kind| vec![kind]);
    let (vehicle_name, mut sim_config) = vehicle_config(args.model.as_deref(), args.vehicle)?;
    if let Some(seed) = args.seed {
        sim_config.seed = seed;
    }
    if let Some(output) = args.pwm_output {
        sim_config.thrusters.pwm_output = output;
    }
    let vehicle = args.vehicle.unwrap_or(SimVehicle::Guppy);
    let node_name = guppy_config::DEFAULT_NODE_NAME;
    let (params, node) = match &args.params {
        Some(path) => (
            crate::vehicles::load(path, node_name)?.params,
            crate::vehicles::load_node_params(path, node_name)?,
        ),
        None => (
            vehicle
                .params()
                .with_context(|| format!("built-in vehicle {}", vehicle.name()))?
                .params,
            crate::vehicles::node_params(vehicle)?,
        ),
    };
    let settings = crate::vehicles::loop_settings(&node, params.motor_count())?;
    Ok(Setup {
        kinds,
        vehicle_name,
        sim_config,
        params,
        settings,
    })
}

/// The closed-loop scenarios: a table (or JSON), the report, and an error if any threshold
/// fails.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let setup = setup(args)?;
    if let Some(models) = args.robust {
        return crate::robust_cmd::run(&setup, models, &args.report, args.json);
    }
    let results = setup
        .kinds
        .iter()
        .map(|&kind| run_one(&setup, kind, !args.json))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let seed = setup.sim_config.seed;
    let json = guppy_lab::report::metrics_json(&results);
    guppy_lab::report::write_report(&args.report, &results, &json, seed)
        .with_context(|| format!("writing the report to {}", args.report.display()))?;
    let recording = match &args.record {
        Some(path) => Some(
            guppy_lab::record::write_recording(path, &results, seed)
                .with_context(|| format!("recording to {}", path.display()))?,
        ),
        None => None,
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &json)?;
        writeln!(out)?;
    } else {
        let recorded = args.record.as_deref().zip(recording.as_ref());
        guppy_lab::report::print_summary(&mut out, &results, &args.report, recorded)?;
    }
    let failed: Vec<&str> = results
        .iter()
        .filter(|r| !r.pass())
        .map(|r| r.kind.name())
        .collect();
    if !failed.is_empty() {
        // Exit status 1: the controller, not the input, missed.
        anyhow::bail!("thresholds failed in: {}", failed.join(", "));
    }
    Ok(())
}

/// One scenario, its progress on stderr when `verbose`.
fn run_one(
    setup: &Setup,
    kind: ScenarioKind,
    verbose: bool,
) -> anyhow::Result<scenario::ScenarioResult> {
    let name = &setup.vehicle_name;
    if verbose {
        eprintln!("running {} on {name}: {}", kind.name(), kind.description());
    }
    let started = Instant::now();
    let result = scenario::run(
        kind,
        name,
        &setup.params,
        &setup.sim_config,
        &setup.settings,
    )
    .with_context(|| format!("scenario {}", kind.name()))?;
    if verbose {
        let verdict = if result.pass() { "pass" } else { "FAIL" };
        let seconds = started.elapsed().as_secs_f64();
        eprintln!("  {verdict} in {seconds:.1} s");
    }
    Ok(result)
}
