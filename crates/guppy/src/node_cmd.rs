//! `guppy node`: the control_chassis ROS 2 node, its loop benchmark and its latency probe.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Child, Command};
use std::time::Duration;

use guppy_config::DEFAULT_NODE_NAME;
use guppy_node::bench::{
    bench_loop, probe_latency, write_loop_footer, write_loop_header, write_loop_row,
};
use guppy_node::config::{NodeConfig, load_config, parse_overrides};
use guppy_node::control::LoopTiming;
use guppy_node::diagnostics::Percentiles;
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
    /// Benchmark: start this node (with --no-can) as a child process and measure N odometry ->
    /// motor force round trips over DDS; prints median and p99.
    #[arg(long, value_name = "N")]
    bench_latency: Option<usize>,
    /// sim_publish_hz of the node started by --bench-latency.
    #[arg(long, value_name = "HZ", default_value_t = 1000.0)]
    bench_publish_hz: f64,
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

fn us(ns: u64) -> String {
    format!("{:.1}", ns as f64 / 1000.0)
}

/// Stops the child node with SIGTERM when dropped (and waits for it).
struct ChildNode(Child);

impl Drop for ChildNode {
    fn drop(&mut self) {
        if let Ok(pid) = i32::try_from(self.0.id()) {
            // SAFETY: kill(2) on our own child's pid, which `wait` below has not reaped yet.
            unsafe { libc::kill(pid, libc::SIGTERM) };
        }
        let _ = self.0.wait();
    }
}

fn bench_latency(args: &NodeArgs, samples: usize) -> anyhow::Result<()> {
    let env = RosEnv::from_env()?;
    let exe = std::env::current_exe()?;
    let mut command = Command::new(exe);
    command.arg("node").arg("--no-can");
    for path in &args.params {
        command.arg("--params").arg(path);
    }
    for item in &args.param {
        command.arg("--param").arg(item);
    }
    command
        .arg("--param")
        .arg(format!("sim_publish_hz={}", args.bench_publish_hz))
        .arg("--node-name")
        .arg(&args.node_name);
    if args.realtime {
        command.arg("--realtime");
    }
    let config = load(args)?;
    eprintln!("starting the node: {command:?}");
    let _child = ChildNode(command.spawn()?);
    let result = probe_latency(
        &env,
        &config.node.odom_topic,
        samples,
        Duration::from_millis(50),
        |what| eprintln!("latency probe: {what}"),
    )?;
    let p = result.percentiles();
    let first = Percentiles::of(&mut result.first_message_ns.clone());
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "odometry -> motor force over DDS (loopback), {} samples, {} timeouts, node \
         sim_publish_hz {}, dt_us {}: median {} us, p99 {} us, max {} us",
        p.count,
        result.timeouts,
        args.bench_publish_hz,
        config.controller.dt_us,
        us(p.p50),
        us(p.p99),
        us(p.max)
    )?;
    writeln!(
        out,
        "  first force message of any sign after the odometry: median {} us, p99 {} us; {} \
         messages still of the old sign ({:.2} per sample)",
        us(first.p50),
        us(first.p99),
        result.stale_messages,
        result.stale_messages as f64 / p.count.max(1) as f64
    )?;
    out.flush()?;
    Ok(())
}
