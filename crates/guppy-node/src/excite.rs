//! `guppy excite`: plays an [`Excitation`] on `/cmd_vel` (geometry_msgs/Twist, body FLU, m/s
//! and rad/s) over the same DDS stack as the node, so a team can record identification data
//! through the controller in the pool.
//!
//! It waits for a `/cmd_vel` subscriber (the node) before it starts, publishes the sequence at
//! a fixed rate (each message the command of its period's start, as the simulator's `excite`
//! scenario plays it), and ends by publishing [`ZERO_REPEATS`] zero commands at that rate: when
//! the sequence is over, or at once when `stop` is set (SIGINT, SIGTERM, Enter). The zeros go
//! out reliable (ROS's default QoS), so a matched node receives them even if a packet is lost.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use async_io::Timer;
use futures::future::Either;
use futures::{FutureExt, pin_mut};
use guppy_control::params::{ChassisControllerParams, names};
use guppy_design::excitation::{Excitation, identification_params};
use guppy_msgs::geometry_msgs::Twist;
use nalgebra::Vector6;
use ros2_client::{NodeName, NodeOptions, Publisher};

use crate::error::{NodeError, ros};
use crate::node::run_until_stopped;
use crate::ros_env::{RosEnv, default_qos, ros_name, type_name};

/// Zero commands sent at the end, one per period.
pub const ZERO_REPEATS: u32 = 10;

/// Everything `guppy excite` starts with.
#[derive(Clone, Debug)]
pub struct ExciteOptions {
    /// Node name.
    pub node_name: String,
    /// Node namespace.
    pub namespace: String,
    /// The command topic (default `/cmd_vel`).
    pub cmd_topic: String,
    /// Publication rate (Hz).
    pub rate_hz: f64,
    /// The sequence.
    pub excitation: Excitation,
    /// How long to wait for a subscriber before giving up.
    pub wait_for_subscriber: Duration,
    /// Set to stop at once (then the zeros go out).
    pub stop: Arc<AtomicBool>,
}

/// What a run did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExciteSummary {
    /// Sequence messages published.
    pub published: u64,
    /// Zero commands published at the end.
    pub zeros: u32,
    /// Whether the whole sequence played (else it was stopped).
    pub completed: bool,
    /// Seconds of the sequence played.
    pub played_s: f64,
}

/// Plays `options.excitation` on the command topic; see the module documentation.
pub fn run_excite(options: ExciteOptions, env: RosEnv) -> Result<ExciteSummary, NodeError> {
    if !(guppy_control::MIN_RATE_HZ..=guppy_control::MAX_RATE_HZ).contains(&options.rate_hz) {
        return Err(NodeError::Parameter {
            name: "--rate-hz".to_owned(),
            value: options.rate_hz.to_string(),
            rule: "must be a rate in Hz in [0.1, 10000]".to_owned(),
        });
    }
    tracing::info!("ROS 2: {}", env.describe());
    let context = env.context()?;
    let name =
        NodeName::new(&options.namespace, &options.node_name).map_err(|e| NodeError::Config {
            message: format!("node name {:?} is invalid: {e:?}", options.node_name),
        })?;
    let mut node = context
        .new_node(name, NodeOptions::new().enable_rosout(true))
        .map_err(ros("node"))?;
    let topic = node
        .create_topic(
            &ros_name(&options.cmd_topic)?,
            type_name::<Twist>(),
            &default_qos(),
        )
        .map_err(ros("command topic"))?;
    let publisher: Publisher<Twist> = node
        .create_publisher(&topic, None)
        .map_err(ros("command publisher"))?;
    let spinner = node.spinner().map_err(ros("spinner"))?;
    let mut spin = Box::pin(spinner.spin().map(|_| ()));
    let period = Duration::from_secs_f64(1.0 / options.rate_hz);
    let stopped = || options.stop.load(Ordering::Acquire);

    let mut matched = false;
    let wait = wait_for_subscriber(&publisher, &node, options.wait_for_subscriber, &mut matched);
    async_io::block_on(run_until_stopped(spin.as_mut(), wait, stopped));
    let mut summary = ExciteSummary::default();
    let result = if !matched && !stopped() {
        Err(NodeError::NoSubscriber {
            topic: options.cmd_topic.clone(),
            waited_s: options.wait_for_subscriber.as_secs_f64(),
        })
    } else {
        if matched {
            tracing::info!(
                "excite: playing {:.1} s on {} at {} Hz (Enter, SIGINT or SIGTERM stops it)",
                options.excitation.duration_s(),
                options.cmd_topic,
                options.rate_hz
            );
            let play = play(&publisher, &options.excitation, period, &mut summary);
            async_io::block_on(run_until_stopped(spin.as_mut(), play, stopped));
        }
        let zeros = send_zeros(&publisher, period, &mut summary);
        async_io::block_on(run_until_stopped(spin.as_mut(), zeros, || false));
        Ok(summary)
    };
    // The node goes while the spinner still runs (so its drop can tell the spinner to stop),
    // then the spinner, then the participant.
    drop(publisher);
    drop(node);
    drop(spin);
    drop(context);
    result
}

/// Waits until the publisher has a matched subscriber (sets `matched`) or `limit` passes.
async fn wait_for_subscriber(
    publisher: &Publisher<Twist>,
    node: &ros2_client::Node,
    limit: Duration,
    matched: &mut bool,
) {
    let wait = publisher.wait_for_subscription(node);
    pin_mut!(wait);
    let timeout = Timer::after(limit);
    if let Either::Left(_) = futures::future::select(wait, timeout).await {
        *matched = true;
    }
}

/// The sequence, one message per period on an absolute grid from the first.
async fn play(
    publisher: &Publisher<Twist>,
    excitation: &Excitation,
    period: Duration,
    summary: &mut ExciteSummary,
) {
    let start = Instant::now();
    let period_s = period.as_secs_f64();
    for k in 0u64.. {
        let t = k as f64 * period_s;
        if t >= excitation.duration_s() {
            break;
        }
        Timer::at(start + period.mul_f64(k as f64)).await;
        let command = excitation.command(t);
        if publisher.publish(Twist::from(&command)).is_err() {
            tracing::warn!("excite: a /cmd_vel publication failed at t = {t:.2} s");
        }
        summary.published += 1;
        summary.played_s = t;
    }
    summary.completed = true;
}

/// [`ZERO_REPEATS`] zero commands, one per period.
async fn send_zeros(publisher: &Publisher<Twist>, period: Duration, summary: &mut ExciteSummary) {
    for _ in 0..ZERO_REPEATS {
        if publisher.publish(Twist::from(&Vector6::zeros())).is_ok() {
            summary.zeros += 1;
        }
        Timer::after(period).await;
    }
}

/// The `ros2 param set` lines that raise the node's command shaping for an identification run
/// ([`identification_params`]) and those that put `params`' limits back afterwards.
pub fn shaping_lines(params: &ChassisControllerParams) -> String {
    let run = identification_params(params);
    let list = |v: &Vector6<f64>| {
        let items: Vec<String> = v.iter().map(|x| format!("{x:.3}")).collect();
        format!("\"[{}]\"", items.join(", "))
    };
    let set = |p: &ChassisControllerParams| {
        format!(
            "  ros2 param set /control_chassis {} {}\n  ros2 param set /control_chassis {} {}\n",
            names::VELOCITY_ACCELERATION_LIMIT,
            list(&p.velocity_acceleration_limit),
            names::VELOCITY_JERK_LIMIT,
            list(&p.velocity_jerk_limit)
        )
    };
    format!(
        "command shaping: the file's limits would cut the chirps far below their amplitude \
         (docs/identify.md); for the run raise them to the thrusters' maximum on the node:\n{}\
         and afterwards put them back:\n{}",
        set(&run),
        set(params)
    )
}
