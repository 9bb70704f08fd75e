//! Outputs follow inputs over real DDS (issue 11): with the keep-alive slowed to one
//! publication every 10 s, each new odometry sample still gets its motor forces published.
//! Count-based: every sample must be answered by a `/sim/motor_forces/m_0` message, and the
//! node's own counts must show one publication on input per sample (a keep-alive, if the
//! machine stalled long enough for one, is counted apart and does not stand in for them).
//!
//! Needs a network namespace with only loopback, like the interop tests: run by
//! `tests/interop/run.sh` (from `scripts/test`) as
//! `cargo test --profile ci -p guppy-node --test dds_outputs -- --ignored`.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use guppy_config::{ParamMap, ParamValue};
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::nav_msgs;
use guppy_msgs::std_msgs::Float32;
use guppy_node::config::load_config;
use guppy_node::control::LoopTiming;
use guppy_node::node::{NodeRunOptions, motor_force_topic, run_node};
use guppy_node::ros_env::{RosEnv, default_qos, ros_name, type_name};
use guppy_node::thrusters::OutputChoice;
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use ros2_client::{NodeName, NodeOptions, Publisher, ServiceMapping, Subscription};

/// Odometry samples answered one by one.
const SAMPLES: usize = 20;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn env() -> RosEnv {
    RosEnv {
        domain_id: 78,
        localhost_only: true,
        service_mapping: ServiceMapping::Enhanced,
        rmw_implementation: None,
        max_sample_bytes: guppy_node::ros_env::DEFAULT_MAX_SAMPLE_BYTES,
    }
}

fn odometry(surge: f64) -> nav_msgs::Odometry {
    nav_msgs::Odometry::from_state(
        Time::now(),
        &Vector3::new(0.0, 0.0, -1.0),
        &UnitQuaternion::identity(),
        &Vector6::new(surge, 0.0, 0.0, 0.0, 0.0, 0.0),
    )
}

/// Force messages waiting on `sub`.
fn received(sub: &Subscription<Float32>) -> usize {
    let mut count = 0;
    while let Ok(Some(_)) = sub.take() {
        count += 1;
    }
    count
}

/// Publishes odometry until at least one force message arrives (or `limit` passes); returns
/// whether one did.
fn answered(
    pub_: &Publisher<nav_msgs::Odometry>,
    sub: &Subscription<Float32>,
    surge: f64,
    limit: Duration,
) -> bool {
    let deadline = Instant::now() + limit;
    while Instant::now() < deadline {
        pub_.publish(odometry(surge)).expect("publish odometry");
        let wait_until = Instant::now() + Duration::from_millis(500);
        while Instant::now() < wait_until {
            if received(sub) > 0 {
                return true;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    false
}

#[test]
#[ignore = "needs DDS on loopback in its own network namespace: run by tests/interop/run.sh"]
fn each_new_odometry_sample_gets_its_motor_forces_published() {
    let mut overrides = ParamMap::new();
    overrides.insert("sim_publish_hz", ParamValue::from(0.1));
    let config = load_config(
        &[repo("config/guppy.yaml"), repo("config/guppy_sim.yaml")],
        "control_chassis",
        &overrides,
    )
    .expect("config");
    let stop = Arc::new(AtomicBool::new(false));
    let node_stop = stop.clone();
    let node_thread = std::thread::spawn(move || {
        run_node(
            NodeRunOptions {
                node_name: "control_chassis".to_owned(),
                namespace: "/".to_owned(),
                config,
                output: OutputChoice::None,
                realtime: None,
                timing: LoopTiming::default(),
                run_for: Some(Duration::from_secs(120)),
                stop: Some(node_stop),
            },
            env(),
        )
    });

    let context = env().context().expect("context");
    let mut node = context
        .new_node(
            NodeName::new("/", "outputs_test").expect("name"),
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .expect("node");
    let odom_topic = node
        .create_topic(
            &ros_name("/odometry/filtered").expect("name"),
            type_name::<nav_msgs::Odometry>(),
            &default_qos(),
        )
        .expect("topic");
    let odom: Publisher<nav_msgs::Odometry> =
        node.create_publisher(&odom_topic, None).expect("publisher");
    let force_topic = motor_force_topic(&node, 0).expect("topic");
    let force: Subscription<Float32> = node
        .create_subscription(&force_topic, Some(default_qos()))
        .expect("subscription");

    // Discovery: odometry until the first answer (each one is an input, so no keep-alive is
    // needed for it).
    assert!(
        answered(&odom, &force, 0.0, Duration::from_secs(30)),
        "no motor force for odometry in 30 s: discovery failed"
    );
    std::thread::sleep(Duration::from_millis(100));
    received(&force);
    for sample in 0..SAMPLES {
        let surge = if sample % 2 == 0 { 0.1 } else { -0.1 };
        // An answer within 5 s of the last one cannot be a keep-alive (those come 10 s after
        // the last publication); the limit only ends a failed run.
        assert!(
            answered(&odom, &force, surge, Duration::from_secs(5)),
            "sample {sample}: no motor force"
        );
        std::thread::sleep(Duration::from_millis(20));
        received(&force);
    }
    drop((odom, force));
    drop(node);
    drop(context);
    stop.store(true, Ordering::Release);
    let summary = node_thread.join().expect("node thread").expect("node ran");
    let ros = summary.ros;
    assert!(
        ros.input_publications > SAMPLES as u64,
        "{} publications on input for {} odometry samples",
        ros.input_publications,
        ros.odom_received
    );
    assert!(
        ros.keepalive_publications < SAMPLES as u64,
        "{} keep-alive publications: the answers were not the inputs'",
        ros.keepalive_publications
    );
}
