//! The `control_chassis` node: the ROS side (ros2-client, one thread running an async
//! executor) and the control thread ([`crate::control`]), joined by the lock-free cells of
//! [`crate::shared`].
//!
//! Topics (names relative to `/` unless a namespace is given):
//! | | topic | type | QoS |
//! |---|---|---|---|
//! | sub | `/cmd_vel` | geometry_msgs/Twist (body FLU) | best effort, keep last 10 |
//! | sub | `odom_topic` (`/odometry/filtered`) | nav_msgs/Odometry | best effort, keep last 10 |
//! | sub | `imu_topic` (`/imu/data`) | sensor_msgs/Imu (REP-145) | best effort, keep last 10 |
//! | sub | `pressure_topic` (`/pressure`) | sensor_msgs/FluidPressure (absolute Pa) | best effort, keep last 10 |
//! | sub | `dvl_topic` (`/dvl/twist`) | geometry_msgs/TwistWithCovarianceStamped (the DVL's frame) | best effort, keep last 10 |
//! | sub | `/state` | guppy_msgs/State | two readers: reliable transient-local keep last 1, and best effort volatile keep last 10 ([`crate::state_topic`]) |
//! | pub | `/sim/motor_forces/m_0..m_{N-1}` | std_msgs/Float32 (N) | reliable, volatile, 10 |
//! | pub | `/control_chassis/wrench_desired` | geometry_msgs/WrenchStamped (base_link) | default |
//! | pub | `/control_chassis/wrench_achieved` | geometry_msgs/WrenchStamped (base_link) | default |
//! | pub | `/control_chassis/thruster_pulses` | std_msgs/UInt16MultiArray: every motor's ESC pulse (us), motor order, with the motor forces ([`crate::thrusters::PulseWidths`]) | default |
//! | pub | `/control_chassis/hold_target` | geometry_msgs/PoseStamped (odom), only while a hold target is in force | default |
//! | pub | `/diagnostics` | diagnostic_msgs/DiagnosticArray, 1 Hz | default |
//! | pub | `/control_chassis/thruster_faults` | diagnostic_msgs/DiagnosticArray: the thruster-health status, at start and at each detection or restore ([`crate::faults`]) | reliable, transient-local, keep last 1 |
//! | srv | `/reset_holding_pose` | guppy_msgs/SetHoldPose | default |
//!
//! Shutdown (SIGINT, SIGTERM): the control thread stops and zeroes the thruster output (CAN
//! zeros, PCA9685 neutral), then zero forces are
//! published on every motor topic, and the node leaves the graph as its participant is
//! dropped.

use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use async_io::Timer;
use futures::{FutureExt, pin_mut};
use guppy_can::T200Config;
use guppy_control::controller::{
    ChassisController, MAX_POSITION_M, MAX_SPEED, Odometry, unit_quaternion,
};
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use guppy_msgs::geometry_msgs::Twist;
use guppy_msgs::guppy_msgs::{SetHoldPose, SetHoldPoseRequest, SetHoldPoseResponse, State};
use guppy_msgs::nav_msgs;
use guppy_msgs::std_msgs::Float32;
use guppy_msgs::{RosMessage, RosService};
use nalgebra::{Quaternion, Vector6};
use ros2_client::parameters::ParameterDescriptor;
use ros2_client::{NodeName, NodeOptions, Server, ServiceTypeName, Subscription};

use crate::clock::{RealtimeReport, make_current_thread_realtime, minimise_timer_slack};
use crate::config::{NodeConfig, NodeParams};
use crate::control::{ControlLoop, LoopTiming};
use crate::diagnostics::RosCounters;
use crate::error::{NodeError, ros};
use crate::faults::{FaultBoard, FaultLink, THRUSTER_FAULTS_TOPIC};
use crate::log_limit::RateLimit;
use crate::param_bridge::{self, ParamGate};
use crate::ros_env::{Exact, RosEnv, default_qos, latched_qos, latest_qos, ros_name, type_name};
use crate::shared::{ControlEnds, LoopOutputs, RosEnds, channels};
use crate::state_topic::STATE_TOPIC;
use crate::tasks::{self, HoldLink, LoopReaders, Outputs};
use crate::thrusters::{NodeThrusters, OutputChoice, PulseWidths};

pub use guppy_msgs::topics::{
    HOLD_TARGET_TOPIC, MOTOR_FORCE_PREFIX, THRUSTER_PULSES_TOPIC, WRENCH_ACHIEVED_TOPIC,
    WRENCH_DESIRED_TOPIC,
};

/// The `/sim/motor_forces/m_<motor>` topic (std_msgs/Float32, default QoS), as the node
/// publishes it and the sim-node and benchmarks subscribe to it.
pub fn motor_force_topic(
    node: &ros2_client::Node,
    motor: usize,
) -> Result<ros2_client::dds::rustdds::Topic, NodeError> {
    node.create_topic(
        &ros_name(&format!("{MOTOR_FORCE_PREFIX}{motor}"))?,
        type_name::<Float32>(),
        &default_qos(),
    )
    .map_err(ros("motor force topic"))
}
/// The hold-pose service.
pub const HOLD_SERVICE: &str = "/reset_holding_pose";

/// `--realtime` settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RealtimeOptions {
    /// SCHED_FIFO priority, 1..=99.
    pub priority: i32,
    /// CPU to pin the control thread to (default: the last one).
    pub cpu: Option<usize>,
}

/// Everything `guppy node` starts with.
#[derive(Clone, Debug)]
pub struct NodeRunOptions {
    /// Node name (default `control_chassis`).
    pub node_name: String,
    /// Namespace (default `/`).
    pub namespace: String,
    /// Parameters.
    pub config: NodeConfig,
    /// The thruster output besides the topics.
    pub output: OutputChoice,
    /// Real-time control thread.
    pub realtime: Option<RealtimeOptions>,
    /// Loop timing.
    pub timing: LoopTiming,
    /// Stop after this long (for tests and benchmarks); `None` runs until `stop`.
    pub run_for: Option<Duration>,
    /// Stop when this is set. The library installs no signal handlers: the binary sets this
    /// from SIGINT / SIGTERM; callers that run the node in-process set it themselves.
    pub stop: Option<Arc<AtomicBool>>,
}

/// What a run did, for the exit log.
#[derive(Clone, Copy, Debug)]
pub struct NodeSummary {
    /// The control thread's last outputs (all zero, `stopped`).
    pub last: LoopOutputs,
    /// ROS-side counts.
    pub ros: RosCounters,
}

/// The T200 interface configuration for `motors` motors from the node parameters.
pub fn can_config(node: &NodeParams, motors: usize) -> Result<T200Config, NodeError> {
    node.t200_config(motors).map_err(|e| NodeError::Can {
        iface: node.can_interface.clone(),
        message: e.to_string(),
    })
}

/// Drives the node's spinner and `work` until `stop_requested` says so (checked every 10 ms),
/// `work` ends, or the spinner does.
pub async fn run_until_stopped(
    spin: std::pin::Pin<&mut impl std::future::Future<Output = ()>>,
    work: impl std::future::Future,
    stop_requested: impl Fn() -> bool,
) {
    let shutdown = async {
        while !stop_requested() {
            Timer::after(Duration::from_millis(10)).await;
        }
    };
    let until_shutdown = async {
        pin_mut!(work);
        pin_mut!(shutdown);
        futures::future::select(work, shutdown).await;
    };
    pin_mut!(until_shutdown);
    futures::future::select(spin, until_shutdown).await;
}

/// A `/cmd_vel` as the controller's command, or `None` if it must be dropped.
pub fn command_from_twist(twist: &Twist) -> Option<Vector6<f64>> {
    let v = Vector6::from(twist);
    (v.iter().all(|x| x.is_finite()) && v.amax() <= MAX_SPEED).then_some(v)
}

/// An odometry message as the controller's input, or `None` if it must be dropped (NaN or
/// infinite values, absurd speeds or positions, a quaternion whose norm is not within
/// [`guppy_control::controller::QUATERNION_NORM_TOLERANCE`] of 1).
pub fn odometry_from_msg(msg: &nav_msgs::Odometry) -> Option<Odometry> {
    let p = &msg.pose.pose.position;
    let q = &msg.pose.pose.orientation;
    let odometry = Odometry {
        position: nalgebra::Vector3::new(p.x, p.y, p.z),
        orientation: Quaternion::new(q.w, q.x, q.y, q.z),
        twist: Vector6::from(&msg.twist.twist),
    };
    let finite = odometry.position.iter().all(|v| v.is_finite())
        && odometry.orientation.coords.iter().all(|v| v.is_finite())
        && odometry.twist.iter().all(|v| v.is_finite());
    (finite
        && odometry.twist.amax() <= MAX_SPEED
        && odometry.position.amax() <= MAX_POSITION_M
        && unit_quaternion(&odometry.orientation).is_ok())
    .then_some(odometry)
}

/// A SetHoldPose request as a hold command, or the reason it is refused.
pub fn hold_from_request(request: &SetHoldPoseRequest) -> Result<HoldCommand, String> {
    let kind = HoldType::from_u8(request.r#type).ok_or_else(|| {
        format!(
            "type {} is not RESET (0), GLOBAL (1), LOCAL (2) or RELATIVE (3)",
            request.r#type
        )
    })?;
    if kind == HoldType::Reset {
        return Ok(HoldCommand {
            kind,
            pose: Pose::default(),
        });
    }
    let p = &request.pose.position;
    let q = &request.pose.orientation;
    let position = nalgebra::Vector3::new(p.x, p.y, p.z);
    if !position.iter().all(|v| v.is_finite()) || position.amax() > MAX_POSITION_M {
        return Err("the pose's position is not finite or out of range".to_owned());
    }
    let orientation = unit_quaternion(&Quaternion::new(q.w, q.x, q.y, q.z))
        .map_err(|fault| format!("the pose's orientation: {fault}"))?;
    Ok(HoldCommand {
        kind,
        pose: Pose {
            position,
            orientation,
        },
    })
}

fn spawn_control_thread<T: crate::control::NodeOutput + 'static>(
    mut control: ControlLoop<T>,
    realtime: Option<RealtimeOptions>,
    timing: LoopTiming,
) -> Result<
    (
        std::thread::JoinHandle<LoopOutputs>,
        std::sync::mpsc::Receiver<RealtimeReport>,
    ),
    NodeError,
> {
    let (report_tx, report_rx) = std::sync::mpsc::channel();
    let handle = std::thread::Builder::new()
        .name("control".to_owned())
        .spawn(move || {
            minimise_timer_slack();
            let report = match realtime {
                Some(rt) => make_current_thread_realtime(rt.priority, rt.cpu),
                None => RealtimeReport::default(),
            };
            let _ = report_tx.send(report);
            control.run(timing, |_, _| {})
        })
        .map_err(|e| NodeError::Thread(format!("cannot start the control thread: {e}")))?;
    Ok((handle, report_rx))
}

/// Logs what `--realtime` got, warning clearly for each part that was refused.
pub fn log_realtime_report(report: &RealtimeReport) {
    for line in report.lines() {
        if line.contains("NOT") {
            tracing::warn!("--realtime: {line}");
        } else {
            tracing::info!("--realtime: {line}");
        }
    }
}

/// The node's options: every parameter declared, `ros2 param set` checked and applied through
/// the gate, and the parameter services on the service mapping of `RMW_IMPLEMENTATION` (as
/// `/reset_holding_pose`), so `ros2 param` reaches them from a Cyclone shell too.
fn node_options(gate: &Arc<Mutex<ParamGate>>, env: &RosEnv) -> Result<NodeOptions, NodeError> {
    let mut node_options = NodeOptions::new()
        .enable_rosout(true)
        .parameter_service_mapping(env.service_mapping)
        .max_parameters_per_request(Some(param_bridge::MAX_PARAMETERS_PER_REQUEST));
    // Each with its `ros2 param describe` descriptor from the tables; the non-runtime ones are
    // read-only, and the gate's reason is the one a refused set gets.
    let mut descriptors: BTreeMap<String, ParameterDescriptor> = param_bridge::descriptors()
        .into_iter()
        .map(|d| (d.name.clone(), d))
        .collect();
    for (name, value) in gate
        .lock()
        .map_err(|_| NodeError::Thread("parameter gate".into()))?
        .declarations()
    {
        node_options = match descriptors.remove(&name) {
            Some(descriptor) => {
                node_options.declare_parameter_with_descriptor(&name, value, descriptor)
            }
            None => node_options.declare_parameter(&name, value),
        };
    }
    let validator_gate = gate.clone();
    let action_gate = gate.clone();
    Ok(node_options
        .parameter_validator(Box::new(move |name, value| {
            let gate = validator_gate
                .lock()
                .map_err(|_| "parameter gate unusable".to_owned())?;
            gate.check(name, value).map(|_| ())
        }))
        .parameter_set_action(Box::new(move |name, value| {
            let mut gate = action_gate
                .lock()
                .map_err(|_| "parameter gate unusable".to_owned())?;
            gate.apply(name, value)
        })))
}

/// The node's subscriptions.
struct Inputs {
    cmd: Subscription<Exact<Twist>>,
    odom: Subscription<Exact<nav_msgs::Odometry>>,
    state: tasks::StateReaders,
    sensors: crate::sensors::SensorSubscriptions,
}

fn subscribe(node: &mut ros2_client::Node, params: &NodeParams) -> Result<Inputs, NodeError> {
    let odom_topic = params.odom_topic.as_str();
    let cmd_topic = node
        .create_topic(
            &ros_name(guppy_msgs::topics::CMD_VEL_TOPIC)?,
            type_name::<Twist>(),
            &default_qos(),
        )
        .map_err(ros("/cmd_vel topic"))?;
    let odom_topic = node
        .create_topic(
            &ros_name(odom_topic)?,
            type_name::<nav_msgs::Odometry>(),
            &default_qos(),
        )
        .map_err(ros("odometry topic"))?;
    let state_topic = node
        .create_topic(
            &ros_name(STATE_TOPIC)?,
            type_name::<State>(),
            &latched_qos(),
        )
        .map_err(ros("/state topic"))?;
    Ok(Inputs {
        cmd: node
            .create_subscription(&cmd_topic, Some(latest_qos()))
            .map_err(ros("/cmd_vel subscription"))?,
        odom: node
            .create_subscription(&odom_topic, Some(latest_qos()))
            .map_err(ros("odometry subscription"))?,
        state: tasks::StateReaders {
            latched: node
                .create_subscription(&state_topic, Some(latched_qos()))
                .map_err(ros("/state subscription"))?,
            volatile: node
                .create_subscription(&state_topic, Some(latest_qos()))
                .map_err(ros("/state subscription"))?,
        },
        sensors: crate::sensors::subscribe(node, params)?,
    })
}

/// A publisher on `topic` (ROS name) with ROS's default QoS.
fn default_publisher<M: RosMessage + serde::Serialize>(
    node: &mut ros2_client::Node,
    topic: &str,
) -> Result<ros2_client::Publisher<M>, NodeError> {
    let what = || format!("{topic} publisher");
    let topic = node
        .create_topic(&ros_name(topic)?, type_name::<M>(), &default_qos())
        .map_err(|e| NodeError::Ros(format!("{}: {e:?}", what())))?;
    node.create_publisher(&topic, None)
        .map_err(|e| NodeError::Ros(format!("{}: {e:?}", what())))
}

/// The node's publishers: motor forces, its two wrenches, hold target and pulse widths (under
/// its own name), diagnostics.
fn advertise(
    node: &mut ros2_client::Node,
    config: &NodeConfig,
    motors: usize,
    fq_name: &str,
) -> Result<Outputs, NodeError> {
    let mut forces = Vec::with_capacity(motors);
    for i in 0..motors {
        let topic = motor_force_topic(node, i)?;
        forces.push(
            node.create_publisher(&topic, None)
                .map_err(ros("motor force publisher"))?,
        );
    }
    let own = |topic: &str| format!("{}/{topic}", fq_name.trim_end_matches('/'));
    Ok(Outputs {
        forces,
        desired: default_publisher(node, &own(WRENCH_DESIRED_TOPIC))?,
        achieved: default_publisher(node, &own(WRENCH_ACHIEVED_TOPIC))?,
        hold_target: default_publisher(node, &own(HOLD_TARGET_TOPIC))?,
        pulses: default_publisher(node, &own(THRUSTER_PULSES_TOPIC))?,
        pulse_widths: PulseWidths::new(config),
        diagnostics: default_publisher(node, "/diagnostics")?,
        thruster_faults: crate::faults::latched_publisher(node, &own(THRUSTER_FAULTS_TOPIC))?,
    })
}

fn hold_server(
    node: &mut ros2_client::Node,
    env: &RosEnv,
) -> Result<Server<SetHoldPoseRequest, SetHoldPoseResponse>, NodeError> {
    node.create_server::<SetHoldPoseRequest, SetHoldPoseResponse>(
        env.service_mapping,
        &ros_name(HOLD_SERVICE)?,
        &ServiceTypeName::new(SetHoldPose::PACKAGE, SetHoldPose::NAME),
        default_qos(),
        default_qos(),
    )
    .map_err(ros("/reset_holding_pose server"))
}

/// The channels between the ROS side and the control thread, the loop's outputs starting at
/// zero thrust in the configured initial state.
fn loop_channels(config: &NodeConfig, motors: usize) -> Result<(RosEnds, ControlEnds), NodeError> {
    channels(LoopOutputs::initial(
        motors,
        config.node.initial_state,
        u64::from(config.controller.dt_us) * 1000,
    ))
    .map_err(eventfd_error)
}

fn eventfd_error(e: std::io::Error) -> NodeError {
    NodeError::Thread(format!("the outputs-ready eventfd: {e}"))
}

/// The control loop around `controller` (the node's supervisor settings) and, when
/// `fault_model_file` names one, the fault detector on its model, started on its thread
/// ([`start_control_thread`]).
fn start_control(
    (controller, fault_detector): (
        ChassisController,
        Option<guppy_control::fault::FaultDetector>,
    ),
    ends: ControlEnds,
    thrusters: NodeThrusters,
    options: &NodeRunOptions,
) -> Result<std::thread::JoinHandle<LoopOutputs>, NodeError> {
    let settings = options.config.node.supervisor_settings();
    let mut control = ControlLoop::new(controller, ends, thrusters, settings);
    if fault_detector.is_some() {
        tracing::info!(
            "thruster fault detector on the model of {}",
            options.config.node.fault_model_file
        );
        control.set_fault_detector(fault_detector);
    }
    control.set_sensor_settings(options.config.node.sensor_settings());
    start_control_thread(control, options)
}

/// The spinner's work, logging the error it may stop with.
fn spin_logged(spinner: ros2_client::Spinner) -> impl std::future::Future<Output = ()> {
    spinner.spin().map(|result| {
        if let Err(e) = result {
            tracing::error!("ROS spinner stopped: {e:?}");
        }
    })
}

/// Starts the control thread and logs what `--realtime` got.
fn start_control_thread(
    control: ControlLoop<NodeThrusters>,
    options: &NodeRunOptions,
) -> Result<std::thread::JoinHandle<LoopOutputs>, NodeError> {
    let (handle, report_rx) = spawn_control_thread(control, options.realtime, options.timing)?;
    if let Ok(report) = report_rx.recv() {
        log_realtime_report(&report);
    }
    Ok(handle)
}

fn log_start(options: &NodeRunOptions, fq_name: &str, motors: usize) {
    let config = &options.config;
    tracing::info!(
        "{fq_name}: {motors} motors, loop {} Hz, initial state {}, odometry on {}, cmd_timeout \
         {} s, odom_timeout {} s, thrusters: {}",
        config.controller.loop_rate_hz(),
        config.node.initial_state,
        config.node.odom_topic,
        config.node.cmd_timeout_s,
        config.node.odom_timeout_s,
        match &options.output {
            OutputChoice::None => "none (topics only)".to_owned(),
            OutputChoice::Configured { can_interface } => match config.pwm.output {
                guppy_pwm::params::OutputKind::Can => format!("CAN {can_interface}"),
                kind => kind.name().to_owned(),
            },
        }
    );
}

/// The node in the ROS graph with its endpoints.
struct Graph {
    node: ros2_client::Node,
    fq_name: String,
    inputs: Inputs,
    publishers: Outputs,
    server: Server<SetHoldPoseRequest, SetHoldPoseResponse>,
}

fn node_name(options: &NodeRunOptions) -> Result<NodeName, NodeError> {
    NodeName::new(&options.namespace, &options.node_name).map_err(|e| NodeError::Config {
        message: format!(
            "node name {:?} in namespace {:?} is invalid: {e:?}",
            options.node_name, options.namespace
        ),
    })
}

/// The DDS request topics of the node's parameter services, each with the largest request
/// read ([`param_bridge::MAX_PARAMETER_REQUEST_BYTES`]), named as ros2-client names them.
fn parameter_request_limits(options: &NodeRunOptions) -> Result<Vec<(String, usize)>, NodeError> {
    let node_name = node_name(options)?;
    let fq_name = node_name.fully_qualified_name();
    param_bridge::PARAMETER_SERVICES
        .iter()
        .map(|service| {
            let name =
                ros2_client::Name::new(&fq_name, service).map_err(|e| NodeError::Config {
                    message: format!("parameter service {fq_name}/{service}: {e:?}"),
                })?;
            Ok((
                name.to_dds_name("rq", &node_name, "Request"),
                param_bridge::MAX_PARAMETER_REQUEST_BYTES,
            ))
        })
        .collect()
}

fn join_graph(
    context: &ros2_client::Context,
    options: &NodeRunOptions,
    gate: &Arc<Mutex<ParamGate>>,
    motors: usize,
    env: &RosEnv,
) -> Result<Graph, NodeError> {
    let node_name = node_name(options)?;
    let mut node = context
        .new_node(node_name, node_options(gate, env)?)
        .map_err(ros("node"))?;
    let fq_name = node.fully_qualified_name();
    let inputs = subscribe(&mut node, &options.config.node)?;
    let publishers = advertise(&mut node, &options.config, motors, &fq_name)?;
    let server = hold_server(&mut node, env)?;
    Ok(Graph {
        node,
        fq_name,
        inputs,
        publishers,
        server,
    })
}

/// Whether `options` ask the node to stop now (the stop flag, or `run_for` since `started`).
fn stop_requested(options: &NodeRunOptions, started: Instant) -> bool {
    options
        .stop
        .as_ref()
        .is_some_and(|s| s.load(Ordering::Acquire))
        || options
            .run_for
            .is_some_and(|limit| started.elapsed() >= limit)
}

/// Runs the node until `options.stop` is set (or `run_for` has passed), then shuts down with
/// zero thrust on every output.
pub fn run_node(options: NodeRunOptions, env: RosEnv) -> Result<NodeSummary, NodeError> {
    let config = &options.config;
    let controller = ChassisController::new(&config.controller)?;
    let fault_detector = crate::faults::detector_for(&config.controller, &config.node)?;
    let motors = controller.motor_count();
    let thrusters = NodeThrusters::open(&options.output, config, motors)?;
    tracing::info!("ROS 2: {}", env.describe());
    let context = env.context_with_topic_limits(&parameter_request_limits(&options)?)?;

    let (ends, control_ends) = loop_channels(config, motors)?;
    let RosEnds {
        mut cmd,
        mut odom,
        mut state,
        sensors,
        commands,
        returned,
        outputs,
        lateness,
        acks,
        stop,
        wake,
        outputs_ready,
    } = ends;
    let outputs_ready = async_io::Async::new(outputs_ready).map_err(eventfd_error)?;
    let commands = Arc::new(Mutex::new(commands));
    let sim_publish_hz = Arc::new(AtomicU64::new(config.node.sim_publish_hz.to_bits()));
    let gate = param_gate(config, &commands, &sim_publish_hz);

    let Graph {
        mut node,
        fq_name,
        inputs,
        publishers,
        server,
    } = join_graph(&context, &options, &gate, motors, &env)?;
    let spinner = node.spinner().map_err(ros("spinner"))?;

    let control_handle = start_control(
        (controller, fault_detector),
        control_ends,
        thrusters,
        &options,
    )?;
    log_start(&options, &fq_name, motors);

    let counters = RefCell::new(RosCounters::default());
    let sensor_cell = RefCell::new(crate::sensors::SensorCell::new(sensors));
    let pressure_check = crate::sensors::PressureCheck::new(
        &config.node,
        config.controller.water_density,
        config.controller.gravity,
    );
    let readers = LoopReaders::new(outputs, lateness, returned);
    let link = HoldLink {
        commands: &commands,
        acks: &acks,
        ids: Cell::new(0),
        log_limit: Cell::new(RateLimit::per_second()),
    };
    let faults = RefCell::new(FaultBoard::default());
    let fault_link = FaultLink {
        node: &node,
        publisher: &publishers.thruster_faults,
        gate: &gate,
        fq_name: &fq_name,
    };
    let started = Instant::now();

    // Drop order at the end: the node while the spinner still runs (so the node's drop can
    // tell it to stop), then the spinner, then the participant (so nothing is left to remove
    // from a participant already gone).
    let mut spin = Box::pin(spin_logged(spinner));
    let work = async {
        futures::join!(
            tasks::cmd_input(&inputs.cmd, &mut cmd, &wake, &counters),
            tasks::odom_input(&inputs.odom, &mut odom, &wake, &counters),
            tasks::state_input(&inputs.state, &mut state, &counters),
            crate::sensors::inputs(&inputs.sensors, &sensor_cell, &pressure_check, &counters),
            crate::sensors::mode_log(&readers.outputs),
            tasks::state_publishers(&context, &counters),
            tasks::hold_service(&server, &link, &counters),
            tasks::publisher(
                &publishers,
                &readers,
                &outputs_ready,
                &sim_publish_hz,
                &counters
            ),
            tasks::diagnostics(&fq_name, &publishers, &readers, &gate, &faults, &counters),
            crate::faults::fault_reports(&fault_link, &readers.outputs, &faults, &counters),
        );
    };
    let stop_requested = || stop_requested(&options, started);
    async_io::block_on(run_until_stopped(spin.as_mut(), work, stop_requested));

    let summary = stop_control(&stop, control_handle, &publishers, *counters.borrow())?;
    // Every reader and writer before the node, the node before the participant: the
    // participant then announces its departure and the node leaves the graph.
    drop((inputs, server, publishers));
    drop(node);
    drop(spin);
    drop(context);
    Ok(summary)
}

/// The gate `ros2 param set` goes through, starting from the loaded parameters.
fn param_gate(
    config: &NodeConfig,
    commands: &Arc<Mutex<rtrb::Producer<crate::shared::ControlCommand>>>,
    sim_publish_hz: &Arc<AtomicU64>,
) -> Arc<Mutex<ParamGate>> {
    Arc::new(Mutex::new(ParamGate::new(
        config.controller.clone(),
        config.node.clone(),
        commands.clone(),
        sim_publish_hz.clone(),
    )))
}

/// Shutdown: the control thread stops (zeroing CAN) and hands back its last outputs, then
/// zeros go out on every topic.
fn stop_control(
    stop: &AtomicBool,
    control: std::thread::JoinHandle<LoopOutputs>,
    publishers: &Outputs,
    ros: RosCounters,
) -> Result<NodeSummary, NodeError> {
    tracing::info!("shutting down: zero thrust on every output");
    stop.store(true, Ordering::Release);
    let last = control
        .join()
        .map_err(|_| NodeError::Thread("the control thread panicked".to_owned()))?;
    publish_zeros(publishers, publishers.forces.len());
    Ok(NodeSummary { last, ros })
}

/// Zeros on every motor topic and both wrenches, neutral pulses, a few times (reliable, but a
/// peer may have joined late), then time for the DDS writer threads to deliver before the
/// participant goes.
fn publish_zeros(publishers: &Outputs, motors: usize) {
    let zeros = vec![0.0; motors];
    for _ in 0..3 {
        let neutral = publishers.pulse_widths.neutral();
        publishers.publish(&zeros, neutral, &Vector6::zeros(), &Vector6::zeros());
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(100));
}
