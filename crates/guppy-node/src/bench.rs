//! Benchmarks (commands, never tests):
//! - [`bench_loop`]: the control thread alone at a given rate for N seconds, reporting the
//!   wake-up lateness p50 / p99 / max, the tick cost and the overruns, with or without
//!   `--realtime`. A feeder thread stands in for the ROS side (odometry at 50 Hz, each sample
//!   waking the loop, HOLDING), so every tick runs the whole control law.
//! - [`bench_latency`]: starts the node as a child process and runs [`probe_latency`]: the DDS
//!   round trips of a running node, odometry in -> motor force out and `/cmd_vel` in ->
//!   `wrench_desired` out, measured by a separate participant on the same host. The child
//!   runs with command shaping off ([`UNSHAPED`]): a shaped reference ramps through a sign
//!   flip by design (0.4 m/s^2 takes 1.5 s from +0.3 to -0.3 m/s), which is the control
//!   law's choice, not the delay from a message to the tick that uses it.
//!   Each flip's publication time is kept on `CLOCK_REALTIME` ([`Flip`],
//!   [`LatencyResult::flip_log`]), so a node driving CAN can be timed to its frames by
//!   candump's timestamps (the kernel test does, on vcan0).
//! - [`write_loop_header`], [`write_loop_row`], [`write_loop_footer`]: the loop benchmark's
//!   table.

mod loop_table;

pub use loop_table::{write_loop_footer, write_loop_header, write_loop_row};

use std::path::PathBuf;
use std::process::{Child, Command};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use guppy_control::controller::{ChassisController, Odometry};
use guppy_control::params::ChassisControllerParams;
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::geometry_msgs::{Twist, WrenchStamped};
use guppy_msgs::guppy_msgs::State;
use guppy_msgs::nav_msgs;
use guppy_msgs::std_msgs::Float32;
use guppy_msgs::topics::{CMD_VEL_TOPIC, WRENCH_DESIRED_TOPIC};
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use ros2_client::{NodeName, NodeOptions, Publisher, Subscription};

use crate::clock::{make_current_thread_realtime, minimise_timer_slack, mono_ns};
use crate::control::{ControlLoop, LoopTiming, NoThrusters};
use crate::diagnostics::Percentiles;
use crate::error::{NodeError, ros};
use crate::node::{RealtimeOptions, log_realtime_report, motor_force_topic};
use crate::ros_env::{RosEnv, default_qos, latched_qos, ros_name, type_name};
use crate::shared::{LoopOutputs, RosEnds, Stamped, channels};
use guppy_control::VehicleState;
use guppy_control::supervisor::SupervisorSettings;

/// Result of one loop benchmark run.
#[derive(Clone, Copy, Debug)]
pub struct LoopBenchResult {
    /// Loop rate asked for (Hz).
    pub rate_hz: u32,
    /// Seconds run.
    pub seconds: f64,
    /// Whether `--realtime` was asked for and fully granted.
    pub realtime: Option<bool>,
    /// Busy-wait before each deadline (ns).
    pub spin_ns: u64,
    /// Ticks run.
    pub ticks: u64,
    /// Ticks in which the controller drove the thrusters.
    pub active_ticks: u64,
    /// Wake-up lateness (ns).
    pub lateness: Percentiles,
    /// Time from wake-up to the end of the tick (ns).
    pub tick_cost: Percentiles,
    /// Overruns.
    pub overruns: u64,
}

/// Runs the control thread at `rate_hz` for `seconds`.
pub fn bench_loop(
    params: &ChassisControllerParams,
    rate_hz: u32,
    seconds: f64,
    realtime: Option<RealtimeOptions>,
    timing: LoopTiming,
) -> Result<LoopBenchResult, NodeError> {
    let mut params = params.clone();
    params.dt_us = (1_000_000 / rate_hz.max(1)).max(1);
    let controller = ChassisController::new(&params)?;
    let motors = controller.motor_count();
    let (mut ros_ends, control_ends) = channels(LoopOutputs::initial(
        motors,
        VehicleState::Holding,
        u64::from(params.dt_us) * 1000,
    ))
    .map_err(|e| NodeError::Thread(format!("the outputs-ready eventfd: {e}")))?;
    let expected = (seconds * f64::from(rate_hz) * 1.2) as usize + 1000;
    let stop = ros_ends.stop.clone();
    let handle = std::thread::Builder::new()
        .name("control".to_owned())
        .spawn(move || {
            minimise_timer_slack();
            let report = realtime.map(|rt| make_current_thread_realtime(rt.priority, rt.cpu));
            let mut lateness: Vec<u64> = Vec::with_capacity(expected);
            let mut cost: Vec<u64> = Vec::with_capacity(expected);
            let mut control = ControlLoop::new(
                controller,
                control_ends,
                NoThrusters,
                SupervisorSettings {
                    initial_state: VehicleState::Holding,
                    ..SupervisorSettings::default()
                },
            );
            let last = control.run(timing, |late, tick| {
                if lateness.len() < lateness.capacity() {
                    lateness.push(late);
                    cost.push(tick);
                }
            });
            (report, lateness, cost, last)
        })
        .map_err(|e| NodeError::Thread(format!("cannot start the control thread: {e}")))?;

    feed(&mut ros_ends, seconds);
    stop.store(true, Ordering::Release);
    let (report, mut lateness, mut cost, last) = handle
        .join()
        .map_err(|_| NodeError::Thread("the control thread panicked".to_owned()))?;
    if let Some(report) = &report {
        log_realtime_report(report);
    }
    Ok(LoopBenchResult {
        rate_hz,
        seconds,
        realtime: report.as_ref().map(|r| r.all_granted()),
        spin_ns: timing.spin_ns,
        ticks: last.counters.supervisor.ticks,
        active_ticks: last.counters.supervisor.ticks - last.counters.supervisor.odom_stale_ticks,
        lateness: Percentiles::of(&mut lateness),
        tick_cost: Percentiles::of(&mut cost),
        overruns: last.counters.overruns,
    })
}

/// The feeder for `seconds` (s): odometry at 50 Hz and the HOLDING state, as the ROS side
/// would write them (each sample notified, so the loop ticks it at once between its grid
/// ticks); the lateness reports are drained so the queue never fills.
fn feed(ros_ends: &mut RosEnds, seconds: f64) {
    ros_ends.state.write(Stamped {
        value: Some(VehicleState::Holding),
        received_ns: mono_ns(),
    });
    let started = Instant::now();
    while started.elapsed().as_secs_f64() < seconds {
        let t = started.elapsed().as_secs_f64();
        ros_ends.odom.write(Stamped {
            value: Odometry {
                position: Vector3::new(0.01 * (t * 0.7).sin(), 0.0, -1.0),
                orientation: *UnitQuaternion::from_euler_angles(0.0, 0.0, 0.05 * t.sin())
                    .quaternion(),
                twist: Vector6::new(0.05 * (t * 1.3).sin(), 0.0, 0.0, 0.0, 0.0, 0.0),
            },
            received_ns: mono_ns(),
        });
        // As the ROS side does: each sample wakes the loop for a tick of its own.
        ros_ends.wake.notify();
        while ros_ends.lateness.pop().is_ok() {}
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// One flip of the probe's input, for pairing with what an outside observer saw (e.g.
/// candump's receive timestamps of the node's CAN frames, on the same clock).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flip {
    /// `CLOCK_REALTIME` just before the flipped input was published (ns since the Unix epoch).
    pub published_unix_ns: u64,
    /// Sign (+1 or -1) the watched output takes after the flip: for odometry, that of motor
    /// 0's force, so also of its throttle.
    pub expected_sign: f64,
}

/// Result of one path of the latency probe.
#[derive(Clone, Debug, Default)]
pub struct LatencyResult {
    /// Every flip published, in order (answered or timed out).
    pub flips: Vec<Flip>,
    /// Latencies measured (input published -> first output of the new sign received), ns.
    pub latencies_ns: Vec<u64>,
    /// Samples that got no answer within the timeout.
    pub timeouts: u64,
    /// Time to the first output message of any sign after each publication (ns).
    pub first_message_ns: Vec<u64>,
    /// Output messages that still carried the old sign, over all samples.
    pub stale_messages: u64,
}

impl LatencyResult {
    /// Percentiles (ns).
    pub fn percentiles(&self) -> Percentiles {
        let mut samples = self.latencies_ns.clone();
        Percentiles::of(&mut samples)
    }

    /// Percentiles of the first message of any sign (ns).
    pub fn first_percentiles(&self) -> Percentiles {
        let mut samples = self.first_message_ns.clone();
        Percentiles::of(&mut samples)
    }

    /// The flips as text, one a line: publication time as `CLOCK_REALTIME` seconds with 9
    /// decimals (candump's `-L` timestamps use the same clock and unit), then the expected sign
    /// (`+1` or `-1`).
    pub fn flip_log(&self) -> String {
        self.flips
            .iter()
            .map(|f| {
                format!(
                    "{}.{:09} {:+}\n",
                    f.published_unix_ns / 1_000_000_000,
                    f.published_unix_ns % 1_000_000_000,
                    f.expected_sign
                )
            })
            .collect()
    }
}

/// `CLOCK_REALTIME` now (ns since the Unix epoch; 0 if the clock is before it).
fn realtime_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Both paths the probe measures.
#[derive(Clone, Debug, Default)]
pub struct LatencyResults {
    /// Odometry (surge speed flipped) -> `/sim/motor_forces/m_0`.
    pub odometry: LatencyResult,
    /// `/cmd_vel` (surge flipped) -> `<node>/wrench_desired` (its force x).
    pub cmd_vel: LatencyResult,
}

/// Which input the probe flips and which output it watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    OdometryToForce,
    CmdVelToWrench,
}

/// Surge speed of the probe's flips (m/s).
const SURGE: f64 = 0.3;

fn odom_with_surge(u: f64) -> nav_msgs::Odometry {
    nav_msgs::Odometry::from_state(
        Time::now(),
        &Vector3::new(0.0, 0.0, -1.0),
        &UnitQuaternion::identity(),
        &Vector6::new(u, 0.0, 0.0, 0.0, 0.0, 0.0),
    )
}

fn cmd_with_surge(u: f64) -> Twist {
    Twist::from(&Vector6::new(u, 0.0, 0.0, 0.0, 0.0, 0.0))
}

/// Measures a running node's latencies over DDS: publishes the HOLDING state, then flips
/// (a) the surge speed of the odometry (the velocity loop then flips the sign of motor 0's
/// force) and (b) the surge of `/cmd_vel`, odometry at rest (which flips the sign of
/// `wrench_desired`'s force x), timing each flip from publication to the first output of the
/// new sign. `samples` flips per path, one every `gap` plus 0-10 ms; both inputs are
/// republished every 10 ms in between, so neither watchdog fires. `node` is the node's fully
/// qualified name (its wrench topics are under it).
pub fn probe_latency(
    env: &RosEnv,
    odom_topic: &str,
    node: &str,
    samples: usize,
    gap: Duration,
    on_progress: impl Fn(&str),
) -> Result<LatencyResults, NodeError> {
    let probe = Probe::open(env, odom_topic, node)?;
    on_progress("waiting for the node's motor forces");
    let force_sign = probe.calibrate()?;
    on_progress("measuring odometry -> motor force");
    let odometry = probe.measure(Path::OdometryToForce, force_sign, samples, gap)?;
    on_progress("measuring cmd_vel -> wrench_desired");
    let cmd_vel = probe.measure(Path::CmdVelToWrench, 1.0, samples, gap)?;
    Ok(LatencyResults { odometry, cmd_vel })
}

/// The probe's own participant: odometry, `/cmd_vel` and state out, motor 0's force and the
/// desired wrench in.
struct Probe {
    odom_pub: Publisher<nav_msgs::Odometry>,
    cmd_pub: Publisher<Twist>,
    state_pub: Publisher<State>,
    force_sub: Subscription<Float32>,
    wrench_sub: Subscription<WrenchStamped>,
    /// Kept alive while its publishers and subscriptions are used, and dropped after them
    /// (fields drop in declaration order).
    _node: ros2_client::Node,
}

impl Probe {
    /// Joins the domain of `env` and publishes the HOLDING state once.
    fn open(env: &RosEnv, odom_topic: &str, node_name: &str) -> Result<Self, NodeError> {
        let context = env.context()?;
        let mut node = context
            .new_node(
                NodeName::new("/", "guppy_latency_probe").map_err(ros("name"))?,
                NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .map_err(ros("node"))?;
        let topic = |node: &mut ros2_client::Node, name: &str, type_name| {
            node.create_topic(&ros_name(name)?, type_name, &default_qos())
                .map_err(ros("topic"))
        };
        let odom_t = topic(&mut node, odom_topic, type_name::<nav_msgs::Odometry>())?;
        let cmd_t = topic(&mut node, CMD_VEL_TOPIC, type_name::<Twist>())?;
        let wrench_name = format!("{}/{WRENCH_DESIRED_TOPIC}", node_name.trim_end_matches('/'));
        let wrench_t = topic(&mut node, &wrench_name, type_name::<WrenchStamped>())?;
        let state_t = node
            .create_topic(&ros_name("/state")?, type_name::<State>(), &latched_qos())
            .map_err(ros("topic"))?;
        let force_t = motor_force_topic(&node, 0)?;
        let probe = Self {
            odom_pub: node
                .create_publisher(&odom_t, None)
                .map_err(ros("publisher"))?,
            cmd_pub: node
                .create_publisher(&cmd_t, None)
                .map_err(ros("publisher"))?,
            state_pub: node
                .create_publisher(&state_t, Some(latched_qos()))
                .map_err(ros("publisher"))?,
            force_sub: node
                .create_subscription(&force_t, Some(default_qos()))
                .map_err(ros("subscription"))?,
            wrench_sub: node
                .create_subscription(&wrench_t, Some(default_qos()))
                .map_err(ros("subscription"))?,
            _node: node,
        };
        probe.publish_holding();
        Ok(probe)
    }

    fn publish_holding(&self) {
        let _ = self.state_pub.publish(State {
            state: State::HOLDING,
        });
    }

    /// The next output of `path` waiting, oldest first: motor 0's force (N) or the desired
    /// wrench's force x (N).
    fn take(&self, path: Path) -> Option<f64> {
        match path {
            Path::OdometryToForce => match self.force_sub.take() {
                Ok(Some((msg, _))) => Some(f64::from(msg.data)),
                _ => None,
            },
            Path::CmdVelToWrench => match self.wrench_sub.take() {
                Ok(Some((msg, _))) => Some(msg.wrench.force.x),
                _ => None,
            },
        }
    }

    /// Drops every waiting output of `path`; returns the last one.
    fn drain(&self, path: Path) -> Option<f64> {
        let mut last = None;
        while let Some(value) = self.take(path) {
            last = Some(value);
        }
        last
    }

    /// Discovery and calibration: the sign of motor 0's force for a positive surge speed.
    fn calibrate(&self) -> Result<f64, NodeError> {
        let mut deadline = Instant::now() + Duration::from_secs(20);
        let mut positive_sign = None;
        while Instant::now() < deadline {
            self.publish_holding();
            let _ = self.odom_pub.publish(odom_with_surge(SURGE));
            std::thread::sleep(Duration::from_millis(20));
            let _ = self.drain(Path::CmdVelToWrench);
            if let Some(last) = self.drain(Path::OdometryToForce)
                && last.abs() > 1.0
            {
                // Keep going half a second after the first answer so the node is settled
                // (discovery of all its endpoints may take longer than the first one's).
                if positive_sign.is_none() {
                    deadline = deadline.min(Instant::now() + Duration::from_millis(500));
                }
                positive_sign = Some(last.signum());
            }
        }
        positive_sign.ok_or_else(|| {
            NodeError::Ros(
                "no motor force above 1 N arrived in 20 s: is the node running, on the same \
                 ROS_DOMAIN_ID, in HOLDING?"
                    .to_owned(),
            )
        })
    }

    /// `samples` flips of `path`'s input; `sign` is the output's sign for a positive surge.
    fn measure(
        &self,
        path: Path,
        sign: f64,
        samples: usize,
        gap: Duration,
    ) -> Result<LatencyResult, NodeError> {
        let mut result = LatencyResult::default();
        let mut surge = SURGE;
        let mut jitter = 0x853c_49e6_748f_ea9b_u64;
        self.keep_fresh(path, surge, Instant::now() + Duration::from_millis(500));
        for _ in 0..samples {
            surge = -surge;
            self.time_flip(path, surge, sign * surge.signum(), &mut result)?;
            // Keep the inputs fresh until the next flip, after `gap` plus a pseudo-random
            // 0-10 ms so the flips do not lock to the phase of the node's tick and timers.
            jitter = jitter
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let until = Instant::now() + gap + Duration::from_micros((jitter >> 33) % 10_000);
            self.keep_fresh(path, surge, until);
        }
        Ok(result)
    }

    /// Publishes `path`'s input with surge `surge` (m/s): odometry moving, or `/cmd_vel`.
    fn publish_input(&self, path: Path, surge: f64) -> Result<(), NodeError> {
        match path {
            Path::OdometryToForce => self
                .odom_pub
                .publish(odom_with_surge(surge))
                .map_err(ros("publish")),
            Path::CmdVelToWrench => self
                .cmd_pub
                .publish(cmd_with_surge(surge))
                .map_err(ros("publish")),
        }
    }

    /// Publishes the flipped input and times the first output of sign `expected` (1 s
    /// timeout), adding the sample or the timeout to `result`.
    fn time_flip(
        &self,
        path: Path,
        surge: f64,
        expected: f64,
        result: &mut LatencyResult,
    ) -> Result<(), NodeError> {
        let _ = self.drain(path);
        let published_unix_ns = realtime_ns();
        let sent = Instant::now();
        self.publish_input(path, surge)?;
        result.flips.push(Flip {
            published_unix_ns,
            expected_sign: expected,
        });
        let timeout = sent + Duration::from_secs(1);
        let mut got = None;
        let mut first = None;
        let mut stale = 0u64;
        while Instant::now() < timeout && got.is_none() {
            while let Some(value) = self.take(path) {
                first.get_or_insert_with(|| sent.elapsed());
                if value.abs() > 1.0 && value.signum() == expected {
                    got = Some(sent.elapsed());
                    break;
                }
                stale += 1;
            }
            if got.is_none() {
                std::thread::sleep(Duration::from_micros(20));
            }
        }
        match got {
            Some(latency) => {
                result.latencies_ns.push(latency.as_nanos() as u64);
                result
                    .first_message_ns
                    .push(first.unwrap_or(latency).as_nanos() as u64);
                result.stale_messages += stale;
            }
            None => result.timeouts += 1,
        }
        Ok(())
    }

    /// Republishes the inputs every 10 ms until `until`: `path`'s with surge `surge`, the
    /// other at rest (odometry) or none (`/cmd_vel` while odometry is measured).
    fn keep_fresh(&self, path: Path, surge: f64, until: Instant) {
        // The last sleep ends at `until` exactly, not on a 10 ms step, which would lock the
        // flips to the phase of the replies; and nothing is published at `until`, so the flip
        // that follows does not come a few microseconds after another input (the node then
        // publishes once for both, at most one publication per 0.5 ms).
        loop {
            let left = until.saturating_duration_since(Instant::now());
            if left <= Duration::from_millis(10) {
                std::thread::sleep(left);
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
            match path {
                Path::OdometryToForce => {
                    let _ = self.odom_pub.publish(odom_with_surge(surge));
                }
                Path::CmdVelToWrench => {
                    let _ = self.odom_pub.publish(odom_with_surge(0.0));
                    let _ = self.cmd_pub.publish(cmd_with_surge(surge));
                }
            }
        }
    }
}

/// What `guppy bench latency` runs.
#[derive(Clone, Debug)]
pub struct LatencyBench {
    /// The `guppy` executable that runs the node.
    pub exe: PathBuf,
    /// Arguments after `guppy node --no-can` or `--can IFACE` (params files, overrides, node
    /// name, ...).
    pub node_args: Vec<String>,
    /// The node's odometry topic.
    pub odom_topic: String,
    /// The node's fully qualified name (its wrench topics are under it).
    pub node_name: String,
    /// Flips per path.
    pub samples: usize,
    /// SocketCAN interface the node drives (`--can IFACE`); `None` runs it with `--no-can`.
    pub can: Option<String>,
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

/// The overrides that turn command shaping and the acceleration feed-forward off in the
/// latency probe's node (after the caller's own arguments, so they win).
pub const UNSHAPED: [&str; 6] = [
    "--param",
    "velocity_acceleration_limit=[0, 0, 0, 0, 0, 0]",
    "--param",
    "velocity_jerk_limit=[0, 0, 0, 0, 0, 0]",
    "--param",
    "total_mass_inertia=[0, 0, 0, 0, 0, 0]",
];

/// Starts the node of `bench` (with `--no-can` or `--can IFACE`, shaping off: [`UNSHAPED`]) as
/// a child process, probes both latency paths (flips 50 ms apart plus jitter) and stops it.
/// Progress goes to `on_progress`.
pub fn bench_latency(
    env: &RosEnv,
    bench: &LatencyBench,
    on_progress: impl Fn(&str),
) -> Result<LatencyResults, NodeError> {
    let mut command = Command::new(&bench.exe);
    command.arg("node");
    match &bench.can {
        Some(iface) => command.args(["--can", iface]),
        None => command.arg("--no-can"),
    };
    command.args(&bench.node_args).args(UNSHAPED);
    on_progress(&format!("starting the node: {command:?}"));
    let mut child = ChildNode(
        command
            .spawn()
            .map_err(|e| NodeError::Thread(format!("cannot start {:?}: {e}", bench.exe)))?,
    );
    let results = probe_latency(
        env,
        &bench.odom_topic,
        &bench.node_name,
        bench.samples,
        Duration::from_millis(50),
        on_progress,
    );
    // A node that could not start (e.g. a missing CAN interface) has said why on its stderr;
    // say that it ended rather than only that it never answered.
    if results.is_err()
        && let Ok(Some(status)) = child.0.try_wait()
    {
        return Err(NodeError::Thread(format!(
            "the node the probe started ended ({status}) before it was measured; its own \
             error is above"
        )));
    }
    results
}

fn us(ns: u64) -> String {
    format!("{:.1}", ns as f64 / 1000.0)
}

impl LatencyResults {
    /// The report `guppy bench latency` prints: per path, samples, timeouts, median,
    /// p90, p99 and max (us), and the first message of any sign.
    pub fn report(&self, sim_publish_hz: f64, dt_us: u32) -> String {
        let mut text = format!(
            "# DDS latency on loopback, node sim_publish_hz {sim_publish_hz} (keep-alive), \
             dt_us {dt_us}; us\n{:<28} {:>7} {:>8} {:>9} {:>9} {:>9} {:>9} {:>11} {:>6}\n",
            "path", "samples", "timeouts", "median", "p90", "p99", "max", "first_p50", "stale"
        );
        for (label, r) in [
            ("odometry -> m_0 force", &self.odometry),
            ("cmd_vel -> wrench_desired", &self.cmd_vel),
        ] {
            let p = r.percentiles();
            text += &format!(
                "{label:<28} {:>7} {:>8} {:>9} {:>9} {:>9} {:>9} {:>11} {:>6}\n",
                p.count,
                r.timeouts,
                us(p.p50),
                us(p.p90),
                us(p.p99),
                us(p.max),
                us(r.first_percentiles().p50),
                r.stale_messages
            );
        }
        text += "# first_p50: first output of any sign; stale: outputs still of the old sign\n";
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flip_log_prints_realtime_seconds_and_the_sign() {
        let result = LatencyResult {
            flips: vec![
                Flip {
                    published_unix_ns: 1_765_000_000_000_000_123,
                    expected_sign: -1.0,
                },
                Flip {
                    published_unix_ns: 1_765_000_000_050_000_000,
                    expected_sign: 1.0,
                },
            ],
            ..LatencyResult::default()
        };
        assert_eq!(
            result.flip_log(),
            "1765000000.000000123 -1\n1765000000.050000000 +1\n"
        );
    }
}
