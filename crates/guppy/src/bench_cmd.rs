//! `guppy bench`: every benchmark. The allocator and controller-tick benchmarks and the
//! workload generator (the timing and the tables are guppy-design's `bench`); the simulator
//! (`sim`, [`crate::sim_cmd::bench`]); the node's control loop alone and its latency over DDS
//! (`loop`, `latency`, [`crate::node_cmd`]).

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Subcommand;
use guppy_control::allocation::Allocator;
use guppy_control::controller::ChassisController;
use guppy_design::bench::workload::{self, Workload};
use guppy_design::bench::{ticks, timing};

use crate::output::json_lines;
use crate::vehicles::Vehicles;
use crate::{InputError, allocator_for};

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
        #[command(flatten)]
        vehicles: Vehicles,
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
        #[command(flatten)]
        vehicles: Vehicles,
        /// Simulated seconds of input (1000 ticks per second).
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// JSON lines instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// How many times faster than real time the full simulator runs, per vehicle.
    Sim(crate::sim_cmd::SimBenchArgs),
    /// The node's control thread alone (no ROS, no CAN) at each rate: wake-up lateness and
    /// overruns.
    Loop(crate::node_cmd::LoopBenchArgs),
    /// The node as a child process, over DDS: odometry -> motor force and cmd_vel ->
    /// wrench_desired round trips (median, p90, p99, max).
    Latency(crate::node_cmd::LatencyBenchArgs),
    /// Write a built-in workload's wrenches as CSV lines to stdout.
    ///
    /// The workload is shaped by the geometry and bounds of the params file or vehicle given
    /// (default: guppy).
    Workload {
        #[command(flatten)]
        vehicles: Vehicles,
        /// Which workload: trajectory or random.
        #[arg(long, value_parser = parse_workload)]
        workload: Workload,
    },
}

/// The allocators of `vehicles` (see [`Vehicles::param_sets`]); only the first when
/// `all_by_default` is false.
fn allocators(
    vehicles: Vehicles,
    all_by_default: bool,
) -> anyhow::Result<Vec<(String, Allocator)>> {
    let mut sets = vehicles.param_sets()?;
    if !all_by_default {
        sets.truncate(1);
    }
    sets.into_iter()
        .map(|(name, p)| Ok((name, allocator_for(&p)?)))
        .collect()
}

/// Runs `guppy bench`.
pub fn run(what: BenchCommand) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match what {
        BenchCommand::Alloc {
            vehicles,
            input,
            workload,
            passes,
            json,
        } => {
            let rows = alloc_rows(vehicles, input.as_deref(), workload, passes)?;
            if json {
                return json_lines(&mut out, &rows);
            }
            timing::print_table(&mut out, &rows).map_err(crate::output::write_error)
        }
        BenchCommand::Tick {
            vehicles,
            seconds,
            json,
        } => {
            let rows = tick_rows(vehicles, seconds)?;
            if json {
                return json_lines(&mut out, &rows);
            }
            ticks::print_tick_table(&mut out, &rows).map_err(crate::output::write_error)
        }
        BenchCommand::Sim(args) => crate::sim_cmd::bench(args),
        BenchCommand::Loop(args) => crate::node_cmd::loop_bench(args),
        BenchCommand::Latency(args) => crate::node_cmd::latency_bench(args),
        BenchCommand::Workload { vehicles, workload } => {
            let (_, allocator) = allocators(vehicles, false)?
                .into_iter()
                .next()
                .context("no vehicle")?;
            let wrenches = workload::generate(workload, &allocator);
            let mut out = std::io::BufWriter::new(out);
            workload::write_csv(&mut out, workload, &wrenches).map_err(crate::output::write_error)
        }
    }
}

/// `guppy bench alloc`'s rows: each vehicle on the file's wrenches or the built-in workloads.
fn alloc_rows(
    vehicles: Vehicles,
    input: Option<&Path>,
    workload: Option<Workload>,
    passes: usize,
) -> anyhow::Result<Vec<timing::BenchRow>> {
    let mut rows = Vec::new();
    for (name, allocator) in allocators(vehicles, true)? {
        if let Some(path) = input {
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

/// `guppy bench tick`'s rows: each vehicle's controller on `seconds` of input.
fn tick_rows(vehicles: Vehicles, seconds: f64) -> anyhow::Result<Vec<ticks::TickTiming>> {
    if !(seconds > 0.0 && seconds <= 3600.0) {
        return Err(InputError(format!("--seconds {seconds} must be in (0, 3600]")).into());
    }
    let inputs = ticks::tick_inputs(seconds);
    let mut rows = Vec::new();
    for (name, params) in vehicles.param_sets()? {
        let mut controller = ChassisController::new(&params).with_context(|| name.clone())?;
        rows.push(ticks::time_ticks(&name, &mut controller, &inputs));
    }
    Ok(rows)
}

fn read_wrench_file(path: &Path) -> anyhow::Result<Vec<nalgebra::Vector6<f64>>> {
    let file = std::fs::File::open(path)
        .map_err(|e| InputError(format!("cannot read {}: {e}", path.display())))?;
    let wrenches = guppy_config::lines::read_wrenches(std::io::BufReader::new(file))
        .with_context(|| path.display().to_string())?;
    if wrenches.is_empty() {
        return Err(InputError(format!("{} holds no wrenches", path.display())).into());
    }
    Ok(wrenches)
}
