//! guppy_lab::analyze on recordings built here: a hold with a known error, a step with a
//! known response, saturation, gaps, and unusable messages counted, never NaN metrics.

use guppy_bag::{Recording, Stamped, TopicData};
use guppy_lab::analyze::{AnalyzeError, AnalyzeSettings, analyze};
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::geometry_msgs::{Pose, PoseStamped, Twist};
use guppy_msgs::nav_msgs::Odometry;
use guppy_msgs::std_msgs::{Float32, Header};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

const ODOM: &str = "/odometry/filtered";

fn settings() -> AnalyzeSettings {
    AnalyzeSettings {
        deadband: Vector6::repeat(0.1),
        lower: vec![-10.0; 2],
        upper: vec![10.0; 2],
        source: "test".to_owned(),
        fault_params: None,
    }
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

fn odometry(t: f64, position: Vector3<f64>, twist: Vector6<f64>) -> Stamped<Odometry> {
    Stamped {
        log_time_ns: ns(t) + 20_000_000,
        message: Odometry::from_state(
            Time::from_nanos(ns(t) as i64),
            &position,
            &UnitQuaternion::identity(),
            &twist,
        ),
    }
}

/// 0-20 s hold at the origin with x = 0.01 sin(t); 20-30 s a surge step of 0.2 m/s with a
/// first-order response (time constant 0.5 s); 30-40 s nothing; odometry stops for 2 s at 35 s.
fn recording() -> Recording {
    let mut odom = Vec::new();
    let mut cmd = Vec::new();
    let mut targets = Vec::new();
    let mut motors = [Vec::new(), Vec::new()];
    for k in 1..2000 {
        let t = k as f64 * 0.02;
        if (35.0..37.0).contains(&t) {
            continue;
        }
        let (position, mut twist, command) = if t < 20.0 {
            (
                Vector3::new(0.01 * t.sin(), 0.0, 0.0),
                Vector6::zeros(),
                0.0,
            )
        } else if t < 30.0 {
            (Vector3::zeros(), Vector6::zeros(), 0.2)
        } else {
            (Vector3::zeros(), Vector6::zeros(), 0.0)
        };
        if (20.0..30.0).contains(&t) {
            twist[0] = 0.2 * (1.0 - (-(t - 20.0) / 0.5).exp());
        }
        odom.push(odometry(t, position, twist));
        let mut c = Vector6::zeros();
        c[0] = command;
        cmd.push(Stamped {
            log_time_ns: ns(t),
            message: Twist::from(&c),
        });
        if t < 20.0 {
            targets.push(Stamped {
                log_time_ns: ns(t),
                message: PoseStamped {
                    header: Header {
                        stamp: Time::from_nanos(ns(t) as i64),
                        frame_id: "odom".to_owned(),
                    },
                    pose: Pose::default(),
                },
            });
        }
        // Motor 1 at its upper bound from 25 s on.
        let forces = [1.0, if t >= 25.0 { 10.0 } else { 1.0 }];
        for (m, f) in motors.iter_mut().zip(forces) {
            m.push(Stamped {
                log_time_ns: ns(t),
                message: Float32 { data: f },
            });
        }
    }
    // One odometry message with NaN: counted, not used.
    odom.push(odometry(10.01, Vector3::repeat(f64::NAN), Vector6::zeros()));
    let mut recording = Recording::default();
    recording
        .topics
        .insert(ODOM.to_owned(), TopicData::Odometry(odom));
    recording
        .topics
        .insert("/cmd_vel".to_owned(), TopicData::Twist(cmd));
    recording.topics.insert(
        "/control_chassis/hold_target".to_owned(),
        TopicData::PoseStamped(targets),
    );
    for (m, forces) in motors.into_iter().enumerate() {
        recording.topics.insert(
            format!("/sim/motor_forces/m_{m}"),
            TopicData::Float32(forces),
        );
    }
    recording
}

#[test]
fn hold_step_saturation_and_gaps_are_found() {
    let analysis = analyze(&recording(), ODOM, &settings()).expect("analyses");
    assert_eq!(analysis.holds.len(), 1);
    let hold = &analysis.holds[0];
    // Measured from 5 s after the start (0.02 s) to 19.98 s: the RMS of 0.01 sin(t) there.
    let values: Vec<f64> = (1..1000)
        .map(|k| k as f64 * 0.02)
        .filter(|t| *t >= 5.02 - 1e-9)
        .map(|t| 0.01 * t.sin().abs())
        .collect();
    let rms = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
    let max = values.iter().copied().fold(0.0, f64::max);
    assert!(
        (hold.errors.0 - rms).abs() < 1e-9,
        "{:?} vs {rms}",
        hold.errors
    );
    assert!((hold.errors.1 - max).abs() < 1e-9);
    assert!(hold.errors.2.abs() < 1e-6);
    assert_eq!(analysis.steps.len(), 1);
    let step = &analysis.steps[0];
    assert_eq!((step.axis, step.value), (0, 0.2));
    // First order: 10 % to 90 % in tau ln 9 = 1.10 s, sampled at 50 Hz.
    let (rise, overshoot, steady) = step.metrics;
    assert!((rise - 0.5 * 9f64.ln()).abs() < 0.03, "{rise}");
    assert_eq!(overshoot, 0.0);
    assert!(steady < 0.1, "{steady}");
    let saturation = analysis.saturation.expect("motor forces");
    assert_eq!(saturation.rows, 1999 - 100);
    assert!(saturation.saturated > 0 && saturation.saturated < saturation.rows);
    assert_eq!(analysis.gaps.len(), 1);
    assert!((analysis.gaps[0].length_s - 2.02).abs() < 1e-6);
    assert!(
        analysis
            .unused
            .iter()
            .any(|l| l.starts_with(ODOM) && l.contains("1 messages")),
        "{:?}",
        analysis.unused
    );
    let sections = analysis.sections();
    assert_eq!(sections.len(), 3);
    for section in &sections {
        for metric in &section.metrics {
            assert!(!metric.value.is_nan(), "{}: {}", section.name, metric.name);
        }
    }
    let json = analysis.json(&sections);
    assert_eq!(json["sections"][1]["name"], "hold-1");
}

#[test]
fn a_recording_without_odometry_is_an_error() {
    let mut without = recording();
    without.topics.remove(ODOM);
    let error = analyze(&without, ODOM, &settings()).expect_err("no odometry");
    assert!(matches!(error, AnalyzeError::NoOdometry { .. }), "{error}");
    let mut few = settings();
    few.lower.truncate(1);
    few.upper.truncate(1);
    let error = analyze(&recording(), ODOM, &few).expect_err("motor count");
    assert!(error.to_string().contains("m_1"), "{error}");
}

/// `recording()` with a `/state` topic (codes 1, 1, 6 and 9) from an MCAP file,
/// read back by the bag reader.
fn with_states() -> Recording {
    let mut buffer = std::io::Cursor::new(Vec::new());
    {
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .compression_threads(0);
        let mut writer = options.create(&mut buffer).expect("writer");
        let schema = writer
            .add_schema("guppy_msgs/msg/State", "ros2msg", b"uint8 state")
            .expect("schema");
        let channel = writer
            .add_channel(schema, "/state", "cdr", &std::collections::BTreeMap::new())
            .expect("channel");
        for (i, code) in [1u8, 1, 6, 9].into_iter().enumerate() {
            let t = 1_000_000_000 * (i as u64 + 1);
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i as u32,
                log_time: t,
                publish_time: t,
            };
            let payload =
                guppy_bag::write::cdr(&guppy_msgs::guppy_msgs::State { state: code }).expect("cdr");
            writer
                .write_to_known_channel(&header, &payload)
                .expect("message");
        }
        writer.finish().expect("finish");
    }
    let states = guppy_bag::parse_recording(buffer.get_ref(), "states").expect("reads");
    let mut recording = recording();
    recording.topics.extend(states.topics);
    recording
}

#[test]
fn state_changes_are_listed() {
    let analysis = analyze(&with_states(), ODOM, &settings()).expect("analyses");
    let names: Vec<&str> = analysis.states.iter().map(|s| s.state.as_str()).collect();
    let name = |code| {
        guppy_control::VehicleState::from_u8(code)
            .expect("a state")
            .name()
    };
    assert_eq!(names, [name(1), name(6), "unknown (9)"]);
    assert!(
        (analysis.states[1].t - 2.98).abs() < 1e-9,
        "{:?}",
        analysis.states
    );
}
