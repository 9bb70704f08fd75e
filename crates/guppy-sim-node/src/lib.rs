//! # guppy-sim-node
//!
//! `guppy sim-node`: plays Gazebo's part over ROS 2. It subscribes the motor force topics
//! (`/sim/motor_forces/m_i`, std_msgs/Float32, N; like Gazebo's thruster plugin, |F| < 0.1 N
//! counts as 0 and the last value holds until replaced), integrates the simulated vehicle
//! ([`guppy_sim::Simulator`] in direct-force mode) in real time, and publishes its odometry
//! (nav_msgs/Odometry, `odom` -> `base_link`, at the sensor's rate, 50 Hz for the built-in
//! vehicles, with its latency and noise) and the true state on `/sim/ground_truth`.
//!
//! The simulated IMU (`sensor_msgs/Imu`, `base_link`), pressure sensor
//! (`sensor_msgs/FluidPressure`, absolute Pa) and DVL (`geometry_msgs/TwistWithCovarianceStamped`
//! in `dvl_link`) are published as the simulator produces them, each only when the vehicle
//! file switches it on (`imu.enabled`, `pressure.enabled`, `dvl.enabled`; their rates,
//! latencies and noise there too, [`guppy_sim::sensors`]). [`SimNodeOptions::publish_odometry`]
//! off stops the odometry, so the node controls from the IMU and the pressure alone.
//!
//! Stamps are the system clock at start plus the simulated time, so they read as wall-clock
//! time as long as the simulation keeps up (it runs at over 1000x real time).

use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use async_io::Timer;
use futures::{FutureExt, StreamExt, pin_mut};
use guppy_control::supervisor::seconds_to_ns;
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::geometry_msgs::{Covariance, TwistWithCovariance, TwistWithCovarianceStamped};
use guppy_msgs::nav_msgs::Odometry;
use guppy_msgs::sensor_msgs::{FluidPressure, Imu};
use guppy_msgs::std_msgs::Float32;
use guppy_msgs::std_msgs::Header;
use guppy_node::node::{motor_force_topic, run_until_stopped};
use guppy_node::ros_env::{RosEnv, default_qos, ros_name, type_name};
use guppy_node::{NodeError, ros};
use guppy_sim::sensors::{DvlReading, ImuReading, PressureReading, SensorSettings};
use guppy_sim::{SimConfig, SimError, Simulator};
use ros2_client::{NodeName, NodeOptions, Publisher, Subscription};

/// Why the sim-node could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimNodeError {
    /// The simulation could not be built from its configuration.
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
    /// ROS 2 set-up failed, or a name is invalid.
    #[error(transparent)]
    Node(#[from] NodeError),
}

/// What kind of [`SimNodeError`]: the simulator's or the node's kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimNodeErrorKind {
    /// The simulation could not be built (its configuration is the input).
    Sim(guppy_sim::SimErrorKind),
    /// ROS 2 set-up or a name.
    Node(guppy_node::NodeErrorKind),
}

impl SimNodeErrorKind {
    /// Whether the user's input (arguments, files, environment) is at fault.
    pub fn is_input(self) -> bool {
        match self {
            Self::Sim(kind) => kind.is_input(),
            Self::Node(kind) => kind.is_input(),
        }
    }
}

impl SimNodeError {
    /// Its kind.
    pub fn kind(&self) -> SimNodeErrorKind {
        match self {
            Self::Sim(e) => SimNodeErrorKind::Sim(e.kind()),
            Self::Node(e) => SimNodeErrorKind::Node(e.kind()),
        }
    }
}

/// Forces below this magnitude (N) are taken as zero, as Gazebo's thruster plugin does.
pub const GAZEBO_FORCE_DEADBAND_N: f64 = 0.1;
/// Most physics steps per wake-up: beyond that the simulation drops time rather than spiral.
const MAX_STEPS_PER_WAKE: u64 = 500;

/// Everything `guppy sim-node` starts with.
#[derive(Clone, Debug)]
pub struct SimNodeOptions {
    /// Node name (default `guppy_sim`).
    pub node_name: String,
    /// Namespace (default `/`).
    pub namespace: String,
    /// The simulation.
    pub sim: SimConfig,
    /// Odometry topic (default `/odometry/filtered`).
    pub odom_topic: String,
    /// Ground-truth topic (default `/sim/ground_truth`).
    pub truth_topic: String,
    /// Publish the odometry (off: the node has only the other sensors).
    pub publish_odometry: bool,
    /// IMU topic (default `/imu/data`), used when the vehicle file switches the IMU on.
    pub imu_topic: String,
    /// Pressure topic (default `/pressure`).
    pub pressure_topic: String,
    /// DVL topic (default `/dvl/twist`).
    pub dvl_topic: String,
    /// Stop after this long; `None` runs until `stop`.
    pub run_for: Option<Duration>,
    /// Stop when this is set (the binary sets it from SIGINT / SIGTERM).
    pub stop: Arc<AtomicBool>,
}

/// What a sim-node run did.
#[derive(Clone, Copy, Debug, Default)]
pub struct SimSummary {
    /// Simulated time at the end (s).
    pub sim_time_s: f64,
    /// Odometry messages published.
    pub odometry_published: u64,
    /// IMU, pressure and DVL messages published.
    pub sensors_published: [u64; 3],
    /// Force messages received.
    pub forces_received: u64,
    /// Force messages dropped (non-finite).
    pub forces_rejected: u64,
    /// Simulated time dropped because the simulation fell behind (s).
    pub dropped_s: f64,
}

/// The sim-node's endpoints.
struct Endpoints {
    /// `/sim/motor_forces/m_i`, one per motor.
    forces: Vec<Subscription<Float32>>,
    /// The (noisy, late) odometry.
    odom: Publisher<Odometry>,
    /// The true state.
    truth: Publisher<Odometry>,
    /// The IMU, pressure and DVL, each if switched on.
    sensors: SensorPublishers,
}

/// The sensors' publishers, each only if the vehicle file switches the sensor on.
struct SensorPublishers {
    imu: Option<Publisher<Imu>>,
    pressure: Option<Publisher<FluidPressure>>,
    dvl: Option<Publisher<TwistWithCovarianceStamped>>,
}

fn publisher_if<M: guppy_msgs::RosMessage + ros2_client::Message>(
    node: &mut ros2_client::Node,
    on: bool,
    name: &str,
    what: &'static str,
) -> Result<Option<Publisher<M>>, NodeError> {
    if !on {
        return Ok(None);
    }
    let topic = node
        .create_topic(&ros_name(name)?, type_name::<M>(), &default_qos())
        .map_err(ros(what))?;
    node.create_publisher(&topic, None)
        .map(Some)
        .map_err(ros(what))
}

fn sensor_publishers(
    node: &mut ros2_client::Node,
    options: &SimNodeOptions,
) -> Result<SensorPublishers, NodeError> {
    let s = &options.sim.sensors;
    Ok(SensorPublishers {
        imu: publisher_if(node, s.imu.enabled, &options.imu_topic, "IMU publisher")?,
        pressure: publisher_if(
            node,
            s.pressure.enabled,
            &options.pressure_topic,
            "pressure publisher",
        )?,
        dvl: publisher_if(node, s.dvl.enabled, &options.dvl_topic, "DVL publisher")?,
    })
}

/// A 3 x 3 diagonal (row major) of these variances.
fn diagonal3(variances: [f64; 3]) -> [f64; 9] {
    let mut m = [0.0; 9];
    for (i, v) in variances.into_iter().enumerate() {
        m[4 * i] = v;
    }
    m
}

fn header(stamp: Time, frame: &str) -> Header {
    Header {
        stamp,
        frame_id: frame.to_owned(),
    }
}

/// The simulated IMU's sample as `sensor_msgs/Imu` in `base_link`: covariances from its white
/// noise; no linear acceleration (`linear_acceleration_covariance[0] = -1`, REP-145).
pub fn imu_msg(reading: &ImuReading, settings: &SensorSettings, stamp: Time) -> Imu {
    let i = &settings.imu;
    let mut no_acceleration = [0.0; 9];
    no_acceleration[0] = -1.0;
    Imu {
        header: header(stamp, "base_link"),
        orientation: (&reading.orientation).into(),
        orientation_covariance: diagonal3(i.attitude_noise_rad.map(|n| n * n).into()),
        angular_velocity: (&reading.angular_velocity).into(),
        angular_velocity_covariance: diagonal3([i.gyro_noise_rad_s.powi(2); 3]),
        linear_acceleration: Default::default(),
        linear_acceleration_covariance: no_acceleration,
    }
}

/// The simulated pressure sample as `sensor_msgs/FluidPressure` (absolute Pa).
pub fn pressure_msg(
    reading: &PressureReading,
    settings: &SensorSettings,
    stamp: Time,
) -> FluidPressure {
    FluidPressure {
        header: header(stamp, "pressure_link"),
        fluid_pressure: reading.pressure_pa,
        variance: settings.pressure.noise_pa.powi(2),
    }
}

/// The simulated DVL sample as `geometry_msgs/TwistWithCovarianceStamped` in `dvl_link` (its
/// own frame; no angular part, its variance -1).
pub fn dvl_msg(
    reading: &DvlReading,
    settings: &SensorSettings,
    stamp: Time,
) -> TwistWithCovarianceStamped {
    let variance = settings.dvl.noise_m_s.powi(2);
    let mut covariance = [0.0; 36];
    for k in 0..6 {
        covariance[7 * k] = if k < 3 { variance } else { -1.0 };
    }
    let mut twist = TwistWithCovariance {
        covariance: Covariance(covariance),
        ..TwistWithCovariance::default()
    };
    twist.twist.linear = (&reading.velocity).into();
    TwistWithCovarianceStamped {
        header: header(stamp, "dvl_link"),
        twist,
    }
}

fn endpoints(
    node: &mut ros2_client::Node,
    options: &SimNodeOptions,
    motors: usize,
) -> Result<Endpoints, NodeError> {
    let mut forces = Vec::with_capacity(motors);
    for i in 0..motors {
        let topic = motor_force_topic(node, i)?;
        forces.push(
            node.create_subscription(&topic, Some(default_qos()))
                .map_err(ros("motor force subscription"))?,
        );
    }
    let mut odometry_publisher = |name: &str, what: &'static str| {
        let topic = node
            .create_topic(&ros_name(name)?, type_name::<Odometry>(), &default_qos())
            .map_err(ros(what))?;
        node.create_publisher(&topic, None).map_err(ros(what))
    };
    Ok(Endpoints {
        forces,
        odom: odometry_publisher(&options.odom_topic, "odometry publisher")?,
        truth: odometry_publisher(&options.truth_topic, "ground truth publisher")?,
        sensors: sensor_publishers(node, options)?,
    })
}

/// One motor's force topic into `forces[motor]` (N; below the Gazebo dead band taken as 0,
/// non-finite values dropped and counted).
async fn force_input(
    motor: usize,
    sub: &Subscription<Float32>,
    forces: &RefCell<Vec<f64>>,
    summary: &RefCell<SimSummary>,
) {
    let stream = sub.async_stream();
    pin_mut!(stream);
    while let Some(Ok((msg, _))) = stream.next().await {
        let force = f64::from(msg.data);
        if force.is_finite() {
            forces.borrow_mut()[motor] = if force.abs() < GAZEBO_FORCE_DEADBAND_N {
                0.0
            } else {
                force
            };
            summary.borrow_mut().forces_received += 1;
        } else {
            summary.borrow_mut().forces_rejected += 1;
        }
    }
}

/// Wall-clock time of the run: stamps are the system clock at start plus simulated time.
#[derive(Clone, Copy)]
struct Clock {
    start_stamp_ns: i64,
    started: Instant,
}

impl Clock {
    fn stamp(self, sim_ns: u64) -> Time {
        Time::from_nanos(self.start_stamp_ns + sim_ns as i64)
    }
}

/// Steps the simulation to the wall clock every 2 ms (at most [`MAX_STEPS_PER_WAKE`] steps a
/// wake-up, dropping the rest), with the latest forces, publishing odometry as the sensor
/// produces it and the true state at the odometry rate.
async fn step_loop(
    sim: &mut Simulator,
    endpoints: &Endpoints,
    forces: &RefCell<Vec<f64>>,
    summary: &RefCell<SimSummary>,
    clock: Clock,
    publish_odometry: bool,
) {
    let dt_ns = sim.dt_ns();
    let mut dropped_ns = 0u64;
    let mut truth_next_ns = 0u64;
    let truth_period_ns = seconds_to_ns(1.0 / sim.config().odometry.rate_hz).unwrap_or(u64::MAX);
    let mut applied = vec![0.0; forces.borrow().len()];
    loop {
        Timer::after(Duration::from_millis(2)).await;
        let target_ns = clock.started.elapsed().as_nanos() as u64 - dropped_ns;
        let mut steps = 0;
        while sim.time_ns() + dt_ns <= target_ns {
            if steps == MAX_STEPS_PER_WAKE {
                dropped_ns += target_ns - sim.time_ns();
                break;
            }
            applied.copy_from_slice(&forces.borrow());
            if let Err(e) = sim.set_motor_forces(&applied).and_then(|()| sim.step()) {
                tracing::error!("simulation stopped: {e}");
                return;
            }
            steps += 1;
            publish_sensors(sim, endpoints, summary, clock);
            while let Some(o) = sim.pop_odometry() {
                if !publish_odometry {
                    continue;
                }
                let stamp = clock.stamp(o.stamp_ns);
                let msg =
                    Odometry::from_state(stamp, &o.position_world_m, &o.orientation, &o.twist_body);
                if endpoints.odom.publish(msg).is_ok() {
                    summary.borrow_mut().odometry_published += 1;
                }
            }
            if sim.time_ns() >= truth_next_ns {
                truth_next_ns = sim.time_ns() + truth_period_ns;
                let body = sim.body();
                let stamp = clock.stamp(sim.time_ns());
                let _ = endpoints.truth.publish(Odometry::from_state(
                    stamp,
                    &body.position_world_m,
                    &body.orientation,
                    &body.twist_body,
                ));
            }
        }
        let mut s = summary.borrow_mut();
        s.sim_time_s = sim.time_s();
        s.dropped_s = dropped_ns as f64 * 1e-9;
    }
}

/// The sensors switched on, with their rates and topics (`none` for none).
fn sensors_text(options: &SimNodeOptions) -> String {
    let s = &options.sim.sensors;
    let on = [
        (s.imu.enabled, "IMU", s.imu.rate_hz, &options.imu_topic),
        (
            s.pressure.enabled,
            "pressure",
            s.pressure.rate_hz,
            &options.pressure_topic,
        ),
        (s.dvl.enabled, "DVL", s.dvl.rate_hz, &options.dvl_topic),
    ];
    let parts: Vec<String> = on
        .iter()
        .filter(|(enabled, ..)| *enabled)
        .map(|(_, name, hz, topic)| format!("{name} {hz} Hz on {topic}"))
        .collect();
    if parts.is_empty() {
        "none".to_owned()
    } else {
        parts.join(", ")
    }
}

/// Publishes the IMU, pressure and DVL samples the simulator has ready (a sensor switched off
/// has none), each stamped with its measurement time.
fn publish_sensors(
    sim: &mut Simulator,
    endpoints: &Endpoints,
    summary: &RefCell<SimSummary>,
    clock: Clock,
) {
    let settings = sim.config().sensors;
    let p = &endpoints.sensors;
    let mut sent = [0u64; 3];
    while let Some(r) = sim.pop_imu() {
        if let Some(publisher) = &p.imu {
            let msg = imu_msg(&r, &settings, clock.stamp(r.stamp_ns));
            sent[0] += u64::from(publisher.publish(msg).is_ok());
        }
    }
    while let Some(r) = sim.pop_pressure() {
        if let Some(publisher) = &p.pressure {
            let msg = pressure_msg(&r, &settings, clock.stamp(r.stamp_ns));
            sent[1] += u64::from(publisher.publish(msg).is_ok());
        }
    }
    while let Some(r) = sim.pop_dvl() {
        if let Some(publisher) = &p.dvl {
            let msg = dvl_msg(&r, &settings, clock.stamp(r.stamp_ns));
            sent[2] += u64::from(publisher.publish(msg).is_ok());
        }
    }
    let mut s = summary.borrow_mut();
    for (total, n) in s.sensors_published.iter_mut().zip(sent) {
        *total += n;
    }
}

/// Runs the simulated vehicle until `options.stop` is set (or `run_for` has passed).
pub fn run_sim_node(options: SimNodeOptions, env: RosEnv) -> Result<SimSummary, SimNodeError> {
    let mut sim = Simulator::new(&options.sim)?;
    let motors = sim.motor_count();
    tracing::info!("ROS 2: {}", env.describe());
    let context = env.context()?;
    let node_name =
        NodeName::new(&options.namespace, &options.node_name).map_err(|e| NodeError::Config {
            message: format!("node name {:?} is invalid: {e:?}", options.node_name),
        })?;
    let mut node = context
        .new_node(node_name, NodeOptions::new().enable_rosout(true))
        .map_err(ros("node"))?;
    let endpoints = endpoints(&mut node, &options, motors)?;
    let spinner = node.spinner().map_err(ros("spinner"))?;
    tracing::info!(
        "sim-node: {motors} motors, physics {} Hz, odometry {}, sensors: {}",
        options.sim.physics_rate_hz,
        if options.publish_odometry {
            format!(
                "{} Hz on {}",
                options.sim.odometry.rate_hz, options.odom_topic
            )
        } else {
            "off".to_owned()
        },
        sensors_text(&options)
    );

    let forces = RefCell::new(vec![0.0; motors]);
    let summary = RefCell::new(SimSummary::default());
    let clock = Clock {
        start_stamp_ns: Time::now().as_nanos(),
        started: Instant::now(),
    };
    // Drop order at the end: the node while the spinner still runs (so the node's drop can
    // tell it to stop), then the spinner, then the participant (so nothing is left to remove
    // from a participant already gone).
    let mut spin = Box::pin(spinner.spin().map(|_| ()));
    let force_tasks = futures::future::join_all(
        (endpoints.forces.iter().enumerate())
            .map(|(m, sub)| force_input(m, sub, &forces, &summary)),
    );
    let work = async {
        futures::join!(
            force_tasks,
            step_loop(
                &mut sim,
                &endpoints,
                &forces,
                &summary,
                clock,
                options.publish_odometry
            )
        );
    };
    let stop_requested = || {
        options.stop.load(Ordering::Acquire)
            || options
                .run_for
                .is_some_and(|limit| clock.started.elapsed() >= limit)
    };
    async_io::block_on(run_until_stopped(spin.as_mut(), work, stop_requested));
    let summary = *summary.borrow();
    drop(endpoints);
    drop(node);
    drop(spin);
    drop(context);
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_node::sensors::{PressureCheck, dvl_from_msg, imu_from_msg, pressure_from_msg};
    use nalgebra::{UnitQuaternion, Vector3};

    /// What the sim-node publishes is what the node takes: the same numbers through its checks.
    #[test]
    fn simulated_samples_pass_the_nodes_checks_unchanged() {
        let settings = SensorSettings::default();
        let orientation = UnitQuaternion::from_euler_angles(0.1, -0.2, 1.5);
        let imu = ImuReading {
            stamp_ns: 1,
            available_ns: 2,
            orientation,
            angular_velocity: Vector3::new(0.01, 0.02, -0.3),
        };
        let msg = imu_msg(&imu, &settings, Time::default());
        assert_eq!(msg.linear_acceleration_covariance[0], -1.0);
        // 0.05 deg of attitude noise about x: (0.05 pi / 180)^2 rad^2 on the diagonal.
        let expected = (0.05f64.to_radians()).powi(2);
        assert!((msg.orientation_covariance[0] - expected).abs() < 1e-15);
        assert_eq!(msg.orientation_covariance[1], 0.0);
        let taken = imu_from_msg(&msg).expect("taken");
        assert_eq!(taken.orientation, *orientation.quaternion());
        assert_eq!(taken.angular_velocity, imu.angular_velocity);

        let pressure = PressureReading {
            stamp_ns: 1,
            available_ns: 2,
            pressure_pa: 101_325.0 + 2.0 * 1000.0 * 9.80665,
        };
        let msg = pressure_msg(&pressure, &settings, Time::default());
        assert_eq!(msg.variance, 400.0, "20 Pa of noise");
        let check = PressureCheck {
            surface_pa: 101_325.0,
            density: 1000.0,
            gravity: 9.80665,
        };
        assert_eq!(pressure_from_msg(&msg, &check), Ok(pressure.pressure_pa));

        let dvl = DvlReading {
            stamp_ns: 1,
            available_ns: 2,
            velocity: Vector3::new(0.3, -0.05, 0.01),
        };
        let msg = dvl_msg(&dvl, &settings, Time::default());
        assert_eq!(msg.header.frame_id, "dvl_link");
        assert_eq!(msg.twist.covariance.0[7], 0.005f64.powi(2));
        assert_eq!(msg.twist.covariance.0[21], -1.0);
        assert_eq!(dvl_from_msg(&msg), Ok(dvl.velocity));
    }
}
