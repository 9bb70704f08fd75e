//! The MCAP recording (`guppy sim --record FILE.mcap`): the scenario runs as a ROS 2 recording that Foxglove and
//! `ros2 bag` open.
//!
//! The file is MCAP (profile `ros2`): zstd-compressed chunks with message indexes, and a
//! summary section (schemas, channels, statistics, chunk and metadata indexes). Every schema is
//! encoding `ros2msg`: the `.msg` text of the type with its dependencies appended the way
//! rosbag2 does (a line of 80 `=`, then `MSG: pkg/Type`, then that type's text). Every channel
//! is `cdr`: ROS 2 CDR, little endian, after the 4-byte encapsulation header `00 01 00 00`,
//! written by the CDR encoder ros2-client uses, from the `guppy-msgs` types the node publishes.
//!
//! Topics (the node's names, types and frames):
//! - `/odometry/filtered` (`nav_msgs/msg/Odometry`, `odom` / `base_link`), at the sensor's own
//!   rate (50 Hz on both built-in vehicles; not resampled to the trace): every noisy, late
//!   sample the controller received, once, logged when it became readable
//!   (`Odometry::available_ns`) and stamped with its measurement time; samples an outage held
//!   back are not in it;
//! - at the trace rate (50 Hz, [`guppy_sim::scenario::TRACE_HZ`]), logged and stamped at the
//!   sample's time:
//!   - `/cmd_vel` (`geometry_msgs/msg/Twist`): the commanded body twist;
//!   - `/sim/motor_forces/m_0` .. `m_{N-1}` (`std_msgs/msg/Float32`): the allocated thrust (N);
//!   - `/control_chassis/wrench_desired` and `/control_chassis/wrench_achieved`
//!     (`geometry_msgs/msg/WrenchStamped`, `base_link`): the controller's wrench and that of
//!     the allocated thrusts;
//!   - `/control_chassis/hold_target` (`geometry_msgs/msg/PoseStamped`, `odom`): the hold
//!     target, only in the samples where one is in force (the controller drives and an axis
//!     holds), as the node publishes it (the node at `sim_publish_hz`);
//!   - `/state` (`guppy_msgs/msg/State`): the vehicle state in force, as the state manager
//!     publishes it: at each run's first sample and at the first sample after every change.
//!
//! Time: log time, publish time and header stamps are simulated time in ns. The runs (each
//! scenario, and each run of a scenario with several) follow one another on one timeline in
//! report order: a run starts at the first whole second at least 1 s after the previous one's
//! last message. A metadata record `guppy_sim_run` per run gives its scenario, run label,
//! vehicle, seed, verdict and `start_ns` / `end_ns`; one `guppy_sim_scenario` per scenario holds
//! its metrics and thresholds.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use guppy_bag::write::{RecordError, cdr, message_definition};
use guppy_msgs::RosMessage;
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::geometry_msgs::{Pose, PoseStamped, Twist, WrenchStamped};
use guppy_msgs::guppy_msgs::State;
use guppy_msgs::nav_msgs::Odometry;
use guppy_msgs::std_msgs::{Float32, Header};
use guppy_msgs::topics;
use guppy_sim::scenario::{ScenarioResult, Trace};
use mcap::records::{MessageHeader, Metadata};
use nalgebra::Vector6;
use serde::Serialize;

/// Gap between consecutive runs on the recording's timeline (ns), before rounding up to a whole
/// second.
const RUN_GAP_NS: u64 = 1_000_000_000;

/// What a recording holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordingSummary {
    /// Messages written.
    pub messages: u64,
    /// Topics.
    pub topics: usize,
    /// Runs on the timeline.
    pub runs: usize,
}

struct Channel {
    id: u16,
    sequence: u32,
}

struct Recorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    messages: u64,
    topics: usize,
}

impl<W: Write + Seek> Recorder<W> {
    fn channel<T: RosMessage>(&mut self, topic: &str) -> Result<Channel, RecordError> {
        let root = format!("{}/{}", T::PACKAGE, T::NAME);
        let schema = self.writer.add_schema(
            &T::ros_type_name(),
            "ros2msg",
            message_definition(&root)?.as_bytes(),
        )?;
        let id = self
            .writer
            .add_channel(schema, topic, "cdr", &BTreeMap::new())?;
        self.topics += 1;
        Ok(Channel { id, sequence: 0 })
    }

    fn write<T: Serialize>(
        &mut self,
        channel: &mut Channel,
        log_time_ns: u64,
        message: &T,
    ) -> Result<(), RecordError> {
        let header = MessageHeader {
            channel_id: channel.id,
            sequence: channel.sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.writer
            .write_to_known_channel(&header, &cdr(message)?)?;
        channel.sequence = channel.sequence.wrapping_add(1);
        self.messages += 1;
        Ok(())
    }
}

/// The channels of the recording.
struct Channels {
    odometry: Channel,
    cmd_vel: Channel,
    motors: Vec<Channel>,
    desired: Channel,
    achieved: Channel,
    hold_target: Channel,
    state: Channel,
}

/// A sample time (s, never negative) on the recording's timeline (ns).
fn seconds_to_ns(t: f64) -> u64 {
    guppy_control::supervisor::seconds_to_ns(t).unwrap_or(0)
}

fn stamp(ns: u64) -> Time {
    Time::from_nanos(i64::try_from(ns).unwrap_or(i64::MAX))
}

fn hold_target(target: &guppy_control::station_keeping::Pose, ns: u64) -> PoseStamped {
    PoseStamped {
        header: Header {
            stamp: stamp(ns),
            frame_id: "odom".to_owned(),
        },
        pose: Pose {
            position: (&target.position).into(),
            orientation: (&target.orientation).into(),
        },
    }
}

fn wrench(v: &Vector6<f64>, ns: u64) -> WrenchStamped {
    WrenchStamped {
        header: Header {
            stamp: stamp(ns),
            frame_id: "base_link".to_owned(),
        },
        wrench: v.into(),
    }
}

/// Writes one run, its samples offset by `offset_ns`; returns the time of its last message.
fn record_trace<W: Write + Seek>(
    recorder: &mut Recorder<W>,
    channels: &mut Channels,
    trace: &Trace,
    offset_ns: u64,
) -> Result<u64, RecordError> {
    let mut odometry = trace.odometry.iter().peekable();
    let mut end_ns = offset_ns;
    let mut state = None;
    for sample in &trace.samples {
        let t_ns = offset_ns + seconds_to_ns(sample.t);
        // The odometry first: what became readable at or before this sample's time.
        while let Some(o) = odometry.next_if(|o| offset_ns + o.available_ns <= t_ns) {
            write_odometry(recorder, channels, o, offset_ns)?;
        }
        if state != Some(sample.state) {
            let message = State {
                state: sample.state.as_u8(),
            };
            recorder.write(&mut channels.state, t_ns, &message)?;
            state = Some(sample.state);
        }
        write_sample(recorder, channels, sample, t_ns)?;
        end_ns = t_ns;
    }
    for o in odometry {
        end_ns = end_ns.max(write_odometry(recorder, channels, o, offset_ns)?);
    }
    Ok(end_ns)
}

/// One odometry sample, logged when it became readable; returns that time.
fn write_odometry<W: Write + Seek>(
    recorder: &mut Recorder<W>,
    channels: &mut Channels,
    odometry: &guppy_sim::Odometry,
    offset_ns: u64,
) -> Result<u64, RecordError> {
    let message = Odometry::from_state(
        stamp(offset_ns + odometry.stamp_ns),
        &odometry.position_world_m,
        &odometry.orientation,
        &odometry.twist_body,
    );
    let log_ns = offset_ns + odometry.available_ns;
    recorder.write(&mut channels.odometry, log_ns, &message)?;
    Ok(log_ns)
}

/// One trace sample's messages at `t_ns`: command, motor forces, wrenches, hold target.
fn write_sample<W: Write + Seek>(
    recorder: &mut Recorder<W>,
    channels: &mut Channels,
    sample: &guppy_sim::scenario::Sample,
    t_ns: u64,
) -> Result<(), RecordError> {
    recorder.write(&mut channels.cmd_vel, t_ns, &Twist::from(&sample.command))?;
    for (motor, thrust) in sample.thrust.iter().enumerate() {
        while channels.motors.len() <= motor {
            let topic = format!("{}{}", topics::MOTOR_FORCE_PREFIX, channels.motors.len());
            let channel = recorder.channel::<Float32>(&topic)?;
            channels.motors.push(channel);
        }
        let message = Float32 {
            data: *thrust as f32,
        };
        recorder.write(&mut channels.motors[motor], t_ns, &message)?;
    }
    recorder.write(
        &mut channels.desired,
        t_ns,
        &wrench(&sample.desired_wrench, t_ns),
    )?;
    recorder.write(
        &mut channels.achieved,
        t_ns,
        &wrench(&sample.achieved_wrench, t_ns),
    )?;
    if let Some(target) = &sample.hold_target {
        recorder.write(&mut channels.hold_target, t_ns, &hold_target(target, t_ns))?;
    }
    Ok(())
}

/// Records every run of `results` (from a simulation with `seed`) into `path`.
pub fn write_recording(
    path: &Path,
    results: &[ScenarioResult],
    seed: u64,
) -> Result<RecordingSummary, RecordError> {
    let io_error = |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(io_error)?;
    let options = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(Some(mcap::Compression::Zstd))
        // One thread: the same input gives the same bytes on any machine.
        .compression_threads(0);
    let writer = options.create(BufWriter::new(file))?;
    let mut recorder = Recorder {
        writer,
        messages: 0,
        topics: 0,
    };
    let runs = record_runs(&mut recorder, results, seed)?;
    // Metadata records end the current chunk, so they come after the messages.
    for run in &runs {
        recorder.writer.write_metadata(&Metadata {
            name: "guppy_sim_run".to_owned(),
            metadata: run.clone(),
        })?;
    }
    for result in results {
        recorder.writer.write_metadata(&Metadata {
            name: "guppy_sim_scenario".to_owned(),
            metadata: scenario_metadata(result, seed),
        })?;
    }
    recorder.writer.finish()?;
    let summary = RecordingSummary {
        messages: recorder.messages,
        topics: recorder.topics,
        runs: runs.len(),
    };
    recorder
        .writer
        .into_inner()
        .into_inner()
        .map_err(|e| e.into_error())
        .and_then(|file| file.sync_all())
        .map_err(io_error)?;
    Ok(summary)
}

/// Records every run of every scenario one after the other on one clock, each starting on a
/// whole second at least `RUN_GAP_NS` after the last; returns each run's metadata.
fn record_runs<W: Write + Seek>(
    recorder: &mut Recorder<W>,
    results: &[ScenarioResult],
    seed: u64,
) -> Result<Vec<BTreeMap<String, String>>, RecordError> {
    let node = topics::DEFAULT_NODE_NAME;
    let mut channels = Channels {
        odometry: recorder.channel::<Odometry>(topics::DEFAULT_ODOM_TOPIC)?,
        cmd_vel: recorder.channel::<Twist>(topics::CMD_VEL_TOPIC)?,
        motors: Vec::new(),
        desired: recorder
            .channel::<WrenchStamped>(&format!("/{node}/{}", topics::WRENCH_DESIRED_TOPIC))?,
        achieved: recorder
            .channel::<WrenchStamped>(&format!("/{node}/{}", topics::WRENCH_ACHIEVED_TOPIC))?,
        hold_target: recorder
            .channel::<PoseStamped>(&format!("/{node}/{}", topics::HOLD_TARGET_TOPIC))?,
        state: recorder.channel::<State>(topics::STATE_TOPIC)?,
    };
    let mut runs = Vec::new();
    let mut offset_ns = 0;
    for result in results {
        for trace in &result.traces {
            let end_ns = record_trace(recorder, &mut channels, trace, offset_ns)?;
            runs.push(BTreeMap::from([
                ("scenario".to_owned(), result.kind.name().to_owned()),
                ("run".to_owned(), trace.label.clone()),
                ("vehicle".to_owned(), result.vehicle.clone()),
                ("seed".to_owned(), seed.to_string()),
                ("pass".to_owned(), result.pass().to_string()),
                ("start_ns".to_owned(), offset_ns.to_string()),
                ("end_ns".to_owned(), end_ns.to_string()),
            ]));
            offset_ns = (end_ns + RUN_GAP_NS).div_ceil(1_000_000_000) * 1_000_000_000;
        }
    }
    Ok(runs)
}

/// One scenario's metadata record: what it is, its verdict, its metrics and thresholds.
fn scenario_metadata(result: &ScenarioResult, seed: u64) -> BTreeMap<String, String> {
    let mut metadata = BTreeMap::from([
        ("scenario".to_owned(), result.kind.name().to_owned()),
        (
            "description".to_owned(),
            result.kind.description().to_owned(),
        ),
        ("vehicle".to_owned(), result.vehicle.clone()),
        ("seed".to_owned(), seed.to_string()),
        ("pass".to_owned(), result.pass().to_string()),
    ]);
    for metric in &result.metrics {
        metadata.insert(format!("metric.{}", metric.name), metric.value.to_string());
        if let Some(threshold) = metric.threshold {
            metadata.insert(format!("threshold.{}", metric.name), threshold.to_string());
        }
    }
    metadata
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometry_definition_has_every_dependency_once() {
        let text = message_definition("nav_msgs/Odometry").expect("known");
        assert!(text.starts_with("std_msgs/Header header\n"));
        for dependency in [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ] {
            let marker = format!(
                "\n================================================================================\nMSG: {dependency}\n"
            );
            assert_eq!(text.matches(&marker).count(), 1, "{dependency} in\n{text}");
        }
        assert_eq!(text.matches("MSG: ").count(), 9);
        assert_eq!(
            message_definition("std_msgs/Float32").expect("known"),
            "float32 data"
        );
    }

    #[test]
    fn cdr_has_the_header_and_ros_alignment() {
        let bytes = cdr(&Float32 { data: 1.5 }).expect("encodes");
        assert_eq!(bytes, [0, 1, 0, 0, 0, 0, 0xc0, 0x3f]);
        // Header: sec, nanosec, "odom" (length 5 with the NUL); the f64 force.x then starts at
        // offset 24 of the body: 4 + 4 + 4 + 5 = 17, padded to 24.
        let message = wrench(&Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0), 1_500_000_000);
        let mut message = message;
        message.header.frame_id = "odom".to_owned();
        let bytes = cdr(&message).expect("encodes");
        let body = &bytes[4..];
        assert_eq!(&body[0..4], &1i32.to_le_bytes());
        assert_eq!(&body[4..8], &500_000_000u32.to_le_bytes());
        assert_eq!(&body[8..12], &5u32.to_le_bytes());
        assert_eq!(&body[12..17], b"odom\0");
        assert_eq!(&body[17..24], &[0; 7]);
        assert_eq!(&body[24..32], &1.0f64.to_le_bytes());
        assert_eq!(body.len(), 24 + 6 * 8);
    }
}
