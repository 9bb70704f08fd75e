//! `guppy state`: the vehicle state on `/state` (guppy_msgs/State) as a state manager
//! publishes it: reliable, transient-local, keep last 1, so the node gets it whether it is
//! already running or starts later. For bench tests and the pool without the team's state
//! manager; the node takes the state from any publisher ([`crate::state_topic`]).
//!
//! The state is published once; the publisher stays in the graph (a transient-local writer
//! only serves late joiners while it exists) until the stop flag is set or `run_for` passes.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use futures::FutureExt;
use guppy_control::VehicleState;
use guppy_msgs::guppy_msgs::State;
use ros2_client::{NodeName, NodeOptions, Publisher};

use crate::error::{NodeError, ros};
use crate::node::run_until_stopped;
use crate::ros_env::{RosEnv, latched_qos, ros_name, type_name};
use crate::state_topic::STATE_TOPIC;

/// Everything `guppy state` starts with.
#[derive(Clone, Debug)]
pub struct StateOptions {
    /// The state to publish.
    pub state: VehicleState,
    /// Stop after this long; `None` runs until `stop`.
    pub run_for: Option<Duration>,
    /// Set to stop (SIGINT, SIGTERM).
    pub stop: Arc<AtomicBool>,
}

/// Publishes `options.state` on `/state` (latched) and stays until stopped; returns how many
/// subscriptions it matched at the end.
pub fn run_state(options: &StateOptions, env: &RosEnv) -> Result<usize, NodeError> {
    tracing::info!("ROS 2: {}", env.describe());
    let context = env.context()?;
    let name = NodeName::new("/", "guppy_state").map_err(ros("node name"))?;
    let mut node = context
        .new_node(
            name,
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .map_err(ros("node"))?;
    let topic = node
        .create_topic(
            &ros_name(STATE_TOPIC)?,
            type_name::<State>(),
            &latched_qos(),
        )
        .map_err(ros("/state topic"))?;
    let publisher: Publisher<State> = node
        .create_publisher(&topic, Some(latched_qos()))
        .map_err(ros("/state publisher"))?;
    publisher
        .publish(State {
            state: options.state.as_u8(),
        })
        .map_err(ros("/state publication"))?;
    tracing::info!(
        "{STATE_TOPIC}: {} published (latched); SIGINT or SIGTERM ends it",
        options.state
    );
    let spinner = node.spinner().map_err(ros("spinner"))?;
    let mut spin = Box::pin(spinner.spin().map(|_| ()));
    let started = Instant::now();
    let stopped = || {
        options.stop.load(Ordering::Acquire)
            || options
                .run_for
                .is_some_and(|limit| started.elapsed() >= limit)
    };
    async_io::block_on(run_until_stopped(
        spin.as_mut(),
        futures::future::pending::<()>(),
        stopped,
    ));
    let matched = publisher.get_subscription_count(&node);
    // The publisher and the node before the spinner, as the node does.
    drop(publisher);
    drop(node);
    drop(spin);
    Ok(matched)
}
