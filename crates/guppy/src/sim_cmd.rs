//! `guppy sim`: the simulator from the command line.
//!
//! - `guppy sim [--vehicle NAME] [--scenario NAME] [--seed N] [--report DIR] [--json]
//!   [--record FILE.mcap]`: the closed-loop scenarios of [`guppy_sim::scenario`], the controller
//!   against the simulated vehicle; a table (or the metrics JSON), the report, exit status 0
//!   only if every threshold holds.
//! - `guppy sim --vehicle NAME --open-loop FILE.csv`: per-motor forces in, true states out
//!   (see [`guppy_sim::open_loop`] for both CSV formats); `-` reads stdin.
//! - `guppy sim --bench [--vehicle NAME]`: simulated seconds per wall-clock second of the full
//!   simulator (1 kHz RK4, thruster chain, current variation, noisy odometry) per vehicle.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use guppy_sim::bench::{bench_simulator, write_bench_header, write_bench_row};
use guppy_sim::open_loop::{read_force_csv, simulate_open_loop, write_open_loop_csv};
use guppy_sim::scenario::{self, ScenarioKind};
use guppy_sim::{SimConfig, SimError, SimVehicle, load_sim_file};

use crate::InputError;

/// Options of `guppy sim`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Built-in simulated vehicle: guppy (default) or bluerov2-heavy; for --bench, default all.
    #[arg(long, value_parser = crate::vehicles::parse)]
    vehicle: Option<SimVehicle>,
    /// Simulated-vehicle file (ROS 2 params YAML, node guppy_sim) instead of a built-in one.
    #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
    model: Option<PathBuf>,
    /// Open loop: forces from FILE.csv (header t,f0,...,f{N-1}; N per motor, held from each
    /// row's t to the next; `-` for stdin); states to stdout as t,x,y,z,qx,qy,qz,qw,u,v,w,p,q,r.
    #[arg(long, value_name = "FILE.csv", conflicts_with = "bench")]
    open_loop: Option<PathBuf>,
    /// Benchmark: how many times faster than real time the full simulator runs.
    #[arg(long)]
    bench: bool,
    /// Simulated seconds per vehicle for --bench.
    #[arg(long, value_name = "S", default_value_t = 120.0, requires = "bench")]
    bench_seconds: f64,
    /// Controller params file for the closed-loop scenarios (default: the vehicle's shipped
    /// params, config/guppy.yaml or config/bluerov2_heavy.yaml).
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Run only this scenario (hold, steps, release, square, tilt, saturation, thruster-out).
    #[arg(long, value_name = "NAME")]
    scenario: Option<String>,
    /// Seed of the simulation's randomness (sensor noise, current variation).
    #[arg(long)]
    seed: Option<u64>,
    /// Directory for the report (index.html with SVG plots, metrics.json).
    #[arg(long, value_name = "DIR", default_value = "report")]
    report: PathBuf,
    /// Print the metrics JSON on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Monte Carlo: run the scenarios on N models perturbed around the vehicle's file (mass,
    /// added mass, inertia, damping, thruster lag, odometry latency, CoB height, current) and
    /// report per metric the worst case and the pass fraction.
    #[arg(long, value_name = "N", conflicts_with_all = ["open_loop", "bench", "record"])]
    robust: Option<u64>,
    /// With --robust N: search gains for at most EVALS robustness runs of N models
    /// ([`guppy_sim::tune`]), then print the best parameters found.
    #[arg(long, value_name = "EVALS", requires = "robust")]
    tune: Option<usize>,
    /// Also record the runs as a ROS 2 bag in MCAP (odometry, cmd_vel, motor forces, wrenches;
    /// CDR with the message definitions).
    #[arg(long, value_name = "FILE.mcap", conflicts_with_all = ["open_loop", "bench"])]
    record: Option<PathBuf>,
}

/// Runs `guppy sim`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.bench {
        return bench(&args);
    }
    if let Some(input) = &args.open_loop {
        let (name, config) = match &args.model {
            Some(path) => (path.display().to_string(), load_model(path)?),
            None => {
                let vehicle = args.vehicle.unwrap_or(SimVehicle::Guppy);
                (vehicle.name().to_owned(), builtin(vehicle)?)
            }
        };
        return open_loop(&name, &config, input);
    }
    scenarios(&args)
}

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

fn setup(args: &Args) -> anyhow::Result<Setup> {
    let kinds = match &args.scenario {
        None => ScenarioKind::ALL.to_vec(),
        Some(name) => vec![ScenarioKind::from_name(name).ok_or_else(|| {
            let names: Vec<&str> = ScenarioKind::ALL.iter().map(|k| k.name()).collect();
            InputError(format!(
                "unknown scenario {name:?}: one of {}",
                names.join(", ")
            ))
        })?],
    };
    let vehicle = args.vehicle.unwrap_or(SimVehicle::Guppy);
    let (vehicle_name, mut sim_config) = match &args.model {
        Some(path) => (path.display().to_string(), load_model(path)?),
        None => (vehicle.name().to_owned(), builtin(vehicle)?),
    };
    if let Some(seed) = args.seed {
        sim_config.seed = seed;
    }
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
fn scenarios(args: &Args) -> anyhow::Result<()> {
    let setup = setup(args)?;
    if let (Some(models), Some(evaluations)) = (args.robust, args.tune) {
        return crate::robust_cmd::tune(&setup, models, evaluations);
    }
    if let Some(models) = args.robust {
        return crate::robust_cmd::run(&setup, models, &args.report, args.json);
    }
    let results = setup
        .kinds
        .iter()
        .map(|&kind| run_one(&setup, kind, !args.json))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let sim_config = &setup.sim_config;
    let json = guppy_sim::report::metrics_json(&results);
    guppy_sim::report::write_report(&args.report, &results, &json, sim_config.seed)
        .with_context(|| format!("writing the report to {}", args.report.display()))?;
    let recording = match &args.record {
        Some(path) => Some(
            guppy_sim::record::write_recording(path, &results, sim_config.seed)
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
        guppy_sim::report::print_summary(&mut out, &results, &args.report, recorded)?;
    }
    let failed: Vec<&str> = results
        .iter()
        .filter(|r| !r.pass())
        .map(|r| r.kind.name())
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(ThresholdsFailed(failed.join(", ")).into())
    }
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
        eprintln!(
            "  {} in {:.1} s",
            if result.pass() { "pass" } else { "FAIL" },
            started.elapsed().as_secs_f64()
        );
    }
    Ok(result)
}

/// Some scenario missed a threshold (exit status 1).
#[derive(Debug)]
pub struct ThresholdsFailed(String);

impl std::fmt::Display for ThresholdsFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "thresholds failed in: {}", self.0)
    }
}

impl std::error::Error for ThresholdsFailed {}

pub(crate) fn builtin(vehicle: SimVehicle) -> anyhow::Result<SimConfig> {
    Ok(guppy_sim::load_builtin(vehicle)
        .with_context(|| format!("built-in simulated vehicle {}", vehicle.name()))?
        .config)
}

pub(crate) fn load_model(path: &Path) -> anyhow::Result<SimConfig> {
    let loaded = load_sim_file(path)?;
    crate::output::warn_each(&path.display().to_string(), &loaded.warnings);
    Ok(loaded.config)
}

fn open_loop(vehicle_name: &str, config: &SimConfig, input: &Path) -> anyhow::Result<()> {
    let reader: Box<dyn std::io::BufRead> = if input == Path::new("-") {
        Box::new(std::io::stdin().lock())
    } else {
        let file = std::fs::File::open(input)
            .map_err(|e| InputError(format!("cannot read {}: {e}", input.display())))?;
        Box::new(std::io::BufReader::new(file))
    };
    let source = if input == Path::new("-") {
        "<stdin>".to_owned()
    } else {
        input.display().to_string()
    };
    let schedule = read_force_csv(reader, config.vehicle.motor_count()).map_err(|e| match e {
        SimError::OpenLoopInput { .. } => anyhow::Error::new(InputError(format!(
            "{source}: {e} (vehicle {vehicle_name})"
        ))),
        other => other.into(),
    })?;
    let samples = simulate_open_loop(
        &config.vehicle,
        &schedule,
        1.0 / f64::from(config.physics_rate_hz),
    )?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    write_open_loop_csv(&samples, &mut out)?;
    out.flush()?;
    Ok(())
}

fn bench(args: &Args) -> anyhow::Result<()> {
    crate::flags::seconds(args.bench_seconds, "--bench-seconds", false)?;
    let vehicles: Vec<(String, SimConfig)> = match (&args.model, args.vehicle) {
        (Some(path), _) => vec![(path.display().to_string(), load_model(path)?)],
        (None, Some(v)) => vec![(v.name().to_owned(), builtin(v)?)],
        (None, None) => SimVehicle::ALL
            .into_iter()
            .map(|v| Ok((v.name().to_owned(), builtin(v)?)))
            .collect::<anyhow::Result<_>>()?,
    };
    let mut out = std::io::stdout().lock();
    write_bench_header(&mut out)?;
    for (name, config) in vehicles {
        let result = bench_simulator(&config, args.bench_seconds)?;
        write_bench_row(&mut out, &name, &result)?;
    }
    Ok(())
}
