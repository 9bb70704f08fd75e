//! Benchmarks (commands, never tests):
//! - [`bench_loop`]: the control thread alone at a given rate for N seconds, reporting the
//!   wake-up lateness p50 / p99 / max, the tick cost and the overruns, with or without
//!   `--realtime`. A feeder thread stands in for the ROS side (odometry at 50 Hz, HOLDING), so
//!   every tick runs the whole control law.
//! - [`probe_latency`]: the DDS round trip of a running node: odometry in -> motor force out,
//!   measured by a separate participant on the same host.
//! - [`write_loop_header`], [`write_loop_row`], [`write_loop_footer`]: the loop benchmark's
//!   table.

mod loop_table;

pub use loop_table::{write_loop_footer, write_loop_header, write_loop_row};

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use guppy_control::controller::{ChassisController, Odometry};
use guppy_control::params::ChassisControllerParams;
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::guppy_msgs::State;
use guppy_msgs::nav_msgs;
use guppy_msgs::std_msgs::Float32;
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
    ));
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
/// would write them; the lateness reports are drained so the queue never fills.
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
        while ros_ends.lateness.pop().is_ok() {}
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Result of the latency probe.
#[derive(Clone, Debug, Default)]
pub struct LatencyResult {
    /// Latencies measured (odometry published -> first force of the new sign received), ns.
    pub latencies_ns: Vec<u64>,
    /// Samples that got no answer within the timeout.
    pub timeouts: u64,
    /// Time to the first force message of any sign after each publication (ns).
    pub first_message_ns: Vec<u64>,
    /// Force messages that still carried the old sign, over all samples.
    pub stale_messages: u64,
}

impl LatencyResult {
    /// Percentiles (ns).
    pub fn percentiles(&self) -> Percentiles {
        let mut samples = self.latencies_ns.clone();
        Percentiles::of(&mut samples)
    }
}

fn odom_with_surge(u: f64) -> nav_msgs::Odometry {
    nav_msgs::Odometry::from_state(
        Time::now(),
        &Vector3::new(0.0, 0.0, -1.0),
        &UnitQuaternion::identity(),
        &Vector6::new(u, 0.0, 0.0, 0.0, 0.0, 0.0),
    )
}

/// Measures a running node's odometry -> motor force latency over DDS: publishes the HOLDING
/// state and odometry whose surge speed alternates in sign (the velocity loop then flips the
/// sign of motor 0's force), and times each flip from publication to the first force message
/// of the new sign. `samples` flips, one every `gap` plus 0-10 ms.
pub fn probe_latency(
    env: &RosEnv,
    odom_topic: &str,
    samples: usize,
    gap: Duration,
    on_progress: impl Fn(&str),
) -> Result<LatencyResult, NodeError> {
    let probe = Probe::open(env, odom_topic)?;
    on_progress("waiting for the node's motor forces");
    let positive_sign = probe.calibrate()?;
    on_progress("measuring");
    let mut result = LatencyResult::default();
    let mut surge = 0.05;
    let mut jitter = 0x853c_49e6_748f_ea9b_u64;
    for _ in 0..samples {
        surge = -surge;
        let expected = if surge > 0.0 {
            positive_sign
        } else {
            -positive_sign
        };
        probe.time_flip(surge, expected, &mut result)?;
        // Keep the odometry fresh until the next flip, after `gap` plus a pseudo-random 0-10 ms
        // so the flips do not lock to the phase of the node's tick and publish timers.
        jitter = jitter
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let until = Instant::now() + gap + Duration::from_micros((jitter >> 33) % 10_000);
        probe.keep_fresh(surge, until);
    }
    Ok(result)
}

/// The probe's own participant: odometry and state out, motor 0's force in.
struct Probe {
    odom_pub: Publisher<nav_msgs::Odometry>,
    state_pub: Publisher<State>,
    force_sub: Subscription<Float32>,
    /// Kept alive while its publishers and subscription are used, and dropped after them
    /// (fields drop in declaration order).
    _node: ros2_client::Node,
}

impl Probe {
    /// Joins the domain of `env` and publishes the HOLDING state once.
    fn open(env: &RosEnv, odom_topic: &str) -> Result<Self, NodeError> {
        let context = env.context()?;
        let mut node = context
            .new_node(
                NodeName::new("/", "guppy_latency_probe").map_err(ros("name"))?,
                NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .map_err(ros("node"))?;
        let odom_t = node
            .create_topic(
                &ros_name(odom_topic)?,
                type_name::<nav_msgs::Odometry>(),
                &default_qos(),
            )
            .map_err(ros("topic"))?;
        let odom_pub: Publisher<nav_msgs::Odometry> = node
            .create_publisher(&odom_t, None)
            .map_err(ros("publisher"))?;
        let state_t = node
            .create_topic(&ros_name("/state")?, type_name::<State>(), &latched_qos())
            .map_err(ros("topic"))?;
        let state_pub: Publisher<State> = node
            .create_publisher(&state_t, Some(latched_qos()))
            .map_err(ros("publisher"))?;
        let force_t = motor_force_topic(&node, 0)?;
        let force_sub: Subscription<Float32> = node
            .create_subscription(&force_t, Some(default_qos()))
            .map_err(ros("subscription"))?;
        state_pub
            .publish(State {
                state: State::HOLDING,
            })
            .map_err(ros("publish"))?;
        Ok(Self {
            odom_pub,
            state_pub,
            force_sub,
            _node: node,
        })
    }

    /// Every force message waiting, oldest first (N).
    fn take_all(&self) -> Vec<f32> {
        let mut values = Vec::new();
        while let Ok(Some((msg, _))) = self.force_sub.take() {
            values.push(msg.data);
        }
        values
    }

    /// Discovery and calibration: the sign of motor 0's force for a positive surge speed.
    fn calibrate(&self) -> Result<f32, NodeError> {
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut positive_sign = None;
        while Instant::now() < deadline {
            let _ = self.state_pub.publish(State {
                state: State::HOLDING,
            });
            let _ = self.odom_pub.publish(odom_with_surge(0.05));
            std::thread::sleep(Duration::from_millis(20));
            if let Some(last) = self.take_all().last()
                && last.abs() > 1.0
            {
                positive_sign = Some(last.signum());
                // Keep going a little so the node is settled.
                if Instant::now() + Duration::from_secs(18) < deadline {
                    break;
                }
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

    /// Publishes odometry with surge speed `surge` (m/s) and times the first force of sign
    /// `expected` (1 s timeout), adding the sample or the timeout to `result`.
    fn time_flip(
        &self,
        surge: f64,
        expected: f32,
        result: &mut LatencyResult,
    ) -> Result<(), NodeError> {
        let _ = self.take_all();
        let sent = Instant::now();
        self.odom_pub
            .publish(odom_with_surge(surge))
            .map_err(ros("publish"))?;
        let timeout = sent + Duration::from_secs(1);
        let mut got = None;
        let mut first = None;
        let mut stale = 0u64;
        while Instant::now() < timeout && got.is_none() {
            while let Ok(Some((msg, _))) = self.force_sub.take() {
                first.get_or_insert_with(|| sent.elapsed());
                if msg.data.abs() > 1.0 && msg.data.signum() == expected {
                    got = Some(sent.elapsed());
                    break;
                }
                stale += 1;
            }
            if got.is_none() {
                std::hint::spin_loop();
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

    /// Republishes odometry with surge speed `surge` (m/s) every 10 ms until `until`.
    fn keep_fresh(&self, surge: f64, until: Instant) {
        // (The last sleep ends at `until` exactly, not on a 10 ms step, which would lock the
        // flips to the phase of the replies.)
        loop {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            std::thread::sleep(left.min(Duration::from_millis(10)));
            let _ = self.odom_pub.publish(odom_with_surge(surge));
        }
    }
}
