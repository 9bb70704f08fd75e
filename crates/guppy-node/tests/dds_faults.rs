//! Thruster-fault reporting over real DDS: a subscriber that joins after the node started gets
//! the latched `/control_chassis/thruster_faults` status (transient-local), and `/diagnostics`
//! carries the same thruster-health status; the node runs with `fault_model_file` naming the
//! simulated Guppy's file. And a bad `fault_model_file` stops the node at start, naming it
//! (no DDS needed for that one).
//!
//! The DDS test needs a network namespace with only loopback, like the interop tests: run by
//! `tests/interop/run.sh` (from `scripts/test`) as
//! `cargo test --profile ci -p guppy-node --test dds_faults -- --ignored`.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use guppy_config::{ParamMap, ParamValue};
use guppy_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus};
use guppy_node::NodeError;
use guppy_node::config::load_config;
use guppy_node::control::LoopTiming;
use guppy_node::node::{NodeRunOptions, run_node};
use guppy_node::ros_env::{RosEnv, default_qos, latched_qos, ros_name, type_name};
use guppy_node::thrusters::OutputChoice;
use ros2_client::{NodeName, NodeOptions, ServiceMapping, Subscription};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn env() -> RosEnv {
    RosEnv {
        domain_id: 79,
        localhost_only: true,
        service_mapping: ServiceMapping::Enhanced,
        rmw_implementation: None,
        max_sample_bytes: guppy_node::ros_env::DEFAULT_MAX_SAMPLE_BYTES,
    }
}

fn options(model_file: &str, stop: Arc<AtomicBool>) -> NodeRunOptions {
    let mut overrides = ParamMap::new();
    overrides.insert(
        "fault_model_file",
        ParamValue::String(model_file.to_owned()),
    );
    let config = load_config(
        &[repo("config/guppy.yaml"), repo("config/guppy_sim.yaml")],
        "control_chassis",
        &overrides,
    )
    .expect("config");
    NodeRunOptions {
        node_name: "control_chassis".to_owned(),
        namespace: "/".to_owned(),
        config,
        output: OutputChoice::None,
        realtime: None,
        timing: LoopTiming::default(),
        run_for: Some(Duration::from_secs(90)),
        stop: Some(stop),
    }
}

#[test]
fn a_bad_fault_model_file_stops_the_node_at_start_naming_it() {
    let stop = Arc::new(AtomicBool::new(false));
    let error = run_node(options("/nonexistent/model.yaml", stop), env()).expect_err("refused");
    assert!(matches!(error, NodeError::Config { .. }), "{error:?}");
    assert!(
        error.to_string().contains("/nonexistent/model.yaml"),
        "{error}"
    );
}

/// The thruster-health status in `array`, if there.
fn health(array: &DiagnosticArray) -> Option<&DiagnosticStatus> {
    array
        .status
        .iter()
        .find(|s| s.name == "/control_chassis: thruster health")
}

/// The first message on `sub` within `limit` that `keep` accepts.
fn first(
    sub: &Subscription<DiagnosticArray>,
    limit: Duration,
    keep: impl Fn(&DiagnosticArray) -> bool,
) -> Option<DiagnosticArray> {
    let deadline = Instant::now() + limit;
    while Instant::now() < deadline {
        while let Ok(Some((message, _))) = sub.take() {
            if keep(&message) {
                return Some(message);
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

#[test]
#[ignore = "needs DDS on loopback in its own network namespace: run by tests/interop/run.sh"]
fn a_late_subscriber_gets_the_latched_thruster_health_and_diagnostics_carry_it() {
    let stop = Arc::new(AtomicBool::new(false));
    let run = options(
        &repo("config/sim/guppy.yaml").display().to_string(),
        stop.clone(),
    );
    let node_thread = std::thread::spawn(move || run_node(run, env()));
    // Joins well after the node published its status at start.
    std::thread::sleep(Duration::from_secs(2));

    let context = env().context().expect("context");
    let mut node = context
        .new_node(
            NodeName::new("/", "faults_test").expect("name"),
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .expect("node");
    let latched_topic = node
        .create_topic(
            &ros_name("/control_chassis/thruster_faults").expect("name"),
            type_name::<DiagnosticArray>(),
            &latched_qos(),
        )
        .expect("topic");
    let latched: Subscription<DiagnosticArray> = node
        .create_subscription(&latched_topic, Some(latched_qos()))
        .expect("subscription");
    let diagnostics_topic = node
        .create_topic(
            &ros_name("/diagnostics").expect("name"),
            type_name::<DiagnosticArray>(),
            &default_qos(),
        )
        .expect("topic");
    let diagnostics: Subscription<DiagnosticArray> = node
        .create_subscription(&diagnostics_topic, Some(default_qos()))
        .expect("subscription");

    let status = first(&latched, Duration::from_secs(30), |m| health(m).is_some())
        .expect("the latched status within 30 s of joining");
    let status = health(&status).expect("health");
    assert_eq!(status.level, DiagnosticStatus::OK, "{status:?}");
    assert_eq!(status.message, "no thruster fault found");
    let value = |s: &DiagnosticStatus, key: &str| {
        s.values
            .iter()
            .find(|kv| kv.key == key)
            .map(|kv| kv.value.clone())
    };
    assert_eq!(value(status, "detector_on").as_deref(), Some("true"));
    assert_eq!(value(status, "held_motors").as_deref(), Some("none"));
    let array = first(&diagnostics, Duration::from_secs(30), |m| {
        health(m).is_some()
    })
    .expect("/diagnostics with the thruster health within 30 s");
    assert_eq!(
        health(&array).expect("health").message,
        "no thruster fault found"
    );

    drop((latched, diagnostics));
    drop(node);
    drop(context);
    stop.store(true, Ordering::Release);
    let summary = node_thread.join().expect("node thread").expect("node ran");
    assert!(summary.last.counters.supervisor.ticks > 0);
}
