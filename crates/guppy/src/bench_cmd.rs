//! `guppy bench`: the allocator and controller-tick benchmarks, and the workload generator.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::Subcommand;
use guppy_config::DEFAULT_NODE_NAME;
use guppy_control::allocation::Allocator;
use guppy_control::controller::ChassisController;
use guppy_control::params::ChassisControllerParams;

use crate::vehicles::{self, Vehicle};
use crate::{InputError, allocator_for};
use guppy_control::bench::workload::{self, Workload};
use guppy_control::bench::{ticks, timing};

/// `--workload NAME`.
fn parse_workload(name: &str) -> Result<Workload, String> {
    Workload::from_name(name)
        .ok_or_else(|| format!("no such workload {name:?} (trajectory, random)"))
}

/// What `guppy bench` runs.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// Time the allocator per solve on the benchmark workloads (or on wrenches from a file).
    Alloc {
        /// Params file; default: every built-in vehicle.
        #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
        params: Option<PathBuf>,
        /// Built-in vehicle: guppy or bluerov2-heavy.
        #[arg(long, value_parser = vehicles::parse)]
        vehicle: Option<Vehicle>,
        /// Wrenches to time, one per line as for `guppy alloc`, instead of the built-in workloads.
        #[arg(long, value_name = "FILE", conflicts_with = "workload")]
        input: Option<PathBuf>,
        /// Built-in workload: trajectory or random; default: all.
        #[arg(long, value_parser = parse_workload)]
        workload: Option<Workload>,
        /// Times each workload is solved, in order.
        #[arg(long, default_value_t = 20)]
        passes: usize,
        /// JSON lines instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Time whole controller ticks (PIDs, feed-forward, hold, allocation, thruster curve) on a
    /// deterministic 1 kHz input sequence.
    Tick {
        /// Params file; default: every built-in vehicle.
        #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
        params: Option<PathBuf>,
        /// Built-in vehicle: guppy or bluerov2-heavy.
        #[arg(long, value_parser = vehicles::parse)]
        vehicle: Option<Vehicle>,
        /// Simulated seconds of input (1000 ticks per second).
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// JSON lines instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Write a built-in workload's wrenches as CSV lines to stdout.
    Workload {
        /// Params file whose geometry and bounds shape the workload.
        #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
        params: Option<PathBuf>,
        /// Built-in vehicle: guppy (default) or bluerov2-heavy.
        #[arg(long, value_parser = vehicles::parse)]
        vehicle: Option<Vehicle>,
        /// Which workload: trajectory or random.
        #[arg(long, value_parser = parse_workload)]
        workload: Workload,
    },
}

/// The parameter sets a bench command runs on: a params file, one built-in vehicle, or all.
fn bench_params(
    params: Option<PathBuf>,
    vehicle: Option<Vehicle>,
) -> anyhow::Result<Vec<(String, ChassisControllerParams)>> {
    if let Some(path) = params {
        let loaded = vehicles::load(&path, DEFAULT_NODE_NAME)?;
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

/// The allocators a bench command runs on (see [`bench_params`]); only the first when
/// `all_by_default` is false.
fn bench_vehicles(
    params: Option<PathBuf>,
    vehicle: Option<Vehicle>,
    all_by_default: bool,
) -> anyhow::Result<Vec<(String, Allocator)>> {
    let mut sets = bench_params(params, vehicle)?;
    if !all_by_default {
        sets.truncate(1);
    }
    sets.into_iter()
        .map(|(name, p)| Ok((name, allocator_for(&p)?)))
        .collect()
}

/// Runs `guppy bench`.
pub fn run(what: BenchCommand) -> anyhow::Result<()> {
    match what {
        BenchCommand::Alloc {
            params,
            vehicle,
            input,
            workload,
            passes,
            json,
        } => {
            let rows = alloc_rows(params, vehicle, input, workload, passes)?;
            if json {
                json_lines(&rows)
            } else {
                timing::print_table(&mut std::io::stdout().lock(), &rows)
                    .map_err(crate::output::write_error)
            }
        }
        BenchCommand::Tick {
            params,
            vehicle,
            seconds,
            json,
        } => tick(params, vehicle, seconds, json),
        BenchCommand::Workload {
            params,
            vehicle,
            workload,
        } => write_workload(params, vehicle, workload),
    }
}

/// `guppy bench alloc`'s rows: each vehicle on the file's wrenches or the built-in workloads.
fn alloc_rows(
    params: Option<PathBuf>,
    vehicle: Option<Vehicle>,
    input: Option<PathBuf>,
    workload: Option<Workload>,
    passes: usize,
) -> anyhow::Result<Vec<timing::BenchRow>> {
    let mut rows = Vec::new();
    for (name, allocator) in bench_vehicles(params, vehicle, true)? {
        if let Some(path) = &input {
            rows.push(timing::BenchRow {
                vehicle: name,
                workload: path.display().to_string(),
                timing: timing::time_allocator(&allocator, &read_wrench_file(path)?, passes),
            });
        } else {
            let workloads = workload.map_or(Workload::ALL.to_vec(), |w| vec![w]);
            rows.extend(timing::workload_rows(&name, &allocator, &workloads, passes));
        }
    }
    Ok(rows)
}

fn json_lines<T: serde::Serialize>(rows: &[T]) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    for row in rows {
        serde_json::to_writer(&mut out, row)?;
        writeln!(out)?;
    }
    Ok(())
}

/// `guppy bench tick`.
fn tick(
    params: Option<PathBuf>,
    vehicle: Option<Vehicle>,
    seconds: f64,
    json: bool,
) -> anyhow::Result<()> {
    if !(seconds > 0.0 && seconds <= 3600.0) {
        return Err(InputError(format!("--seconds {seconds} must be in (0, 3600]")).into());
    }
    let inputs = ticks::tick_inputs(seconds);
    let mut rows = Vec::new();
    for (name, params) in bench_params(params, vehicle)? {
        let mut controller = ChassisController::new(&params).with_context(|| name.clone())?;
        rows.push(ticks::time_ticks(&name, &mut controller, &inputs));
    }
    if json {
        return json_lines(&rows);
    }
    ticks::print_tick_table(&mut std::io::stdout().lock(), &rows)
        .map_err(crate::output::write_error)
}

/// `guppy bench workload`: the workload's wrenches as CSV lines on stdout.
fn write_workload(
    params: Option<PathBuf>,
    vehicle: Option<Vehicle>,
    workload: Workload,
) -> anyhow::Result<()> {
    let (_, allocator) = bench_vehicles(params, vehicle, false)?
        .into_iter()
        .next()
        .context("no vehicle")?;
    let wrenches = workload::generate(workload, &allocator);
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    workload::write_csv(&mut out, workload, &wrenches).map_err(crate::output::write_error)
}

fn read_wrench_file(path: &std::path::Path) -> anyhow::Result<Vec<nalgebra::Vector6<f64>>> {
    let file = std::fs::File::open(path)
        .map_err(|e| InputError(format!("cannot read {}: {e}", path.display())))?;
    let wrenches = guppy_config::lines::read_wrenches(std::io::BufReader::new(file))
        .with_context(|| path.display().to_string())?;
    if wrenches.is_empty() {
        return Err(InputError(format!("{} holds no wrenches", path.display())).into());
    }
    Ok(wrenches)
}
