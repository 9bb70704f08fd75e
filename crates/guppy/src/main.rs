//! `guppy`: the guppy-control command line.
//!
//! Exit status: 0 on success, 2 when the input (arguments, params file, stdin) is at fault,
//! 1 for any other failure.

mod alloc_cmd;
mod bench;
mod bench_cmd;
mod check;
mod flags;
mod node_cmd;
mod output;
mod replay_cmd;
mod robust_cmd;
mod sim_cmd;
mod sim_node_cmd;
mod t200_cmd;
mod vehicles;

use anyhow::Context;
use clap::{Parser, Subcommand};
use guppy_config::DEFAULT_NODE_NAME;
use guppy_control::allocation::Allocator;
use guppy_control::controller::ChassisController;
use std::path::PathBuf;
use std::process::ExitCode;

/// Chassis controller for small underwater vehicles.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a params file and print what the vehicle can do with it.
    Check {
        /// ROS 2 params YAML file.
        #[arg(long, value_name = "FILE")]
        params: PathBuf,
        /// Node whose `ros__parameters` to read.
        #[arg(long, default_value = DEFAULT_NODE_NAME)]
        node_name: String,
        /// Built-in simulated vehicle whose nominal model the loop margins are computed on
        /// (default: the built-in vehicle of the same robot_mass).
        #[arg(long, value_parser = crate::vehicles::parse)]
        vehicle: Option<guppy_sim::SimVehicle>,
        /// Simulated-vehicle file for the loop margins instead of a built-in one.
        #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
        model: Option<PathBuf>,
    },
    /// Allocate body wrenches from stdin (`Fx Fy Fz Tx Ty Tz` per line) to motor thrusts.
    Alloc {
        /// ROS 2 params YAML file.
        #[arg(long, value_name = "FILE")]
        params: PathBuf,
        /// Node whose `ros__parameters` to read.
        #[arg(long, default_value = DEFAULT_NODE_NAME)]
        node_name: String,
        /// Output format.
        #[arg(long, value_enum, default_value = "csv")]
        format: alloc_cmd::Format,
    },
    /// Run the controller offline over JSON-line inputs from stdin; one JSON line out per tick.
    Replay {
        /// ROS 2 params YAML file.
        #[arg(long, value_name = "FILE")]
        params: PathBuf,
        /// Node whose `ros__parameters` to read.
        #[arg(long, default_value = DEFAULT_NODE_NAME)]
        node_name: String,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: bench_cmd::BenchCommand,
    },
    /// Drive T200 thrusters over SocketCAN from throttle lines on stdin (a bench test tool).
    T200(t200_cmd::Args),
    /// The closed-loop scenarios on a simulated vehicle (the main job): metrics table, report,
    /// exit 0 only if every threshold holds. Also open-loop force runs (--open-loop) and the
    /// simulator benchmark (--bench).
    Sim(sim_cmd::Args),
    /// The control_chassis ROS 2 node (DDS, real-time control thread, CAN); also its loop
    /// and latency benchmarks.
    Node(node_cmd::NodeArgs),
    /// The simulated vehicle as a ROS 2 node (motor forces in, odometry out), playing
    /// Gazebo's part.
    SimNode(sim_node_cmd::SimNodeArgs),
}

/// An error caused by what the user gave us (exit status 2).
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

fn main() -> ExitCode {
    // DDS logs chatter at info; keep it to warnings unless RUST_LOG says otherwise. Their
    // repeated lines are rate-limited (a peer could otherwise make one line per packet).
    guppy_node::log_limit::init_logging("info,rustdds=warn,ros2_client=warn");
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            if is_broken_pipe(&error) {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {error:#}");
            if error.chain().any(input_at_fault) {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// Whether this error (one cause of a chain) says the input is at fault (exit status 2): the
/// binary's own [`InputError`], or a library error whose kind says so.
fn input_at_fault(cause: &(dyn std::error::Error + 'static)) -> bool {
    if cause.is::<InputError>()
        || cause.is::<guppy_config::ConfigError>()
        || cause.is::<guppy_control::controller::ControllerError>()
        || cause.is::<guppy_control::allocation::AllocationError>()
        || cause.is::<guppy_can::drive::ThrottleLineError>()
        || cause.is::<guppy_config::lines::LineError>()
    {
        return true;
    }
    if let Some(e) = cause.downcast_ref::<guppy_node::NodeError>() {
        return e.is_input_error();
    }
    if let Some(e) = cause.downcast_ref::<guppy_sim_node::SimNodeError>() {
        return e.is_input_error();
    }
    if let Some(e) = cause.downcast_ref::<guppy_sim::SimError>() {
        return e.is_input_error();
    }
    cause
        .downcast_ref::<guppy_can::CanError>()
        .is_some_and(|e| e.kind() == guppy_can::ErrorKind::Config)
}

/// A flag set by SIGINT or SIGTERM, for the commands that run until stopped.
pub(crate) fn stop_on_signals() -> anyhow::Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, stop.clone())
            .context("cannot install the SIGINT / SIGTERM handler")?;
    }
    Ok(stop)
}

fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// The allocator of `params` as the controller runs it: disabled motors held at 0 N (both
/// bounds zero), the others taking over their share.
pub(crate) fn allocator_for(
    params: &guppy_control::params::ChassisControllerParams,
) -> anyhow::Result<Allocator> {
    let mut allocator = Allocator::from_params(params).context("allocation problem")?;
    if !params.disabled_motors.is_empty() {
        let held = |bounds: &[f64]| -> Vec<f64> {
            let kept = |(i, &b): (usize, &f64)| {
                if params.disabled_motors.contains(&i) {
                    0.0
                } else {
                    b
                }
            };
            bounds.iter().enumerate().map(kept).collect()
        };
        let lower = held(params.motor_lower_bounds.as_slice());
        let upper = held(params.motor_upper_bounds.as_slice());
        allocator
            .set_bounds(&lower, &upper)
            .context("allocation problem")?;
    }
    Ok(allocator)
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Check {
            params,
            node_name,
            vehicle,
            model,
        } => check::run(&params, &node_name, check::Plant::new(vehicle, model)),
        Command::Alloc {
            params,
            node_name,
            format,
        } => {
            let loaded = vehicles::load(&params, &node_name)?;
            let mut allocator = allocator_for(&loaded.params)?;
            let stdin = std::io::stdin().lock();
            let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
            alloc_cmd::run(&mut allocator, stdin, &mut stdout, format)
        }
        Command::Replay { params, node_name } => {
            let loaded = vehicles::load(&params, &node_name)?;
            let mut controller = ChassisController::new(&loaded.params)
                .with_context(|| params.display().to_string())?;
            let stdin = std::io::stdin().lock();
            let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
            replay_cmd::run(&mut controller, stdin, &mut stdout)
        }
        Command::Bench { what } => bench_cmd::run(what),
        Command::T200(args) => t200_cmd::run(args),
        Command::Sim(args) => sim_cmd::run(args),
        Command::Node(args) => node_cmd::run_node_cmd(args),
        Command::SimNode(args) => sim_node_cmd::run_sim_node_cmd(args),
    }
}
