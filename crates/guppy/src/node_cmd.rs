//! `guppy node`: the control_chassis ROS 2 node; `guppy bench loop` and `guppy bench latency`:
//! its control loop alone and its latency over DDS.

use std::path::PathBuf;
use std::time::Duration;

use guppy_config::DEFAULT_NODE_NAME;
use guppy_node::bench::{
    LatencyBench, bench_loop, write_loop_footer, write_loop_header, write_loop_row,
};
use guppy_node::config::{NodeConfig, load_config, parse_overrides};
use guppy_node::control::LoopTiming;
use guppy_node::node::{NodeRunOptions, RealtimeOptions, run_node};
use guppy_node::ros_env::RosEnv;
use guppy_node::thrusters::{OutputChoice, outputs_at_stop};

use crate::InputError;

/// The node's configuration and control-thread options: `guppy node` and the benchmarks that
/// run its loop (`guppy bench loop`, `guppy bench latency`) take the same.
#[derive(clap::Args, Debug)]
pub struct NodeSetup {
    /// ROS 2 params file; give it more than once to layer files (later ones override).
    #[arg(long, value_name = "FILE", required = true)]
    params: Vec<PathBuf>,
    /// Set a parameter over the files: NAME=VALUE (VALUE in YAML), repeatable.
    #[arg(long = "param", short = 'p', value_name = "NAME=VALUE")]
    param: Vec<String>,
    /// Node name (also the params files' key).
    #[arg(long, default_value = DEFAULT_NODE_NAME)]
    node_name: String,
    /// Run the control thread real-time: SCHED_FIFO, mlockall, pinned to a CPU. Warns for
    /// each part the system refuses and carries on.
    #[arg(long)]
    realtime: bool,
    /// SCHED_FIFO priority with --realtime.
    #[arg(long, default_value_t = 80, value_parser = clap::value_parser!(i32).range(1..=99))]
    rt_priority: i32,
    /// CPU for the control thread with --realtime [default: the last CPU].
    #[arg(long, value_name = "N")]
    cpu: Option<usize>,
    /// Busy-wait this many microseconds before each deadline (trades CPU for jitter).
    #[arg(long, value_name = "US", default_value_t = 0)]
    spin_us: u64,
}

/// Arguments of `guppy node`.
#[derive(clap::Args, Debug)]
pub struct NodeArgs {
    #[command(flatten)]
    setup: NodeSetup,
    /// Node namespace.
    #[arg(long, default_value = "/")]
    namespace: String,
    /// SocketCAN interface of the thruster board [default: can_interface from the params].
    #[arg(long, value_name = "IFACE", conflicts_with = "no_can")]
    can: Option<String>,
    /// Drive no thrusters (the ROS topics only), whatever thruster_output says.
    #[arg(long)]
    no_can: bool,
    /// Stop after this many seconds (as if SIGTERM arrived).
    #[arg(long, value_name = "S")]
    run_for: Option<f64>,
}

/// Arguments of `guppy bench loop`.
#[derive(clap::Args, Debug)]
pub struct LoopBenchArgs {
    #[command(flatten)]
    setup: NodeSetup,
    /// Seconds of ticks at each rate.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    seconds: f64,
    /// Loop rates, comma separated.
    #[arg(long, value_name = "HZ", value_delimiter = ',', default_values_t = [1000u32, 2000])]
    rate_hz: Vec<u32>,
}

/// Arguments of `guppy bench latency`.
#[derive(clap::Args, Debug)]
pub struct LatencyBenchArgs {
    #[command(flatten)]
    setup: NodeSetup,
    /// Round trips measured per path (odometry -> motor force, cmd_vel -> wrench_desired).
    #[arg(long, value_name = "N", default_value_t = 1000)]
    samples: usize,
    /// sim_publish_hz (keep-alive rate) of the node under test [default: the params' value].
    #[arg(long, value_name = "HZ")]
    publish_hz: Option<f64>,
    /// The node under test drives this SocketCAN interface (with the params' CAN settings)
    /// instead of running with --no-can.
    #[arg(long, value_name = "IFACE")]
    can: Option<String>,
    /// Write each odometry flip to FILE, one a line: its publication time (CLOCK_REALTIME, s,
    /// as candump -L prints) and the sign motor 0's force then takes.
    #[arg(long, value_name = "FILE")]
    flip_log: Option<PathBuf>,
}

pub(crate) fn seconds(value: Option<f64>, flag: &str) -> anyhow::Result<Option<Duration>> {
    Ok(value
        .map(|s| crate::flags::seconds(s, flag, false))
        .transpose()?)
}

fn load(args: &NodeSetup) -> anyhow::Result<NodeConfig> {
    let overrides = parse_overrides(&args.param)?;
    let config = load_config(&args.params, &args.node_name, &overrides)?;
    crate::output::warn_each("params", &config.warnings);
    Ok(config)
}

/// `guppy node`.
pub fn run_node_cmd(args: NodeArgs) -> anyhow::Result<()> {
    let config = load(&args.setup)?;
    let output = OutputChoice::from_flags(args.no_can, args.can.as_deref(), &config)?;
    let env = RosEnv::from_env()?;
    let options = NodeRunOptions {
        node_name: args.setup.node_name.clone(),
        namespace: args.namespace.clone(),
        config,
        output,
        realtime: realtime(&args.setup),
        timing: timing(&args.setup),
        run_for: seconds(args.run_for, "--run-for")?,
        stop: Some(crate::stop_on_signals()?),
    };
    let summary = run_node(options, env)?;
    let c = summary.last.counters;
    let (confirmed, outputs) = outputs_at_stop(&summary.last);
    let line = format!(
        "stopped: {} ticks, {} overruns, {} saturated ticks, odometry lost {} times, {} \
         messages rejected; {outputs}",
        c.supervisor.ticks,
        c.overruns,
        c.supervisor.saturated_ticks,
        c.supervisor.odom_lost,
        summary.ros.rejected.iter().sum::<u64>()
    );
    if confirmed {
        tracing::info!("{line}");
    } else {
        tracing::warn!("{line}");
    }
    Ok(())
}

/// The output the params name, `--can` naming the board's interface (only with
/// `thruster_output: can`).
fn realtime(args: &NodeSetup) -> Option<RealtimeOptions> {
    args.realtime.then_some(RealtimeOptions {
        priority: args.rt_priority,
        cpu: args.cpu,
    })
}

fn timing(args: &NodeSetup) -> LoopTiming {
    LoopTiming {
        spin_ns: args.spin_us * 1000,
    }
}

/// `guppy bench loop`: the control thread alone (no ROS, no CAN) at each `--rate-hz`, one
/// table row per rate.
pub fn loop_bench(args: LoopBenchArgs) -> anyhow::Result<()> {
    let setup = &args.setup;
    let config = load(setup)?;
    crate::flags::seconds(args.seconds, "--seconds", false)?;
    let mut out = std::io::stdout().lock();
    write_loop_header(&mut out, args.seconds, setup.realtime, setup.spin_us)?;
    for &rate in &args.rate_hz {
        if rate == 0 || rate > 100_000 {
            return Err(InputError(format!("--rate-hz {rate}: must be 1..=100000")).into());
        }
        let result = bench_loop(
            &config.controller,
            rate,
            args.seconds,
            realtime(setup),
            timing(setup),
        )?;
        write_loop_row(&mut out, &result)?;
    }
    write_loop_footer(&mut out)?;
    Ok(())
}

/// `guppy bench latency`: this binary's node as a child process (with --no-can unless
/// `--can`), N odometry -> motor force and N cmd_vel -> wrench_desired round trips over DDS;
/// median, p90, p99 and max.
pub fn latency_bench(args: LatencyBenchArgs) -> anyhow::Result<()> {
    let setup = &args.setup;
    if args.samples == 0 {
        return Err(InputError("--samples 0: must be at least 1".to_owned()).into());
    }
    let env = RosEnv::from_env()?;
    let config = load(setup)?;
    let publish_hz = args.publish_hz.unwrap_or(config.node.sim_publish_hz);
    let mut node_args = Vec::new();
    for path in &setup.params {
        node_args.extend(["--params".to_owned(), path.display().to_string()]);
    }
    for item in &setup.param {
        node_args.extend(["--param".to_owned(), item.clone()]);
    }
    node_args.extend([
        "--param".to_owned(),
        format!("sim_publish_hz={publish_hz}"),
        "--node-name".to_owned(),
        setup.node_name.clone(),
    ]);
    if setup.realtime {
        node_args.push("--realtime".to_owned());
    }
    let bench = LatencyBench {
        exe: std::env::current_exe()?,
        node_args,
        odom_topic: config.node.odom_topic.clone(),
        node_name: format!("/{}", setup.node_name),
        samples: args.samples,
        can: args.can.clone(),
    };
    let results =
        guppy_node::bench::bench_latency(&env, &bench, |what| eprintln!("latency probe: {what}"))?;
    if let Some(path) = &args.flip_log {
        std::fs::write(path, results.odometry.flip_log())
            .map_err(|e| anyhow::anyhow!("--flip-log {}: {e}", path.display()))?;
    }
    print!("{}", results.report(publish_hz, config.controller.dt_us));
    Ok(())
}
