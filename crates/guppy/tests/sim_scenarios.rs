//! The main job: every closed-loop scenario passes its thresholds on both shipped vehicles,
//! and the JSON has the documented shape.

use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Numbers the runs, so that tests running at once never share a report directory.
static RUNS: AtomicUsize = AtomicUsize::new(0);

fn sim_json(vehicle: &str, extra: &[&str]) -> serde_json::Value {
    let report = std::env::temp_dir().join(format!(
        "guppy-sim-test-{vehicle}-{}-{}",
        RUNS.fetch_add(1, Ordering::Relaxed),
        std::process::id()
    ));
    let out = Command::new(env!("CARGO_BIN_EXE_guppy"))
        .args(["sim", "--vehicle", vehicle, "--json", "--report"])
        .arg(&report)
        .args(extra)
        .output()
        .expect("guppy sim runs");
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    let written = std::fs::read_to_string(report.join("metrics.json")).expect("metrics.json");
    let written: serde_json::Value = serde_json::from_str(&written).expect("metrics.json is JSON");
    assert_eq!(json, written, "--json prints what metrics.json holds");
    std::fs::remove_dir_all(&report).ok();
    assert_eq!(
        out.status.success(),
        json["pass"] == true,
        "exit status follows pass"
    );
    json
}

/// The scenarios' contract: every judged metric with its limits (min, max), as the docs state
/// them. Written here, not read back from the program, so a loosened threshold fails the test.
const CONTRACT: &[(&str, &str, f64, f64)] = &[
    ("hold", "rms_position_error_m", 0.0, 0.03),
    ("hold", "max_position_error_m", 0.0, 0.10),
    ("hold", "rms_attitude_error_deg", 0.0, 1.0),
    ("steps", "surge_rise_time_s", 0.0, 3.0),
    ("steps", "surge_overshoot_pct", 0.0, 10.0),
    ("steps", "surge_steady_state_error_pct", 0.0, 2.0),
    ("steps", "sway_rise_time_s", 0.0, 3.0),
    ("steps", "sway_overshoot_pct", 0.0, 10.0),
    ("steps", "sway_steady_state_error_pct", 0.0, 2.0),
    ("steps", "heave_rise_time_s", 0.0, 3.0),
    ("steps", "heave_overshoot_pct", 0.0, 10.0),
    ("steps", "heave_steady_state_error_pct", 0.0, 2.0),
    ("steps", "yaw_rise_time_s", 0.0, 3.0),
    ("steps", "yaw_overshoot_pct", 0.0, 10.0),
    ("steps", "yaw_steady_state_error_pct", 0.0, 2.0),
    ("release", "pulled_back_m", 0.0, 0.03),
    ("square", "max_cross_track_error_m", 0.0, 0.25),
    ("square", "rms_cross_track_error_m", 0.0, 0.10),
    ("square", "completion_time_s", 0.0, 80.0),
    ("tilt", "max_depth_error_m", 0.0, 0.05),
    ("tilt", "roll_30_attitude_error_deg", 0.0, 2.0),
    ("tilt", "pitch_30_attitude_error_deg", 0.0, 2.0),
    ("saturation", "saturated_fraction", 0.5, 1.0),
    ("saturation", "mean_wrench_direction_error_deg", 0.0, 30.0),
    ("thruster-out", "disabled_rms_position_error_m", 0.0, 0.05),
    ("thruster-out", "disabled_max_position_error_m", 0.0, 0.15),
    ("thruster-out", "disabled_rms_attitude_error_deg", 0.0, 2.0),
    // odom_timeout 0.25 s, ticks of 1 ms: off within one tick of the timeout.
    ("dropout", "thrust_off_delay_s", 0.25, 0.251),
    ("dropout", "resume_jump_m", 0.0, 0.05),
    ("dropout", "rms_position_error_m", 0.0, 0.05),
    ("states", "disabled_max_output", 0.0, 0.0),
    ("states", "holding_rms_position_error_m", 0.0, 0.03),
    ("states", "teleop_speed_error_pct", 0.0, 5.0),
    // cmd_timeout 0.5 s.
    ("states", "cmd_stale_delay_s", 0.5, 0.501),
    ("states", "stop_time_s", 0.0, 3.5),
    ("states", "stopped_hold_rms_position_error_m", 0.0, 0.03),
    ("states", "disabled_thrust_off_delay_s", 0.0, 0.001),
    ("estop", "estop_thrust_off_delay_s", 0.0, 0.001),
    // can_heartbeat_timeout 2 s.
    ("estop", "heartbeat_thrust_off_delay_s", 2.0, 2.001),
    ("estop", "resume_delay_s", 0.0, 0.05),
    ("estop", "resumed_rms_position_error_m", 0.0, 0.05),
    // Issue 21: control from the IMU and the pressure sensor (docs/sensors.md).
    ("imu-depth", "depth_rms_m", 0.0, 0.03),
    ("imu-depth", "heading_rms_deg", 0.0, 1.0),
    ("imu-depth", "roll_pitch_rms_deg", 0.0, 1.0),
    ("imu-depth", "heading_step_overshoot_pct", 0.0, 10.0),
    ("imu-depth", "depth_step_overshoot_pct", 0.0, 10.0),
    ("imu-depth", "surge_feed_forward_error_pct", 0.0, 15.0),
    ("odometry-dropout", "gap_driven_fraction", 1.0, 1.0),
    ("odometry-dropout", "gap_max_depth_error_m", 0.0, 0.05),
    ("odometry-dropout", "gap_max_heading_error_deg", 0.0, 2.0),
    (
        "odometry-dropout",
        "after_max_cross_track_error_m",
        0.0,
        0.25,
    ),
    (
        "odometry-dropout",
        "after_rms_cross_track_error_m",
        0.0,
        0.10,
    ),
    ("odometry-dropout", "completion_time_s", 0.0, 80.0),
    // No thruster fails in these: the fault detector must name none (docs/thruster-faults.md).
    ("hold", "fault_detections", 0.0, 0.0),
    ("steps", "fault_detections", 0.0, 0.0),
    ("release", "fault_detections", 0.0, 0.0),
    ("square", "fault_detections", 0.0, 0.0),
    ("tilt", "fault_detections", 0.0, 0.0),
    ("saturation", "fault_detections", 0.0, 0.0),
    ("thruster-out", "fault_detections", 0.0, 0.0),
    ("dropout", "fault_detections", 0.0, 0.0),
    ("states", "fault_detections", 0.0, 0.0),
    ("estop", "fault_detections", 0.0, 0.0),
];

/// Slack for times that are differences of ns stamps.
const SLACK: f64 = 1e-9;

fn metric(json: &serde_json::Value, scenario: &str, name: &str) -> f64 {
    json["scenarios"]
        .as_array()
        .expect("scenarios")
        .iter()
        .find(|s| s["name"] == scenario)
        .and_then(|s| s["metrics"][name].as_f64())
        .unwrap_or_else(|| panic!("{scenario}.{name} is reported"))
}

#[test]
fn every_scenario_meets_its_contract_on_both_vehicles() {
    for vehicle in ["guppy", "bluerov2-heavy"] {
        meets_the_contract(vehicle, &sim_json(vehicle, &[]));
    }
}

/// With a PCA9685's quantised pulses (`--pwm-output pca9685`: 4.88 us counts, 50.03 Hz) every
/// scenario still meets its contract on both vehicles, and the flag does change the run.
#[test]
fn every_scenario_meets_its_contract_with_pca9685_pulses() {
    for vehicle in ["guppy", "bluerov2-heavy"] {
        let json = sim_json(vehicle, &["--pwm-output", "pca9685"]);
        meets_the_contract(vehicle, &json);
        let board = sim_json(vehicle, &["--scenario", "hold", "--pwm-output", "board"]);
        let attitude = |json| metric(json, "hold", "rms_attitude_error_deg");
        assert_ne!(attitude(&json), attitude(&board), "{vehicle}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_guppy"))
        .args(["sim", "--pwm-output", "servo", "--report"])
        .arg(std::env::temp_dir().join("guppy-sim-unknown-output"))
        .output()
        .expect("guppy sim runs");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("servo") && stderr.contains("board, pca9685"),
        "{stderr}"
    );
}

/// Every default scenario ran, in order, and every judged metric is within the contract.
fn meets_the_contract(vehicle: &str, json: &serde_json::Value) {
    let names: Vec<&str> = json["scenarios"]
        .as_array()
        .expect("scenarios")
        .iter()
        .map(|s| s["name"].as_str().expect("name"))
        .collect();
    assert_eq!(
        names,
        [
            "hold",
            "steps",
            "release",
            "square",
            "tilt",
            "saturation",
            "thruster-out",
            "dropout",
            "states",
            "estop",
            "imu-depth",
            "odometry-dropout"
        ]
    );
    for &(scenario, name, min, max) in CONTRACT {
        let value = metric(json, scenario, name);
        assert!(
            (min - SLACK..=max + SLACK).contains(&value),
            "{vehicle} {scenario}: {name} = {value}, contract {min} to {max}"
        );
    }
    assert_eq!(json["pass"], true, "{vehicle}");
}

/// The dropout's thrust-off delay follows `odom_timeout` from the params file.
#[test]
fn dropout_follows_odom_timeout() {
    let shipped = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/guppy.yaml"
    ))
    .expect("config/guppy.yaml");
    for timeout in [0.1, 0.4] {
        let text = shipped.replace("odom_timeout: 0.25 ", &format!("odom_timeout: {timeout} "));
        assert_ne!(text, shipped, "the shipped file sets odom_timeout");
        let path = std::env::temp_dir().join(format!(
            "guppy-dropout-{timeout}-{}.yaml",
            std::process::id()
        ));
        std::fs::write(&path, text).expect("params file");
        let args = [
            "--scenario",
            "dropout",
            "--params",
            path.to_str().expect("path"),
        ];
        let json = sim_json("guppy", &args);
        std::fs::remove_file(&path).ok();
        let delay = metric(&json, "dropout", "thrust_off_delay_s");
        assert!(
            (timeout - SLACK..=timeout + 0.001 + SLACK).contains(&delay),
            "odom_timeout {timeout}: thrust off after {delay} s"
        );
    }
}

/// The identification run (only when named): on both vehicles it stays in its envelope, ends
/// on a zero command, comes to rest and has every thrust off once DISABLED; its steps are
/// tracked once settled (roll and pitch fight the half of the righting moment the shipped
/// files leave uncompensated, a torque that grows with the angle: Guppy 44 % with 8 cm of
/// centre of buoyancy height, hence their wider bound).
#[test]
fn excite_stays_in_its_envelope_and_ends_at_rest_on_both_vehicles() {
    for vehicle in ["guppy", "bluerov2-heavy"] {
        let json = sim_json(vehicle, &["--scenario", "excite"]);
        assert_eq!(json["pass"], true, "{vehicle}");
        let judged = [
            ("max_position_excursion_m", 0.5, 3.0),
            ("max_tilt_deg", 5.0, 43.0),
            ("end_command", 0.0, 0.0),
            ("end_speed_m_s", 0.0, 0.05),
            ("thrust_off_after_disable", 1.0, 1.0),
        ];
        for (name, min, max) in judged {
            let value = metric(&json, "excite", name);
            assert!(
                (min..=max).contains(&value),
                "{vehicle}: {name} = {value}, expected {min} to {max}"
            );
        }
        for axis in ["surge", "sway", "heave", "roll", "pitch", "yaw"] {
            let settled = metric(&json, "excite", &format!("{axis}_step_tracking_rms_pct"));
            let limit = if matches!(axis, "roll" | "pitch") {
                50.0
            } else {
                10.0
            };
            assert!(settled <= limit, "{vehicle} {axis}: {settled} %");
            let chirp = metric(&json, "excite", &format!("{axis}_chirp_tracking_rms_pct"));
            assert!(
                chirp.is_finite() && chirp > 0.0,
                "{vehicle} {axis}: {chirp}"
            );
        }
    }
}

#[test]
fn unknown_scenario_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_guppy"))
        .args(["sim", "--scenario", "loop-the-loop", "--report"])
        .arg(std::env::temp_dir().join("guppy-sim-unknown"))
        .output()
        .expect("guppy sim runs");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("loop-the-loop") && stderr.contains("hold") && stderr.contains("excite"),
        "{stderr}"
    );
}

/// `--robust N` with a small budget: the set repeats from the seed, every judged metric is
/// summarised with a pass fraction, and the worst models get their reports.
#[test]
fn robust_summarises_a_seeded_set_of_models() {
    let run = |report: &std::path::Path| {
        let out = Command::new(env!("CARGO_BIN_EXE_guppy"))
            .args([
                "sim",
                "--robust",
                "4",
                "--scenario",
                "release",
                "--json",
                "--report",
            ])
            .arg(report)
            .output()
            .expect("guppy sim --robust runs");
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let all_pass = json["pass_fraction"] == 1.0;
        assert_eq!(out.status.success(), all_pass, "exit status follows pass");
        json
    };
    let dir = std::env::temp_dir().join(format!("guppy-robust-{}", std::process::id()));
    let first = run(&dir);
    assert_eq!(
        first,
        run(&dir),
        "the same seed, the same models and results"
    );
    assert_eq!(first["models"], 4);
    let metrics = first["metrics"].as_array().expect("metrics");
    let names: Vec<&str> = metrics
        .iter()
        .filter_map(|m| m["metric"].as_str())
        .collect();
    assert_eq!(
        names,
        ["pulled_back_m", "fault_detections"],
        "release's judged metrics, and the fault detector's false alarms"
    );
    let fraction = metrics[0]["pass_fraction"].as_f64().expect("fraction");
    assert!((0.0..=1.0).contains(&fraction) && (fraction * 4.0).fract() == 0.0);
    let failing = first["failing_models"].as_array().expect("failing models");
    let passed = first["pass_fraction"].as_f64().expect("pass fraction") * 4.0;
    assert_eq!(
        failing.len() as f64,
        4.0 - passed,
        "every failing model, no other"
    );
    for model in failing {
        assert_eq!(model["failed"][0], "release pulled_back_m", "{model}");
    }
    let worst = first["worst_models"].as_array().expect("worst models");
    assert_eq!(worst.len(), 3);
    for model in worst {
        let lag = model["thruster_lag_s"].as_f64().expect("lag");
        assert!((0.05..=0.2).contains(&lag), "{model}");
        let index = model["index"].as_u64().expect("index");
        let report = dir.join(format!("model-{index}")).join("metrics.json");
        assert!(report.is_file(), "{} written", report.display());
    }
    std::fs::remove_dir_all(&dir).ok();
}
