//! `guppy sim --report DIR --record FILE.mcap`: the report files, the self-contained HTML page
//! with its table and one SVG per plot, metrics.json equal to `--json`, and the MCAP recording
//! read back with the mcap crate's reader and the CDR decoder (the independent reader check is
//! tests/record/check_mcap.py).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use byteorder::LittleEndian;
use guppy_msgs::geometry_msgs::{PoseStamped, Twist, WrenchStamped};
use guppy_msgs::guppy_msgs::State;
use guppy_msgs::nav_msgs::Odometry;
use guppy_msgs::std_msgs::Float32;

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("guppy-sim-report-{name}-{}", std::process::id()))
}

fn guppy(args: &[&str], report: &Path, record: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_guppy"))
        .arg("sim")
        .args(args)
        .arg("--report")
        .arg(report)
        .arg("--record")
        .arg(record)
        .output()
        .expect("guppy sim runs")
}

/// The hold scenario with seed 7: its stdout, report directory and recording.
fn hold(name: &str, json: bool) -> (Output, PathBuf, PathBuf) {
    let report = temp(name);
    let record = temp(&format!("{name}.mcap"));
    let mut args = vec!["--scenario", "hold", "--seed", "7"];
    if json {
        args.push("--json");
    }
    let out = guppy(&args, &report, &record);
    assert!(
        out.status.success(),
        "guppy sim failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (out, report, record)
}

fn cleanup(report: &Path, record: &Path) {
    std::fs::remove_dir_all(report).ok();
    std::fs::remove_file(record).ok();
}

#[test]
fn report_files_html_and_json() {
    let (out, report, record) = hold("files", true);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    let written: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(report.join("metrics.json")).expect("metrics.json"),
    )
    .expect("metrics.json is JSON");
    assert_eq!(json, written, "metrics.json holds what --json prints");
    assert!(report.join("hold-hold.csv").is_file(), "the trace's CSV");
    assert!(record.is_file(), "the recording");

    let html = std::fs::read_to_string(report.join("index.html")).expect("index.html");
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.trim_end().ends_with("</html>"));
    // Vehicle, seed, verdict at the top.
    assert!(html.contains("<dt>vehicle</dt><dd>guppy</dd>"), "vehicle");
    assert!(html.contains("<dt>seed</dt><dd>7</dd>"), "seed");
    assert!(html.contains("class=\"verdict pass\">PASS<"), "verdict");
    assert_table_holds(&html, &json);
    assert_plots(&html);
    assert_self_contained(&html);
    cleanup(&report, &record);
}

/// The page's table: its header and a row per metric, with the JSON's metrics.
fn assert_table_holds(html: &str, json: &serde_json::Value) {
    assert!(
        html.contains(
            "<th>scenario</th><th>metric</th><th>value</th><th>threshold</th><th>pass</th>"
        )
    );
    let metrics = json["scenarios"][0]["metrics"]
        .as_object()
        .expect("metrics");
    for (name, value) in metrics {
        let cell = format!(
            "<td>{name}</td><td class=\"num\">{:.4}</td>",
            value.as_f64().expect("number")
        );
        assert!(html.contains(&cell), "table row {cell}");
    }
}

/// One SVG per plot (6 pose, 6 velocity, 8 thrust, 1 saturation, 6 wrench), each with axes.
fn assert_plots(html: &str) {
    assert_eq!(html.matches("<svg ").count(), 27);
    assert_eq!(html.matches("</svg>").count(), 27);
    for title in [
        "<title>position x</title>",
        "<title>yaw</title>",
        "<title>surge u</title>",
        "<title>yaw rate r</title>",
        "<title>force Fx</title>",
        "<title>torque Tz</title>",
        "<title>allocation saturated in 0 of 3250 samples (0.0 %)</title>",
    ] {
        assert!(html.contains(title), "{title}");
    }
    for motor in 0..8 {
        assert!(
            html.contains(&format!("<title>m{motor}: bounds ")),
            "m{motor}"
        );
    }
    // Every plot has axes: a frame, a time label and tick labels, and its lines.
    assert_eq!(html.matches("class=\"frame\"").count(), 27);
    assert_eq!(html.matches(">t (s)</text>").count(), 27);
    assert!(html.matches("<polyline class=\"s0\"").count() >= 26);
}

/// Self-contained: no script, nothing fetched, only links within the report; under 1 MB.
fn assert_self_contained(html: &str) {
    assert!(!html.contains("<script"), "no script");
    assert!(!html.contains("<link"), "no stylesheet links");
    assert!(!html.contains(" src="), "nothing embedded by URL");
    assert_eq!(
        html.matches("http").count(),
        html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count(),
        "no URL but the SVG namespace"
    );
    for href in html.split("href=\"").skip(1) {
        let target = &href[..href.find('"').expect("closing quote")];
        assert!(
            target.starts_with('#') || target == "metrics.json" || target.ends_with(".csv"),
            "link to {target}"
        );
    }
    assert!(
        html.len() < 1_000_000,
        "{} bytes for one scenario",
        html.len()
    );
}

#[test]
fn report_and_recording_are_deterministic() {
    let (out, report, record) = hold("again-1", false);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("recording: ") && stdout.contains("messages on 14 topics, 1 runs"),
        "{stdout}"
    );
    let (_, report2, record2) = hold("again-2", false);
    let read = |path: PathBuf| std::fs::read(path).expect("file");
    assert!(
        read(report.join("index.html")) == read(report2.join("index.html")),
        "the same run gives the same page"
    );
    assert!(
        read(record.clone()) == read(record2.clone()),
        "and the same recording"
    );
    cleanup(&report, &record);
    cleanup(&report2, &record2);
}

fn decode<T: serde::de::DeserializeOwned>(data: &[u8]) -> T {
    assert_eq!(&data[..4], &[0, 1, 0, 0], "CDR little-endian encapsulation");
    cdr_encoding::from_bytes::<T, LittleEndian>(&data[4..])
        .expect("CDR decodes")
        .0
}

/// Each recorded topic with its schema name; every schema ros2msg, every message CDR.
fn recorded_topics(summary: &mcap::Summary) -> BTreeMap<String, String> {
    summary
        .channels
        .values()
        .map(|c| {
            let schema = c.schema.as_ref().expect("schema");
            assert_eq!(schema.encoding, "ros2msg");
            assert_eq!(c.message_encoding, "cdr");
            (c.topic.clone(), schema.name.clone())
        })
        .collect()
}

/// The node's topics with their types, as a recording must hold them.
fn expected_topics() -> BTreeMap<String, String> {
    let mut expected: BTreeMap<String, String> = [
        ("/odometry/filtered", "nav_msgs/msg/Odometry"),
        ("/cmd_vel", "geometry_msgs/msg/Twist"),
        (
            "/control_chassis/wrench_desired",
            "geometry_msgs/msg/WrenchStamped",
        ),
        (
            "/control_chassis/wrench_achieved",
            "geometry_msgs/msg/WrenchStamped",
        ),
        (
            "/control_chassis/hold_target",
            "geometry_msgs/msg/PoseStamped",
        ),
        ("/state", "guppy_msgs/msg/State"),
    ]
    .into_iter()
    .map(|(t, s)| (t.to_owned(), s.to_owned()))
    .collect();
    for motor in 0..8 {
        expected.insert(
            format!("/sim/motor_forces/m_{motor}"),
            "std_msgs/msg/Float32".to_owned(),
        );
    }
    expected
}

/// One recorded message of `topic`, decoded and checked: frames, stamps, values of a hold.
fn check_message(topic: &str, data: &[u8], log_time: u64) {
    match topic {
        "/odometry/filtered" => {
            let odometry: Odometry = decode(data);
            assert_eq!(odometry.header.frame_id, "odom");
            assert_eq!(odometry.child_frame_id, "base_link");
            let p = odometry.pose.pose.position;
            assert!(p.x.is_finite() && p.y.is_finite() && p.z.is_finite());
            assert!(p.x.hypot(p.y).hypot(p.z) < 0.5, "held near the origin");
            assert!(odometry.header.stamp.as_nanos() as u64 <= log_time);
        }
        "/cmd_vel" => {
            let twist: Twist = decode(data);
            assert_eq!(twist, Twist::default(), "hold commands nothing");
        }
        "/control_chassis/hold_target" => {
            let target: PoseStamped = decode(data);
            assert_eq!(target.header.frame_id, "odom");
            assert_eq!(target.header.stamp.as_nanos() as u64, log_time);
            // Taken where the vehicle was at the first driving tick, then the GLOBAL hold at
            // the origin, upright, requested at once.
            let (p, q) = (target.pose.position, target.pose.orientation);
            assert!(p.x.hypot(p.y).hypot(p.z) < 0.1, "{p:?}");
            if log_time >= 100_000_000 {
                assert!(p.x.hypot(p.y).hypot(p.z) < 1e-9, "{p:?}");
                assert!((q.w.abs() - 1.0).abs() < 1e-9, "{q:?}");
            }
        }
        "/state" => {
            let state: State = decode(data);
            assert_eq!(state.state, State::HOLDING, "the hold runs in HOLDING");
            assert_eq!(log_time, 0, "published at the run's first sample");
        }
        t if t.starts_with("/sim/motor_forces/m_") => {
            let force: Float32 = decode(data);
            assert!((-49.4..=64.3).contains(&force.data), "{t}: {}", force.data);
        }
        _ => {
            let wrench: WrenchStamped = decode(data);
            assert_eq!(wrench.header.frame_id, "base_link");
            assert_eq!(wrench.header.stamp.as_nanos() as u64, log_time);
        }
    }
}

#[test]
fn recording_holds_the_node_topics_in_cdr() {
    let (_, report, record) = hold("mcap", true);
    let bytes = std::fs::read(&record).expect("recording");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary readable")
        .expect("has a summary");
    assert_eq!(recorded_topics(&summary), expected_topics());

    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut last_log = 0;
    for message in mcap::MessageStream::new(&bytes).expect("messages") {
        let message = message.expect("message");
        assert!(message.log_time >= last_log, "log times in order");
        last_log = message.log_time;
        let topic = message.channel.topic.as_str();
        *counts.entry(topic.to_owned()).or_default() += 1;
        check_message(topic, &message.data, message.log_time);
    }
    // 65 s at 50 Hz: 3250 samples, each odometry sample once.
    assert_eq!(counts["/cmd_vel"], 3250);
    assert_eq!(counts["/sim/motor_forces/m_7"], 3250);
    assert_eq!(counts["/control_chassis/wrench_achieved"], 3250);
    assert!(counts["/odometry/filtered"] >= 3200, "{counts:?}");
    // Held from the first tick that drives (the first odometry) to the end.
    let held = counts["/control_chassis/hold_target"];
    assert!((3240..3250).contains(&held), "{counts:?}");
    assert_eq!(counts["/state"], 1, "one state, no change");
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, counts.values().sum::<u64>());
    cleanup(&report, &record);
}
