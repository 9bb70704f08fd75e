//! Runtime parameter changes over real DDS: a ros2-client parameter client (the Enhanced
//! service mapping, as `ros2 param` with Fast DDS uses) against the node run in-process. And
//! the type hashes the node's endpoints announce (USER_DATA), as a plain RustDDS participant
//! reads them from the discovery data.
//!
//! Needs a network namespace with only loopback, like the interop tests: run by
//! `tests/interop/run.sh` (from `scripts/test`) as
//! `cargo test --profile ci -p guppy-node --test dds_params -- --ignored`.

use std::collections::BTreeMap;
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use futures::{FutureExt, pin_mut};
use guppy_config::ParamMap;
use guppy_node::NodeError;
use guppy_node::config::load_config;
use guppy_node::control::LoopTiming;
use guppy_node::node::{NodeRunOptions, NodeSummary, run_node};
use guppy_node::ros_env::RosEnv;
use guppy_node::thrusters::OutputChoice;
use ros2_client::qos::History;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParametersRequest,
    GetParametersResponse, SetParametersRequest, SetParametersResponse,
};
use ros2_client::ros2::QosProfile;
use ros2_client::{
    Client, Name, NodeName, NodeOptions, Parameter, ParameterValue, ServiceMapping, ServiceTypeName,
};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn env(domain_id: u16) -> RosEnv {
    RosEnv {
        domain_id,
        localhost_only: true,
        service_mapping: ServiceMapping::Enhanced,
        rmw_implementation: None,
        max_sample_bytes: guppy_node::ros_env::DEFAULT_MAX_SAMPLE_BYTES,
    }
}

#[test]
#[ignore = "needs DDS on loopback in its own network namespace: run by tests/interop/run.sh"]
fn ros2_param_set_is_validated_and_rejected_with_a_reason() {
    let started = std::time::Instant::now();
    let stop = Arc::new(AtomicBool::new(false));
    let node_thread = spawn_node(stop.clone(), 77);

    let context = env(77).context().expect("context");
    let mut node = context
        .new_node(
            NodeName::new("/", "param_test_client").expect("name"),
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .expect("node");
    let set: Client<SetParametersRequest, SetParametersResponse> =
        client(&mut node, "set_parameters", "SetParameters");
    let get: Client<GetParametersRequest, GetParametersResponse> =
        client(&mut node, "get_parameters", "GetParameters");
    let describe: Client<DescribeParametersRequest, DescribeParametersResponse> =
        client(&mut node, "describe_parameters", "DescribeParameters");
    let spinner = node.spinner().expect("spinner");

    let checks = async {
        check_parameters(&set, &get, &node).await;
        check_descriptors(&describe, &node).await;
    };
    let timeout = async_io::Timer::after(Duration::from_secs(30)).map(|_| ());
    let spin = spinner.spin().map(|_| ());
    async_io::block_on(async {
        pin_mut!(checks, timeout, spin);
        futures::select! {
            () = checks.fuse() => {},
            () = timeout.fuse() => panic!("parameter services did not answer in 30 s"),
            () = spin.fuse() => panic!("spinner ended"),
        }
    });
    drop((set, get, describe));
    drop(node);
    drop(context);
    eprintln!("checks done after {:?}", started.elapsed());
    stop.store(true, Ordering::Release);
    let summary = node_thread.join().expect("node thread").expect("node ran");
    eprintln!("node stopped after {:?}", started.elapsed());
    assert!(summary.last.counters.supervisor.ticks > 0);
    assert!(summary.last.stopped);
}

/// The node under test, with the shipped guppy parameters, on its own thread until `stop`.
fn spawn_node(stop: Arc<AtomicBool>, domain_id: u16) -> JoinHandle<Result<NodeSummary, NodeError>> {
    let config = load_config(
        &[repo("config/guppy.yaml"), repo("config/guppy_sim.yaml")],
        "control_chassis",
        &ParamMap::new(),
    )
    .expect("config");
    std::thread::spawn(move || {
        run_node(
            NodeRunOptions {
                node_name: "control_chassis".to_owned(),
                namespace: "/".to_owned(),
                config,
                output: OutputChoice::None,
                realtime: None,
                timing: LoopTiming::default(),
                run_for: Some(Duration::from_secs(60)),
                stop: Some(stop),
            },
            env(domain_id),
        )
    })
}

#[test]
#[ignore = "needs DDS on loopback in its own network namespace: run by tests/interop/run.sh"]
fn every_endpoint_announces_its_type_hash_in_user_data() {
    use ros2_client::dds::rustdds::{
        DomainParticipantBuilder, DomainParticipantStatusEvent, StatusEvented,
    };
    // A plain participant (no endpoints of its own) listening before the node starts.
    let participant = DomainParticipantBuilder::new(78)
        .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
        .build()
        .expect("participant");
    let listener = participant.status_listener();
    let stop = Arc::new(AtomicBool::new(false));
    let node_thread = spawn_node(stop.clone(), 78);
    // topic -> (DDS type, USER_DATA) of every user endpoint discovered (not DDS's built-in
    // DCPS* ones, which have no ROS type)
    let mut seen: BTreeMap<String, Vec<(String, Vec<u8>)>> = BTreeMap::new();
    let wanted = [
        "rt/cmd_vel",
        "rt/state",
        "rt/rosout",
        "rt/parameter_events",
        "rt/diagnostics",
    ];
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while std::time::Instant::now() < deadline
        && !(wanted.iter().all(|t| seen.contains_key(*t))
            && seen.keys().filter(|t| t.starts_with("rq/")).count() >= 7
            && seen.keys().filter(|t| t.starts_with("rr/")).count() >= 7)
    {
        match listener.try_recv_status() {
            Some(
                DomainParticipantStatusEvent::ReaderDetected { reader: endpoint }
                | DomainParticipantStatusEvent::WriterDetected { writer: endpoint },
            ) if !endpoint.topic_name.starts_with("DCPS") => seen
                .entry(endpoint.topic_name)
                .or_default()
                .push((endpoint.type_name, endpoint.user_data)),
            Some(_) => {}
            None => std::thread::sleep(Duration::from_millis(10)),
        }
    }
    stop.store(true, Ordering::Release);
    node_thread.join().expect("node thread").expect("node ran");
    let mut wrong = Vec::new();
    for (topic, endpoints) in &seen {
        for (dds_type, user_data) in endpoints {
            // Built for Humble (no `jazzy` feature) the node announces no type hash, as Humble.
            let expected = if cfg!(feature = "jazzy") {
                ros_type_name(dds_type)
                    .and_then(|name| guppy_msgs::type_hashes::type_hash(&name))
                    .map(|hash| format!("typehash={hash};").into_bytes())
            } else {
                Some(Vec::new())
            };
            if expected.as_deref() != Some(user_data.as_slice()) {
                wrong.push(format!(
                    "{topic} ({dds_type}): {:?}",
                    String::from_utf8_lossy(user_data)
                ));
            }
        }
    }
    eprintln!(
        "{} endpoints on {} topics",
        seen.values().map(Vec::len).sum::<usize>(),
        seen.len()
    );
    assert!(
        wanted.iter().all(|t| seen.contains_key(*t)),
        "seen: {seen:?}"
    );
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// `pkg/msg/Name` of the DDS type `pkg::msg::dds_::Name_`.
fn ros_type_name(dds_type: &str) -> Option<String> {
    let parts: Vec<&str> = dds_type.split("::").collect();
    match parts[..] {
        [package, kind, "dds_", name] => {
            Some(format!("{package}/{kind}/{}", name.strip_suffix('_')?))
        }
        _ => None,
    }
}

/// A client of the node's parameter service `service` (of rcl_interfaces type `type_name`).
fn client<Req, Resp>(
    node: &mut ros2_client::Node,
    service: &str,
    type_name: &str,
) -> Client<Req, Resp>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let qos = QosProfile::publisher_default().history(History::KeepLast { depth: 10 });
    node.create_client::<Req, Resp>(
        ServiceMapping::Enhanced,
        &Name::new("/control_chassis", service).expect("name"),
        &ServiceTypeName::new("rcl_interfaces", type_name),
        qos.clone(),
        qos,
    )
    .expect("client")
}

/// Sets one parameter; returns whether the node accepted it and its reason.
async fn set_one(
    set: &Client<SetParametersRequest, SetParametersResponse>,
    name: &str,
    value: ParameterValue,
) -> (bool, String) {
    let request = SetParametersRequest {
        parameter: vec![
            Parameter {
                name: name.to_owned(),
                value,
            }
            .into(),
        ],
    };
    let response = set
        .async_call_service(request)
        .await
        .expect("set_parameters");
    let result = &response.results[0];
    (result.successful, result.reason.clone())
}

/// Valid changes accepted, invalid and read-only ones refused with a reason naming the
/// parameter, and the accepted values (not the refused ones) read back.
async fn check_parameters(
    set: &Client<SetParametersRequest, SetParametersResponse>,
    get: &Client<GetParametersRequest, GetParametersResponse>,
    node: &ros2_client::Node,
) {
    set.wait_for_service(node).await;
    get.wait_for_service(node).await;
    let (ok, reason) = set_one(set, "robot_mass", ParameterValue::Double(36.0)).await;
    assert!(ok, "a valid change is accepted: {reason}");
    let (ok, reason) = set_one(set, "robot_mass", ParameterValue::Double(-1.0)).await;
    assert!(!ok);
    assert!(
        reason.contains("robot_mass") && reason.contains("negative"),
        "{reason}"
    );
    let (ok, reason) = set_one(
        set,
        "motor_upper_bounds",
        ParameterValue::DoubleArray(vec![1.0; 3]),
    )
    .await;
    assert!(!ok);
    assert!(reason.contains("motor_upper_bounds"), "{reason}");
    let (ok, reason) = set_one(
        set,
        "can_interface",
        ParameterValue::String("can9".to_owned()),
    )
    .await;
    assert!(!ok);
    assert!(reason.contains("read-only"), "{reason}");
    let (ok, reason) = set_one(set, "odom_timeout", ParameterValue::Double(0.3)).await;
    assert!(ok, "{reason}");
    let response = get
        .async_call_service(GetParametersRequest {
            names: vec!["robot_mass".to_owned(), "odom_timeout".to_owned()],
        })
        .await
        .expect("get_parameters");
    let values: Vec<ParameterValue> = response.values.into_iter().map(Into::into).collect();
    assert_eq!(
        values,
        [ParameterValue::Double(36.0), ParameterValue::Double(0.3)],
        "the rejected change left the accepted value in force"
    );
}

/// `describe_parameters` answers each parameter with the descriptor built from the tables
/// (`param_bridge::descriptors`), over DDS: a range, read-only, the description.
async fn check_descriptors(
    describe: &Client<DescribeParametersRequest, DescribeParametersResponse>,
    node: &ros2_client::Node,
) {
    describe.wait_for_service(node).await;
    let names = ["dt_us", "robot_mass", "can_interface", "odom_timeout"].map(String::from);
    let response = describe
        .async_call_service(DescribeParametersRequest {
            names: names.to_vec(),
        })
        .await
        .expect("describe_parameters");
    let tables = guppy_node::param_bridge::descriptors();
    assert_eq!(response.values.len(), names.len());
    for (name, served) in names.iter().zip(&response.values) {
        let built = tables
            .iter()
            .find(|d| &d.name == name)
            .cloned()
            .map(ros2_client::parameters::raw::ParameterDescriptor::from)
            .unwrap_or_else(|| panic!("{name} has no descriptor"));
        assert_eq!(&served.name, name);
        assert_eq!(served.r#type, built.r#type, "{name}");
        assert_eq!(served.read_only, built.read_only, "{name}");
        assert_eq!(served.description, built.description, "{name}");
        assert_eq!(
            served.additional_constraints, built.additional_constraints,
            "{name}"
        );
        let bounds = |d: &ros2_client::parameters::raw::ParameterDescriptor| {
            let ints = d
                .integer_range
                .iter()
                .map(|r| (r.from_value as f64, r.to_value as f64));
            let reals = d
                .floating_point_range
                .iter()
                .map(|r| (r.from_value, r.to_value));
            ints.chain(reals).collect::<Vec<_>>()
        };
        assert_eq!(bounds(served), bounds(&built), "{name}");
    }
    let dt = &response.values[0];
    assert_eq!(
        (dt.integer_range[0].from_value, dt.integer_range[0].to_value),
        (1, 1_000_000)
    );
    assert!(response.values[2].read_only, "can_interface is read-only");
    assert!(
        !response.values[3].read_only,
        "odom_timeout is runtime-settable"
    );
    assert!(
        response.values[1].description.contains("unit kg"),
        "{}",
        response.values[1].description
    );
}
