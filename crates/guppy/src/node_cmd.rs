//! `guppy node`: the control_chassis ROS 2 node, its loop benchmark and its latency probe.

use std::path::PathBuf;
use std::time::Duration;

use guppy_config::DEFAULT_NODE_NAME;
use guppy_node::bench::{
    LatencyBench, bench_loop, write_loop_footer, write_loop_header, write_loop_row,
};
use guppy_node::config::{NodeConfig, load_config, parse_overrides};
use guppy_node::control::LoopTiming;
use guppy_node::node::{CanChoice, NodeRunOptions, RealtimeOptions, run_node};
use guppy_node::ros_env::RosEnv;

use crate::InputError;

/// Arguments of `guppy node`.
#[derive(clap::Args, Debug)]
pub struct NodeArgs {
    /// ROS 2 params file; give it more than once to layer files (later ones override).
    #[arg(long, value_name = "FILE", required = true)]
    params: Vec<PathBuf>,
    /// Set a parameter over the files: NAME=VALUE (VALUE in YAML), repeatable.
    #[arg(long = "param", short = 'p', value_name = "NAME=VALUE")]
    param: Vec<String>,
    /// Node name (also the params files' key).
    #[arg(long, default_value = DEFAULT_NODE_NAME)]
    node_name: String,
    /// Node namespace.
    #[arg(long, default_value = "/")]
    namespace: String,
    /// SocketCAN interface of the thruster board [default: can_interface from the params].
    #[arg(long, value_name = "IFACE", conflicts_with = "no_can")]
    can: Option<String>,
    /// Drive no thrusters over CAN (the ROS topics only).
    #[arg(long)]
    no_can: bool,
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
    /// Stop after this many seconds (as if SIGTERM arrived).
    #[arg(long, value_name = "S")]
    run_for: Option<f64>,
    /// Benchmark: run only the control thread for S seconds at each --rate-hz and report the
    /// wake-up lateness and overruns (no ROS, no CAN).
    #[arg(long, value_name = "S", conflicts_with = "bench_latency")]
    bench_loop: Option<f64>,
    /// Loop rates for --bench-loop, comma separated.
    #[arg(long, value_name = "HZ", value_delimiter = ',', default_values_t = [1000u32, 2000])]
    rate_hz: Vec<u32>,
    /// Benchmark: start this node (with --no-can unless --bench-can) as a child process and
    /// measure N odometry -> motor force and N cmd_vel -> wrench_desired round trips over DDS;
    /// prints median, p90, p99 and max.
    #[arg(long, value_name = "N")]
    bench_latency: Option<usize>,
    /// sim_publish_hz (keep-alive rate) of the node started by --bench-latency [default: the
    /// params' value].
    #[arg(long, value_name = "HZ")]
    bench_publish_hz: Option<f64>,
    /// The node started by --bench-latency drives this SocketCAN interface (with the params'
    /// CAN settings) instead of running with --no-can.
    #[arg(long, value_name = "IFACE", requires = "bench_latency")]
    bench_can: Option<String>,
    /// Write each odometry flip of --bench-latency to FILE, one a line: its publication time
    /// (CLOCK_REALTIME, s, as candump -L prints) and the sign motor 0's force then takes.
    #[arg(long, value_name = "FILE", requires = "bench_latency")]
    bench_flip_log: Option<PathBuf>,
}

pub(crate) fn seconds(value: Option<f64>, flag: &str) -> anyhow::Result<Option<Duration>> {
    Ok(value
        .map(|s| crate::flags::seconds(s, flag, false))
        .transpose()?)
}

fn load(args: &NodeArgs) -> anyhow::Result<NodeConfig> {
    let overrides = parse_overrides(&args.param)?;
    let config = load_config(&args.params, &args.node_name, &overrides)?;
    crate::output::warn_each("params", &config.warnings);
    Ok(config)
}

/// `guppy node`.
pub fn run_node_cmd(args: NodeArgs) -> anyhow::Result<()> {
    let config = load(&args)?;
    if let Some(secs) = args.bench_loop {
        return loop_bench(&args, &config, secs);
    }
    if let Some(samples) = args.bench_latency {
        return bench_latency(&args, samples);
    }
    let can = if args.no_can {
        CanChoice::None
    } else {
        let iface = args.can.as_ref().unwrap_or(&config.node.can_interface);
        CanChoice::Interface(iface.clone())
    };
    let env = RosEnv::from_env()?;
    let options = NodeRunOptions {
        node_name: args.node_name.clone(),
        namespace: args.namespace.clone(),
        config,
        can,
        realtime: realtime(&args),
        timing: timing(&args),
        run_for: seconds(args.run_for, "--run-for")?,
        stop: Some(crate::stop_on_signals()?),
    };
    let summary = run_node(options, env)?;
    let c = summary.last.counters;
    tracing::info!(
        "stopped: {} ticks, {} overruns, {} saturated ticks, odometry lost {} times, {} \
         messages rejected; every output at zero",
        c.supervisor.ticks,
        c.overruns,
        c.supervisor.saturated_ticks,
        c.supervisor.odom_lost,
        summary.ros.rejected.iter().sum::<u64>()
    );
    Ok(())
}

fn realtime(args: &NodeArgs) -> Option<RealtimeOptions> {
    args.realtime.then_some(RealtimeOptions {
        priority: args.rt_priority,
        cpu: args.cpu,
    })
}

fn timing(args: &NodeArgs) -> LoopTiming {
    LoopTiming {
        spin_ns: args.spin_us * 1000,
    }
}

/// `--bench-loop S`: the control thread alone at each `--rate-hz`, one table row per rate.
fn loop_bench(args: &NodeArgs, config: &NodeConfig, secs: f64) -> anyhow::Result<()> {
    crate::flags::seconds(secs, "--bench-loop", false)?;
    let mut out = std::io::stdout().lock();
    write_loop_header(&mut out, secs, args.realtime, args.spin_us)?;
    for &rate in &args.rate_hz {
        if rate == 0 || rate > 100_000 {
            return Err(InputError(format!("--rate-hz {rate}: must be 1..=100000")).into());
        }
        let result = bench_loop(&config.controller, rate, secs, realtime(args), timing(args))?;
        write_loop_row(&mut out, &result)?;
    }
    write_loop_footer(&mut out)?;
    Ok(())
}

fn bench_latency(args: &NodeArgs, samples: usize) -> anyhow::Result<()> {
    let env = RosEnv::from_env()?;
    let config = load(args)?;
    let publish_hz = args.bench_publish_hz.unwrap_or(config.node.sim_publish_hz);
    let mut node_args = Vec::new();
    for path in &args.params {
        node_args.extend(["--params".to_owned(), path.display().to_string()]);
    }
    for item in &args.param {
        node_args.extend(["--param".to_owned(), item.clone()]);
    }
    node_args.extend([
        "--param".to_owned(),
        format!("sim_publish_hz={publish_hz}"),
        "--node-name".to_owned(),
        args.node_name.clone(),
    ]);
    if args.realtime {
        node_args.push("--realtime".to_owned());
    }
    let bench = LatencyBench {
        exe: std::env::current_exe()?,
        node_args,
        odom_topic: config.node.odom_topic.clone(),
        node_name: format!("/{}", args.node_name),
        samples,
        can: args.bench_can.clone(),
    };
    let results =
        guppy_node::bench::bench_latency(&env, &bench, |what| eprintln!("latency probe: {what}"))?;
    if let Some(path) = &args.bench_flip_log {
        std::fs::write(path, results.odometry.flip_log())
            .map_err(|e| anyhow::anyhow!("--bench-flip-log {}: {e}", path.display()))?;
    }
    print!("{}", results.report(publish_hz, config.controller.dt_us));
    Ok(())
}
