//! `guppy analyze`'s analysis and report on hostile recordings (issue 24): positions,
//! commands, wrenches and thrusts of +-1e308, infinity and NaN never panic (the plot's ticks
//! overflowed on +-1e308), and a recording of 10 000 steps makes a report of bounded size (it
//! made 500 MB).

use std::path::PathBuf;

use guppy_bag::{Recording, Stamped, TopicData};
use guppy_lab::analyze::{AnalyzeSettings, MAX_LISTED_SEGMENTS, analyze};
use guppy_msgs::builtin_interfaces::Time;
use guppy_msgs::geometry_msgs::{Pose, PoseStamped, Twist, Wrench, WrenchStamped};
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

fn header(t: f64) -> Header {
    Header {
        stamp: Time::from_nanos(ns(t) as i64),
        frame_id: "odom".to_owned(),
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "guppy-hostile-report-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A recording whose odometry, commands, hold targets, wrenches and thrusts take `value`
/// (and 0 in between, so that steps and holds are found), 20 s at 50 Hz.
fn recording_with(value: f64) -> Recording {
    let (mut odom, mut cmd, mut targets, mut wrenches) = (vec![], vec![], vec![], vec![]);
    let mut motors = [Vec::new(), Vec::new()];
    for k in 1..1000 {
        let t = k as f64 * 0.02;
        let big = k % 7 == 0;
        let v = if big { value } else { 0.0 };
        let mut twist = Vector6::repeat(0.0);
        twist[0] = v;
        odom.push(Stamped {
            log_time_ns: ns(t),
            message: Odometry::from_state(
                Time::from_nanos(ns(t) as i64),
                &Vector3::new(v, -v, v),
                &UnitQuaternion::identity(),
                &twist,
            ),
        });
        let mut c = Vector6::zeros();
        c[0] = if t > 10.0 { value } else { 0.0 };
        cmd.push(Stamped {
            log_time_ns: ns(t),
            message: Twist::from(&c),
        });
        let mut pose = Pose::default();
        pose.position.x = v;
        targets.push(Stamped {
            log_time_ns: ns(t),
            message: PoseStamped {
                header: header(t),
                pose,
            },
        });
        let mut wrench = Wrench::default();
        wrench.force.x = v;
        wrench.torque.z = -v;
        wrenches.push(Stamped {
            log_time_ns: ns(t),
            message: WrenchStamped {
                header: header(t),
                wrench,
            },
        });
        for m in &mut motors {
            m.push(Stamped {
                log_time_ns: ns(t),
                message: Float32 { data: v as f32 },
            });
        }
    }
    let mut recording = Recording::default();
    let topics = &mut recording.topics;
    topics.insert(ODOM.to_owned(), TopicData::Odometry(odom));
    topics.insert("/cmd_vel".to_owned(), TopicData::Twist(cmd));
    topics.insert(
        "/control_chassis/hold_target".to_owned(),
        TopicData::PoseStamped(targets),
    );
    for name in ["wrench_desired", "wrench_achieved"] {
        topics.insert(
            format!("/control_chassis/{name}"),
            TopicData::WrenchStamped(wrenches.clone()),
        );
    }
    for (m, forces) in motors.into_iter().enumerate() {
        topics.insert(
            format!("/sim/motor_forces/m_{m}"),
            TopicData::Float32(forces),
        );
    }
    recording
}

/// Issue 24 item 4: `guppy analyze --report` exited 101 on +-1e308.
#[test]
fn extreme_and_non_finite_values_analyse_and_report_without_panic() {
    for value in [
        1e308,
        -1e308,
        f64::MAX,
        f64::MIN,
        1e-308,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ] {
        let recording = recording_with(value);
        let analysis = match analyze(&recording, ODOM, &settings()) {
            Ok(analysis) => analysis,
            // Every odometry dropped as non-finite is an error, not a panic.
            Err(error) => {
                assert!(!value.is_finite(), "{value}: {error}");
                continue;
            }
        };
        let sections = analysis.sections();
        let mut table = Vec::new();
        analysis.print_table(&mut table, &sections).expect("table");
        let json = serde_json::to_string(&analysis.json(&sections)).expect("json");
        assert!(json.starts_with('{'), "{value}");
        let dir = scratch(&format!("extreme-{}", value.to_bits()));
        analysis
            .write_report(&dir, &sections, "extreme.mcap")
            .expect("report");
        let html = std::fs::read_to_string(dir.join("index.html")).expect("html");
        assert!(
            html.ends_with("</html>\n") || html.ends_with("</html>"),
            "{value}"
        );
        assert!(!html.contains("NaN,") && !html.contains("inf,"), "{value}");
        assert!(html.len() < 5_000_000, "{value}: {} bytes", html.len());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// 10 000 steps of 5 s each (a recording of 14 h at 2 Hz odometry).
fn many_steps() -> Recording {
    let (mut odom, mut cmd) = (vec![], vec![]);
    let steps = 10_000;
    for k in 0..steps * 10 {
        let t = k as f64 * 0.5;
        let mut twist = Vector6::zeros();
        let moving = k % 10 < 9 && k % 10 > 0;
        twist[0] = if moving { 0.2 } else { 0.0 };
        odom.push(Stamped {
            log_time_ns: ns(t),
            message: Odometry::from_state(
                Time::from_nanos(ns(t) as i64),
                &Vector3::zeros(),
                &UnitQuaternion::identity(),
                &twist,
            ),
        });
        let mut c = Vector6::zeros();
        c[0] = if k % 10 < 9 { 0.2 } else { 0.0 };
        cmd.push(Stamped {
            log_time_ns: ns(t),
            message: Twist::from(&c),
        });
    }
    let mut recording = Recording::default();
    recording
        .topics
        .insert(ODOM.to_owned(), TopicData::Odometry(odom));
    recording
        .topics
        .insert("/cmd_vel".to_owned(), TopicData::Twist(cmd));
    recording
}

/// Issue 24 item 9: 10 000 steps made a 500 MB page; sections are listed up to a cap.
#[test]
fn ten_thousand_steps_make_a_report_of_bounded_size() {
    let analysis = analyze(&many_steps(), ODOM, &settings()).expect("analyses");
    assert_eq!(analysis.steps.len(), 10_000);
    let sections = analysis.sections();
    assert_eq!(sections.len(), 1 + MAX_LISTED_SEGMENTS);
    assert_eq!(analysis.not_listed(), (0, 10_000 - MAX_LISTED_SEGMENTS));
    let mut table = Vec::new();
    analysis.print_table(&mut table, &sections).expect("table");
    let table = String::from_utf8(table).expect("utf-8");
    assert!(
        table.contains("not listed: 0 more hold segments and 9950 more steps"),
        "{table}"
    );
    let json = analysis.json(&sections);
    assert_eq!(json["not_listed"]["steps"], 9950);
    let dir = scratch("steps");
    analysis
        .write_report(&dir, &sections, "steps.mcap")
        .expect("report");
    let mut total = 0;
    for entry in std::fs::read_dir(&dir).expect("dir") {
        total += entry.expect("entry").metadata().expect("metadata").len();
    }
    let html = std::fs::read_to_string(dir.join("index.html")).expect("html");
    assert!(html.contains("10000 (the first 50 listed)"));
    // The whole recording's CSV (100 000 samples) is most of it; the page a few MB.
    assert!(html.len() < 10_000_000, "{} bytes", html.len());
    assert!(total < 40_000_000, "{total} bytes");
    let _ = std::fs::remove_dir_all(&dir);
}
