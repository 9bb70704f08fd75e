//! `guppy`: the guppy-control command line.
//!
//! Exit status: 0 on success, 2 when the input (arguments, params file, stdin) is at fault,
//! 1 for any other failure.

mod alloc_cmd;
mod analyze_cmd;
mod bench_cmd;
mod check;
mod excite_cmd;
mod exit;
mod flags;
mod identify_cmd;
mod node_cmd;
mod output;
mod pwm_cmd;
mod replay_cmd;
mod robust_cmd;
mod scenarios_cmd;
mod sim_cmd;
mod sim_node_cmd;
mod state_cmd;
mod t200_cmd;
mod tune_cmd;
mod vehicles;

use anyhow::Context;
use clap::{Parser, Subcommand};
use guppy_config::DEFAULT_NODE_NAME;
use guppy_control::allocation::Allocator;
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
    /// Benchmarks: the allocator, the controller tick, the simulator, the node's loop and its
    /// latency over DDS.
    Bench {
        #[command(subcommand)]
        what: bench_cmd::BenchCommand,
    },
    /// Drive T200 thrusters over SocketCAN from throttle lines on stdin (a bench test tool).
    T200(t200_cmd::Args),
    /// Drive T200 thrusters through ESCs on a PCA9685 over Linux I2C from throttle lines on
    /// stdin (a bench test tool).
    Pwm(pwm_cmd::Args),
    /// The closed-loop scenarios on a simulated vehicle (the main job): metrics table, report,
    /// exit 0 only if every threshold holds. Also open-loop force runs (--open-loop) and the
    /// robustness set (--robust N).
    Sim(sim_cmd::Args),
    /// The scenarios' metrics on a recording of the vehicle (MCAP): hold errors against the
    /// hold target, step responses, saturation, odometry gaps; the same report as `guppy sim`.
    Analyze(analyze_cmd::Args),
    /// Fit the simulator's vehicle model to a recording (odometry and allocated thrusts):
    /// per axis mass, damping; buoyancy; thruster lag. Writes a `guppy sim --model` file.
    Identify(identify_cmd::Args),
    /// Search the gains so that every scenario passes with margin on a simulated vehicle over
    /// several seeds (or on a robustness set, --robust N); writes the params file with only
    /// the tuned lines changed.
    Tune(tune_cmd::Args),
    /// The control_chassis ROS 2 node (DDS, real-time control thread, thrusters on CAN or a
    /// PCA9685).
    Node(node_cmd::NodeArgs),
    /// The simulated vehicle as a ROS 2 node (motor forces in, odometry out), playing
    /// Gazebo's part.
    SimNode(sim_node_cmd::SimNodeArgs),
    /// The identification run over ROS 2: a bounded /cmd_vel sequence (steps and chirps per
    /// axis) for the node to follow while the pool run is recorded; Enter, SIGINT or SIGTERM
    /// stops it with zero commands.
    Excite(excite_cmd::ExciteArgs),
    /// Publish the vehicle state on /state, latched (as a state manager does), until SIGINT
    /// or SIGTERM: for bench tests without the team's state manager.
    State(state_cmd::StateArgs),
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
            if exit::is_broken_pipe(&error) {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {error:#}");
            exit::status(&error)
        }
    }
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

/// A stop flag set by SIGINT or SIGTERM; a second signal while stopping ends the process at
/// once (exit status 130).
pub(crate) fn stop_on_signals_twice_exits()
-> anyhow::Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(signal, 130, std::sync::Arc::clone(&stop))
            .context("installing the signal handler")?;
        signal_hook::flag::register(signal, std::sync::Arc::clone(&stop))
            .context("installing the signal handler")?;
    }
    Ok(stop)
}

/// The allocator of `params` as the controller runs it (disabled motors held at 0 N).
pub(crate) fn allocator_for(
    params: &guppy_control::params::ChassisControllerParams,
) -> anyhow::Result<Allocator> {
    Allocator::from_params_as_run(params).context("allocation problem")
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
        Command::Replay { params, node_name } => replay_cmd::run(&params, &node_name),
        Command::Bench { what } => bench_cmd::run(what),
        Command::T200(args) => t200_cmd::run(args),
        Command::Pwm(args) => pwm_cmd::run(args),
        Command::Sim(args) => sim_cmd::run(args),
        Command::Analyze(args) => analyze_cmd::run(args),
        Command::Identify(args) => identify_cmd::run(args),
        Command::Tune(args) => tune_cmd::run(args),
        Command::Node(args) => node_cmd::run_node_cmd(args),
        Command::SimNode(args) => sim_node_cmd::run_sim_node_cmd(args),
        Command::Excite(args) => excite_cmd::run_excite_cmd(args),
        Command::State(args) => state_cmd::run_state_cmd(args),
    }
}
