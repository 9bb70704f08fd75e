//! The sensors besides odometry: `sensor_msgs/Imu` on `imu_topic`, `sensor_msgs/FluidPressure`
//! on `pressure_topic` and a DVL's `geometry_msgs/TwistWithCovarianceStamped` on `dvl_topic`,
//! each subscribed by default (a vehicle that publishes none of them loses nothing).
//!
//! Each sample is checked here ([`imu_from_msg`], [`pressure_from_msg`], [`dvl_from_msg`]);
//! a bad one is refused with its reason ([`SampleRefusal`]) and counted in
//! [`RosCounters::rejected`] as odometry's are (an over-long frame name in
//! [`RosCounters::rejected_size`] too). A good one is stamped on arrival and written, with
//! the latest of the other two, into the control thread's sensor cell
//! ([`crate::shared::RosEnds::sensors`]), which the next tick hands the shared tick
//! ([`guppy_control::tick::TickInputs::sensors`]): there each axis's mode is decided from
//! what is fresh, the mounting and lever arm of the DVL applied and the depth taken from the
//! pressure ([`guppy_control::sources`]). Sensor samples do not wake the control thread (a
//! 400 Hz IMU would double the ticks): the next tick of the `dt_us` grid takes them.
//!
//! Frames: the IMU's data are taken as `base_link`'s (REP-145: the IMU mounted along the
//! body, or its driver rotating into it), the DVL's velocity in its own frame (rotated by
//! `dvl_mounting_rpy`). Neither can be in a world frame: a sample whose `frame_id` is one of
//! REP-105's world frames (`odom`, `map`, `earth`, `world`) is refused. Other names are
//! accepted: the node has no TF tree to check them against.
//!
//! [`sources_status`] is the `/diagnostics` status of each axis's mode and source and the
//! sensors' counts; [`mode_log`] logs each change of the modes once.

use std::cell::RefCell;
use std::time::{Duration, Instant};

use async_io::Timer;
use futures::{StreamExt, pin_mut};
use guppy_config::node_params::NodeParams;
use guppy_control::controller::{MAX_SPEED, QUATERNION_NORM_TOLERANCE};
use guppy_control::sources::{
    AxisSource, ImuSample, MAX_DEPTH_M, MAX_HEIGHT_ABOVE_SURFACE_M, SensorInputs,
    depth_from_pressure,
};
use guppy_msgs::diagnostic_msgs::{DiagnosticStatus, KeyValue};
use guppy_msgs::geometry_msgs::TwistWithCovarianceStamped;
use guppy_msgs::sensor_msgs::{FluidPressure, Imu};
use guppy_msgs::std_msgs::Header;
use nalgebra::{Quaternion, Vector3};
use ros2_client::Subscription;

use crate::clock::mono_ns;
use crate::diagnostics::RosCounters;
use crate::error::{NodeError, ros};
use crate::log_limit::{RateLimit, suppressed_note};
use crate::ros_env::{Exact, MAX_FRAME_ID_BYTES, default_qos, latest_qos, ros_name, type_name};
use crate::shared::{LoopOutputs, Stamped};

/// The three sensors, in the order of their counters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensor {
    /// `sensor_msgs/Imu`.
    Imu,
    /// `sensor_msgs/FluidPressure`.
    Pressure,
    /// The DVL's `geometry_msgs/TwistWithCovarianceStamped`.
    Dvl,
}

impl Sensor {
    /// All three, in counter order.
    pub const ALL: [Self; 3] = [Self::Imu, Self::Pressure, Self::Dvl];

    /// Its name in diagnostics keys (`imu`, `pressure`, `dvl`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Imu => "imu",
            Self::Pressure => "pressure",
            Self::Dvl => "dvl",
        }
    }

    /// Its index in [`RosCounters::sensor_received`] and [`LoopOutputs::sensor_age_ns`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Its index in [`RosCounters::rejected`] (after cmd_vel, odometry and state).
    pub fn rejected_index(self) -> usize {
        3 + self.index()
    }
}

/// REP-105's world frames: body-frame data stamped with one of them is wrong.
pub const WORLD_FRAMES: [&str; 4] = ["odom", "map", "earth", "world"];

/// Why a sensor sample was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SampleRefusal {
    /// The frame name is longer than [`MAX_FRAME_ID_BYTES`].
    #[error("frame_id is {bytes} bytes, more than {MAX_FRAME_ID_BYTES}")]
    FrameTooLong {
        /// Its length.
        bytes: usize,
    },
    /// Body-frame data in a world frame.
    #[error("frame_id {frame:?} is a world frame; {what} is measured in the sensor's own frame")]
    WorldFrame {
        /// The frame given.
        frame: String,
        /// What the message carries.
        what: &'static str,
    },
    /// A field used is NaN or infinite.
    #[error("{field} is not finite")]
    NotFinite {
        /// The field.
        field: &'static str,
    },
    /// The covariance's first element is -1: the sensor does not give this quantity.
    #[error("{field}_covariance[0] is -1: the IMU does not give its {field} (REP-145)")]
    NotGiven {
        /// The quantity (`orientation`, `angular_velocity`).
        field: &'static str,
    },
    /// The orientation is not a unit quaternion.
    #[error("orientation has norm {norm}, not within {QUATERNION_NORM_TOLERANCE} of 1")]
    NotUnitQuaternion {
        /// Its norm.
        norm: f64,
    },
    /// A speed beyond [`MAX_SPEED`].
    #[error("{field} has a component of {value} (m/s or rad/s), beyond {MAX_SPEED}")]
    TooFast {
        /// The field.
        field: &'static str,
        /// Its largest component's magnitude.
        value: f64,
    },
    /// A pressure whose depth is above the surface by more than
    /// [`MAX_HEIGHT_ABOVE_SURFACE_M`] or deeper than [`MAX_DEPTH_M`].
    #[error(
        "fluid_pressure {pressure_pa} Pa is a depth of {depth_m:.2} m, outside \
         [-{MAX_HEIGHT_ABOVE_SURFACE_M}, {MAX_DEPTH_M}] m (absolute Pa expected; \
         surface_pressure {surface_pa} Pa)"
    )]
    PressureOutOfRange {
        /// The pressure given (Pa).
        pressure_pa: f64,
        /// The depth it would be (m).
        depth_m: f64,
        /// The surface pressure in force (Pa).
        surface_pa: f64,
    },
}

impl SampleRefusal {
    /// Whether the refusal is for the message's size (counted in `rejected_size` too).
    pub fn is_size(&self) -> bool {
        matches!(self, Self::FrameTooLong { .. })
    }
}

fn check_frame(header: &Header, what: &'static str) -> Result<(), SampleRefusal> {
    let frame = header.frame_id.as_str();
    if frame.len() > MAX_FRAME_ID_BYTES {
        return Err(SampleRefusal::FrameTooLong { bytes: frame.len() });
    }
    if WORLD_FRAMES.contains(&frame.trim_start_matches('/')) {
        return Err(SampleRefusal::WorldFrame {
            frame: frame.to_owned(),
            what,
        });
    }
    Ok(())
}

fn finite(values: &[f64], field: &'static str) -> Result<(), SampleRefusal> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SampleRefusal::NotFinite { field })
    }
}

fn speed(values: &[f64], field: &'static str) -> Result<(), SampleRefusal> {
    finite(values, field)?;
    let value = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if value <= MAX_SPEED {
        Ok(())
    } else {
        Err(SampleRefusal::TooFast { field, value })
    }
}

/// An IMU message as the tick's sample (orientation world ENU <- body, angular velocity body
/// FLU, rad/s), or why it is refused: a world frame, a covariance saying orientation or
/// angular velocity is not given, a non-finite value, a quaternion whose norm is off by more
/// than [`QUATERNION_NORM_TOLERANCE`], an angular velocity beyond [`MAX_SPEED`]. The linear
/// acceleration is not used, so not checked.
pub fn imu_from_msg(msg: &Imu) -> Result<ImuSample, SampleRefusal> {
    check_frame(&msg.header, "an IMU's angular velocity")?;
    if msg.orientation_covariance[0] == -1.0 {
        return Err(SampleRefusal::NotGiven {
            field: "orientation",
        });
    }
    if msg.angular_velocity_covariance[0] == -1.0 {
        return Err(SampleRefusal::NotGiven {
            field: "angular_velocity",
        });
    }
    let q = &msg.orientation;
    let orientation = Quaternion::new(q.w, q.x, q.y, q.z);
    finite(orientation.coords.as_slice(), "orientation")?;
    let w = &msg.angular_velocity;
    let angular_velocity = Vector3::new(w.x, w.y, w.z);
    speed(angular_velocity.as_slice(), "angular_velocity")?;
    let norm = orientation.norm();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(SampleRefusal::NotUnitQuaternion { norm });
    }
    Ok(ImuSample {
        orientation,
        angular_velocity,
    })
}

/// What a pressure is checked with: the depth conversion's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureCheck {
    /// Absolute pressure at the surface (Pa).
    pub surface_pa: f64,
    /// Water density (kg/m^3).
    pub density: f64,
    /// Gravity (m/s^2).
    pub gravity: f64,
}

impl PressureCheck {
    /// From the node's `surface_pressure` and the controller's `water_density` and `gravity`.
    pub fn new(node: &NodeParams, density: f64, gravity: f64) -> Self {
        Self {
            surface_pa: node.surface_pressure_pa,
            density,
            gravity,
        }
    }
}

/// A pressure message's absolute pressure (Pa), or why it is refused: non-finite, or a depth
/// ([`depth_from_pressure`]) outside `[-MAX_HEIGHT_ABOVE_SURFACE_M, MAX_DEPTH_M]` (a gauge
/// pressure, a reading in bar or hPa, a broken sensor). The frame is not checked: a pressure
/// has no direction.
pub fn pressure_from_msg(msg: &FluidPressure, check: &PressureCheck) -> Result<f64, SampleRefusal> {
    if msg.header.frame_id.len() > MAX_FRAME_ID_BYTES {
        return Err(SampleRefusal::FrameTooLong {
            bytes: msg.header.frame_id.len(),
        });
    }
    let pressure_pa = msg.fluid_pressure;
    finite(&[pressure_pa], "fluid_pressure")?;
    match depth_from_pressure(pressure_pa, check.surface_pa, check.density, check.gravity) {
        Some(_) => Ok(pressure_pa),
        None => Err(SampleRefusal::PressureOutOfRange {
            pressure_pa,
            depth_m: (pressure_pa - check.surface_pa) / (check.density * check.gravity),
            surface_pa: check.surface_pa,
        }),
    }
}

/// A DVL message's linear velocity in the DVL's frame (m/s), or why it is refused: a world
/// frame, a non-finite component, a speed beyond [`MAX_SPEED`]. Its angular part is not used
/// (the IMU's rate moves the velocity to the body origin).
pub fn dvl_from_msg(msg: &TwistWithCovarianceStamped) -> Result<Vector3<f64>, SampleRefusal> {
    check_frame(&msg.header, "a DVL's velocity")?;
    let v = &msg.twist.twist.linear;
    let velocity = Vector3::new(v.x, v.y, v.z);
    speed(velocity.as_slice(), "twist.linear")?;
    Ok(velocity)
}

/// The ROS side's end of the sensor cell, with the latest of each sample (every write hands
/// the control thread all three).
pub struct SensorCell {
    latest: SensorInputs,
    input: triple_buffer::Input<SensorInputs>,
}

impl SensorCell {
    /// Around the cell's input end.
    pub fn new(input: triple_buffer::Input<SensorInputs>) -> Self {
        Self {
            latest: SensorInputs::default(),
            input,
        }
    }

    /// Changes the latest samples with `change` and hands them to the control thread.
    pub fn write(&mut self, change: impl FnOnce(&mut SensorInputs)) {
        change(&mut self.latest);
        self.input.write(self.latest);
    }
}

/// The three subscriptions.
pub(crate) struct SensorSubscriptions {
    imu: Subscription<Exact<Imu>>,
    pressure: Subscription<Exact<FluidPressure>>,
    dvl: Subscription<Exact<TwistWithCovarianceStamped>>,
}

fn subscription<M: 'static + guppy_msgs::RosMessage>(
    node: &mut ros2_client::Node,
    topic: &str,
    what: &str,
) -> Result<Subscription<Exact<M>>, NodeError> {
    let topic = node
        .create_topic(&ros_name(topic)?, type_name::<M>(), &default_qos())
        .map_err(ros(what))?;
    node.create_subscription(&topic, Some(latest_qos()))
        .map_err(ros(what))
}

/// Subscribes the three sensors on their topic parameters, with odometry's QoS (best effort,
/// keep last 10: matches reliable and best-effort publishers, SensorDataQoS included).
pub(crate) fn subscribe(
    node: &mut ros2_client::Node,
    params: &NodeParams,
) -> Result<SensorSubscriptions, NodeError> {
    Ok(SensorSubscriptions {
        imu: subscription(node, &params.imu_topic, "IMU subscription")?,
        pressure: subscription(node, &params.pressure_topic, "pressure subscription")?,
        dvl: subscription(node, &params.dvl_topic, "DVL subscription")?,
    })
}

/// Counts one taken or refused sample, logging a refusal's reason at most once a second per
/// sensor (a peer must not turn each message into a log line).
fn count(
    counters: &RefCell<RosCounters>,
    sensor: Sensor,
    result: &Result<(), SampleRefusal>,
    log: &mut RateLimit,
) {
    let mut c = counters.borrow_mut();
    match result {
        Ok(()) => c.sensor_received[sensor.index()] += 1,
        Err(refusal) => {
            c.rejected[sensor.rejected_index()] += 1;
            c.rejected_size += u64::from(refusal.is_size());
            if let Some(left_out) = log.check(Instant::now()) {
                tracing::warn!(
                    "{} sample refused: {refusal}{}",
                    sensor.name(),
                    suppressed_note(left_out)
                );
            }
        }
    }
}

/// One sensor's samples into the cell: each checked by `take` (which writes a good one),
/// counted, a message of the wrong length (`Exact(None)`) refused for its size.
async fn sensor_input<M: 'static + serde::de::DeserializeOwned>(
    sub: &Subscription<Exact<M>>,
    sensor: Sensor,
    counters: &RefCell<RosCounters>,
    mut take: impl FnMut(&M) -> Result<(), SampleRefusal>,
) {
    let stream = sub.async_stream();
    pin_mut!(stream);
    let mut log = RateLimit::per_second();
    while let Some(item) = stream.next().await {
        match item {
            Ok((Exact(Some(msg)), _)) => count(counters, sensor, &take(&msg), &mut log),
            Ok((Exact(None), _)) => {
                let mut c = counters.borrow_mut();
                c.rejected[sensor.rejected_index()] += 1;
                c.rejected_size += 1;
            }
            Err(_) => counters.borrow_mut().read_errors += 1,
        }
    }
}

/// `value` stamped now (the monotonic clock the control thread ticks on).
fn arrived<T>(value: T) -> Stamped<T> {
    Stamped {
        value,
        received_ns: mono_ns(),
    }
}

/// The three sensors' samples into the control thread's sensor cell (stamped on arrival).
pub(crate) async fn inputs(
    subs: &SensorSubscriptions,
    cell: &RefCell<SensorCell>,
    check: &PressureCheck,
    counters: &RefCell<RosCounters>,
) {
    futures::join!(
        sensor_input(&subs.imu, Sensor::Imu, counters, |msg| {
            let sample = imu_from_msg(msg)?;
            cell.borrow_mut().write(|s| s.imu = arrived(sample));
            Ok(())
        }),
        sensor_input(&subs.pressure, Sensor::Pressure, counters, |msg| {
            let pressure = pressure_from_msg(msg, check)?;
            cell.borrow_mut()
                .write(|s| s.pressure_pa = arrived(pressure));
            Ok(())
        }),
        sensor_input(&subs.dvl, Sensor::Dvl, counters, |msg| {
            let velocity = dvl_from_msg(msg)?;
            cell.borrow_mut()
                .write(|s| s.dvl_velocity = arrived(velocity));
            Ok(())
        }),
    );
}

/// The axes' names in `[x, y, z, roll, pitch, yaw]` order, as diagnostics keys use them.
pub const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// `x feed-forward, y feed-forward, z full (pressure), roll full (imu), ...`: one entry per
/// axis, its mode and, where it has one, its source.
pub fn modes_text(axes: &[AxisSource; 6]) -> String {
    let parts: Vec<String> = AXES
        .iter()
        .zip(axes)
        .map(|(name, axis)| match axis.source {
            guppy_control::sources::Source::None => {
                format!("{name} {}", axis.feedback.name())
            }
            source => format!("{name} {} ({})", axis.feedback.name(), source.name()),
        })
        .collect();
    parts.join(", ")
}

fn kv(key: String, value: impl ToString) -> KeyValue {
    KeyValue {
        key,
        value: value.to_string(),
    }
}

/// The sources' `/diagnostics` status: each axis's mode (`mode_<axis>`: full, velocity,
/// feed-forward, off) and source (`source_<axis>`: odometry, imu, pressure, dvl, none) from
/// the last tick, the mode changes since start, and per sensor its samples taken
/// (`<sensor>_received`), refused (`rejected_<sensor>`) and the age of the latest
/// (`<sensor>_age_s`, `never`). WARN while a driving state runs without odometry (degraded to
/// the other sensors), OK otherwise.
pub fn sources_status(node_name: &str, out: &LoopOutputs, ros: &RosCounters) -> DiagnosticStatus {
    let mut values = Vec::with_capacity(2 * AXES.len() + 1 + 3 * Sensor::ALL.len());
    for (name, axis) in AXES.iter().zip(&out.axes) {
        values.push(kv(format!("mode_{name}"), axis.feedback.name()));
        values.push(kv(format!("source_{name}"), axis.source.name()));
    }
    values.push(kv(
        "mode_changes_total".to_owned(),
        out.counters.supervisor.mode_changes,
    ));
    for sensor in Sensor::ALL {
        let name = sensor.name();
        values.push(kv(
            format!("{name}_received"),
            ros.sensor_received[sensor.index()],
        ));
        values.push(kv(
            format!("rejected_{name}"),
            ros.rejected[sensor.rejected_index()],
        ));
        let age = out.sensor_age_ns[sensor.index()].map_or_else(
            || "never".to_owned(),
            |ns| format!("{:.3}", ns as f64 * 1e-9),
        );
        values.push(kv(format!("{name}_age_s"), age));
    }
    let degraded = out.active && out.state.drives() && !out.odom_fresh;
    let (level, message) = if degraded {
        (
            DiagnosticStatus::WARN,
            format!("degraded, no odometry: {}", modes_text(&out.axes)),
        )
    } else {
        (DiagnosticStatus::OK, modes_text(&out.axes))
    };
    DiagnosticStatus {
        level,
        name: format!("{node_name}: sources"),
        message,
        hardware_id: String::new(),
        values,
    }
}

/// How often [`mode_log`] looks at the loop's outputs.
pub const MODE_LOG_POLL: Duration = Duration::from_millis(20);

/// Logs each change of the axes' modes once, when it is first seen (polled every
/// [`MODE_LOG_POLL`]; at most 10 lines a second, so flapping freshness cannot flood the log).
pub(crate) async fn mode_log(outputs: &RefCell<triple_buffer::Output<LoopOutputs>>) {
    let mut logged: Option<[AxisSource; 6]> = None;
    let mut limit = RateLimit::new(Duration::from_millis(100));
    loop {
        Timer::after(MODE_LOG_POLL).await;
        let out = *outputs.borrow_mut().read();
        if out.tick == 0 || logged == Some(out.axes) {
            continue;
        }
        if let Some(left_out) = limit.check(Instant::now()) {
            logged = Some(out.axes);
            let why = if out.odom_fresh {
                "odometry fresh"
            } else {
                "no fresh odometry"
            };
            tracing::info!(
                "axis modes: {} ({why}){}",
                modes_text(&out.axes),
                suppressed_note(left_out)
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_control::VehicleState;
    use guppy_control::sources::{Feedback, Source};
    use guppy_msgs::geometry_msgs;

    fn header(frame: &str) -> Header {
        Header {
            frame_id: frame.to_owned(),
            ..Header::default()
        }
    }

    fn imu(frame: &str) -> Imu {
        // 90 deg about z: (x, y, z, w) = (0, 0, sin 45, cos 45).
        let h = std::f64::consts::FRAC_1_SQRT_2;
        Imu {
            header: header(frame),
            orientation: geometry_msgs::Quaternion {
                x: 0.0,
                y: 0.0,
                z: h,
                w: h,
            },
            angular_velocity: geometry_msgs::Vector3 {
                x: 0.1,
                y: -0.2,
                z: 0.3,
            },
            ..Imu::default()
        }
    }

    #[test]
    fn a_good_imu_sample_is_taken_as_sent() {
        let sample = imu_from_msg(&imu("imu_link")).expect("valid");
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // nalgebra's constructor is (w, x, y, z).
        assert_eq!(sample.orientation, Quaternion::new(h, 0.0, 0.0, h));
        assert_eq!(sample.angular_velocity, Vector3::new(0.1, -0.2, 0.3));
        assert!(imu_from_msg(&imu("base_link")).is_ok());
        assert!(imu_from_msg(&imu("")).is_ok(), "no frame named");
    }

    #[test]
    fn imu_refusals_name_the_reason() {
        let mut no_orientation = imu("imu_link");
        no_orientation.orientation_covariance[0] = -1.0;
        assert_eq!(
            imu_from_msg(&no_orientation),
            Err(SampleRefusal::NotGiven {
                field: "orientation"
            })
        );
        let mut no_rate = imu("imu_link");
        no_rate.angular_velocity_covariance[0] = -1.0;
        assert!(matches!(
            imu_from_msg(&no_rate),
            Err(SampleRefusal::NotGiven {
                field: "angular_velocity"
            })
        ));
        // A covariance of 0 (unknown) is not "not given".
        let mut unknown = imu("imu_link");
        unknown.orientation_covariance = [0.0; 9];
        assert!(imu_from_msg(&unknown).is_ok());
        let mut nan = imu("imu_link");
        nan.orientation.z = f64::NAN;
        assert_eq!(
            imu_from_msg(&nan),
            Err(SampleRefusal::NotFinite {
                field: "orientation"
            })
        );
        let mut inf = imu("imu_link");
        inf.angular_velocity.y = f64::INFINITY;
        assert!(matches!(
            imu_from_msg(&inf),
            Err(SampleRefusal::NotFinite { .. })
        ));
        // (0, 0, 0.8, 0.8) has norm 0.8 sqrt 2 = 1.131: off by 0.13, beyond 0.05.
        let mut long = imu("imu_link");
        long.orientation.z = 0.8;
        long.orientation.w = 0.8;
        match imu_from_msg(&long) {
            Err(SampleRefusal::NotUnitQuaternion { norm }) => {
                assert!((norm - 0.8 * 2f64.sqrt()).abs() < 1e-12, "{norm}")
            }
            other => panic!("{other:?}"),
        }
        // The all-zero quaternion (a driver that fills nothing) has norm 0.
        let mut zero = imu("imu_link");
        zero.orientation = geometry_msgs::Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
        assert!(matches!(
            imu_from_msg(&zero),
            Err(SampleRefusal::NotUnitQuaternion { .. })
        ));
        let mut fast = imu("imu_link");
        fast.angular_velocity.x = -150.0;
        assert_eq!(
            imu_from_msg(&fast),
            Err(SampleRefusal::TooFast {
                field: "angular_velocity",
                value: 150.0
            })
        );
    }

    #[test]
    fn body_data_in_a_world_frame_is_refused() {
        for frame in ["odom", "/map", "world", "earth"] {
            assert!(
                matches!(
                    imu_from_msg(&imu(frame)),
                    Err(SampleRefusal::WorldFrame { .. })
                ),
                "{frame}"
            );
        }
        let long = imu(&"x".repeat(MAX_FRAME_ID_BYTES + 1));
        let refusal = imu_from_msg(&long).expect_err("too long");
        assert!(refusal.is_size());
        assert!(!SampleRefusal::NotFinite { field: "x" }.is_size());
    }

    fn pressure(pa: f64) -> FluidPressure {
        FluidPressure {
            header: header("pressure_link"),
            fluid_pressure: pa,
            variance: 0.0,
        }
    }

    #[test]
    fn pressures_are_checked_as_depths() {
        // Sea water 1025 kg/m^3, g 9.81: 1 m is 10 055.25 Pa over the surface's 101 325.
        let check = PressureCheck {
            surface_pa: 101_325.0,
            density: 1025.0,
            gravity: 9.81,
        };
        assert_eq!(
            pressure_from_msg(&pressure(111_380.25), &check),
            Ok(111_380.25)
        );
        // At the surface, and 1.9 m "above" it (weather, sensor offset): still taken.
        assert!(pressure_from_msg(&pressure(101_325.0), &check).is_ok());
        assert!(pressure_from_msg(&pressure(101_325.0 - 1.9 * 10_055.25), &check).is_ok());
        // A gauge reading of 1 m (10 055 Pa) is 9.08 m above the surface: refused.
        match pressure_from_msg(&pressure(10_055.25), &check) {
            Err(SampleRefusal::PressureOutOfRange { depth_m, .. }) => {
                assert!((depth_m + 9.077).abs() < 1e-3, "{depth_m}")
            }
            other => panic!("{other:?}"),
        }
        // The same in bar (1.1138) or hPa (1113.8): far above the surface.
        assert!(pressure_from_msg(&pressure(1.1138), &check).is_err());
        assert!(pressure_from_msg(&pressure(1113.8), &check).is_err());
        // 13 km: deeper than the ocean.
        assert!(pressure_from_msg(&pressure(101_325.0 + 13_000.0 * 10_055.25), &check).is_err());
        assert_eq!(
            pressure_from_msg(&pressure(f64::NAN), &check),
            Err(SampleRefusal::NotFinite {
                field: "fluid_pressure"
            })
        );
    }

    fn dvl(frame: &str, v: [f64; 3]) -> TwistWithCovarianceStamped {
        let mut msg = TwistWithCovarianceStamped {
            header: header(frame),
            ..TwistWithCovarianceStamped::default()
        };
        msg.twist.twist.linear = geometry_msgs::Vector3 {
            x: v[0],
            y: v[1],
            z: v[2],
        };
        msg
    }

    #[test]
    fn dvl_velocities_are_checked() {
        assert_eq!(
            dvl_from_msg(&dvl("dvl_link", [0.5, -0.1, 0.02])),
            Ok(Vector3::new(0.5, -0.1, 0.02))
        );
        assert!(matches!(
            dvl_from_msg(&dvl("odom", [0.5, 0.0, 0.0])),
            Err(SampleRefusal::WorldFrame { .. })
        ));
        assert!(matches!(
            dvl_from_msg(&dvl("dvl_link", [f64::NAN, 0.0, 0.0])),
            Err(SampleRefusal::NotFinite { .. })
        ));
        assert!(matches!(
            dvl_from_msg(&dvl("dvl_link", [0.0, 0.0, 101.0])),
            Err(SampleRefusal::TooFast { .. })
        ));
    }

    #[test]
    fn the_cell_hands_over_all_three_latest_samples() {
        let (input, mut output) = triple_buffer::triple_buffer(&SensorInputs::default());
        let mut cell = SensorCell::new(input);
        cell.write(|s| s.pressure_pa = Stamped::new(110_000.0, 5));
        cell.write(|s| s.dvl_velocity = Stamped::new(Vector3::x(), 7));
        let read = *output.read();
        assert_eq!(read.pressure_pa, Stamped::new(110_000.0, 5));
        assert_eq!(read.dvl_velocity.received_ns, 7);
        assert_eq!(read.imu.received_ns, 0, "no IMU sample yet");
    }

    #[test]
    fn refusals_are_counted_per_sensor_as_odometrys_are() {
        let counters = RefCell::new(RosCounters::default());
        let mut log = RateLimit::per_second();
        count(&counters, Sensor::Imu, &Ok(()), &mut log);
        count(
            &counters,
            Sensor::Pressure,
            &Err(SampleRefusal::NotFinite { field: "p" }),
            &mut log,
        );
        count(
            &counters,
            Sensor::Dvl,
            &Err(SampleRefusal::FrameTooLong { bytes: 300 }),
            &mut log,
        );
        let c = counters.borrow();
        assert_eq!(c.sensor_received, [1, 0, 0]);
        assert_eq!(c.rejected, [0, 0, 0, 0, 1, 1]);
        assert_eq!(c.rejected_size, 1);
    }

    #[test]
    fn diagnostics_show_each_axis_mode_and_source() {
        let mut out = LoopOutputs::initial(8, VehicleState::Holding, 1_000_000);
        let ff = AxisSource {
            feedback: Feedback::FeedForward,
            source: Source::None,
        };
        let imu = AxisSource {
            feedback: Feedback::Full,
            source: Source::Imu,
        };
        let depth = AxisSource {
            feedback: Feedback::Full,
            source: Source::Pressure,
        };
        out.axes = [ff, ff, depth, imu, imu, imu];
        out.active = true;
        out.sensor_age_ns = [Some(4_000_000), Some(20_000_000), None];
        let mut ros = RosCounters {
            sensor_received: [100, 20, 0],
            ..RosCounters::default()
        };
        ros.rejected[Sensor::Imu.rejected_index()] = 3;
        let status = sources_status("n", &out, &ros);
        let value = |key: &str| {
            status
                .values
                .iter()
                .find(|v| v.key == key)
                .map(|v| v.value.clone())
                .expect(key)
        };
        assert_eq!(status.level, DiagnosticStatus::WARN, "degraded");
        assert_eq!(
            status.message,
            "degraded, no odometry: x feed-forward, y feed-forward, z full (pressure), \
             roll full (imu), pitch full (imu), yaw full (imu)"
        );
        assert_eq!(value("mode_z"), "full");
        assert_eq!(value("source_z"), "pressure");
        assert_eq!(value("mode_x"), "feed-forward");
        assert_eq!(value("source_yaw"), "imu");
        assert_eq!(value("imu_received"), "100");
        assert_eq!(value("rejected_imu"), "3");
        assert_eq!(value("imu_age_s"), "0.004");
        assert_eq!(value("dvl_age_s"), "never");
        out.odom_fresh = true;
        out.axes = [AxisSource {
            feedback: Feedback::Full,
            source: Source::Odometry,
        }; 6];
        let status = sources_status("n", &out, &ros);
        assert_eq!(status.level, DiagnosticStatus::OK);
        assert!(status.message.starts_with("x full (odometry), y full"));
    }
}
