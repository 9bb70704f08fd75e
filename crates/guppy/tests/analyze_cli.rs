//! `guppy analyze` end to end: on `guppy sim --record` of the default scenarios (noiseless
//! odometry, so that the recording holds what the simulation measured) every hold and step
//! metric is within 5 % of `guppy sim --json`, for both built-in vehicles; and the errors for
//! files it cannot use.

use std::path::Path;

mod common;
use common::{assert_input_error, guppy, path, record_scenario, repo_file, scratch_dir, text};
use serde_json::Value;

/// The simulated-vehicle file with every odometry noise and drift figure zero.
fn noiseless(sim_file: &str) -> String {
    let text = std::fs::read_to_string(repo_file(sim_file)).expect("vehicle file");
    let mut out = String::new();
    let mut replaced_lines = 0;
    for line in text.lines() {
        let key = line.trim_start().split(':').next().unwrap_or("");
        let indent = &line[..line.len() - line.trim_start().len()];
        let replaced = match key {
            "position_noise_m"
            | "attitude_noise_rad"
            | "linear_velocity_noise_m_s"
            | "angular_velocity_noise_rad_s" => format!("{indent}{key}: [0.0, 0.0, 0.0]"),
            "position_drift_sigma_m" => format!("{indent}{key}: 0.0"),
            _ => line.to_owned(),
        };
        replaced_lines += usize::from(replaced != line);
        out.push_str(&replaced);
        out.push('\n');
    }
    // Four noise vectors and the drift.
    assert_eq!(replaced_lines, 5, "{out}");
    out
}

/// Each run's (label, start, end) in s on the recording's clock, from its metadata.
fn runs(recording: &str) -> Vec<(String, f64, f64)> {
    let bag = guppy_bag::read_recording(recording).expect("reads");
    bag.metadata
        .iter()
        .filter(|(name, _)| name == "guppy_sim_run")
        .map(|(_, m)| {
            let ns = |k: &str| m[k].parse::<u64>().expect("ns") as f64 * 1e-9;
            (m["run"].clone(), ns("start_ns"), ns("end_ns"))
        })
        .collect()
}

fn close(analyzed: f64, simulated: f64, what: &str) {
    assert!(
        (analyzed - simulated).abs() <= 0.05 * simulated.abs() + 1e-9,
        "{what}: analyze {analyzed}, sim {simulated}"
    );
}

/// The analysis sections named `prefix*` starting inside the run `label`.
fn sections_in<'a>(
    analysis: &'a Value,
    runs: &[(String, f64, f64)],
    label: &str,
    prefix: &str,
) -> Vec<&'a Value> {
    let (_, from, to) = runs.iter().find(|r| r.0 == label).expect("run");
    let start = analysis["start_ns"].as_u64().expect("start_ns") as f64 * 1e-9;
    analysis["sections"]
        .as_array()
        .expect("sections")
        .iter()
        .filter(|s| s["name"].as_str().is_some_and(|n| n.starts_with(prefix)))
        .filter(|s| {
            let t = start + s["start_s"].as_f64().expect("start");
            t >= *from && t <= *to
        })
        .collect()
}

/// Compares the hold metrics of scenario `metrics` (names `{prefix}rms_position_error_m`, ...)
/// with the one hold segment of run `label`.
fn compare_hold(
    analysis: &Value,
    runs: &[(String, f64, f64)],
    label: &str,
    sim: &Value,
    prefix: &str,
) {
    let holds = sections_in(analysis, runs, label, "hold-");
    assert_eq!(holds.len(), 1, "{label}: {holds:?}");
    for name in [
        "rms_position_error_m",
        "max_position_error_m",
        "rms_attitude_error_deg",
    ] {
        let simulated = sim[format!("{prefix}{name}")].as_f64().expect("sim metric");
        let analyzed = holds[0]["metrics"][name].as_f64().expect("metric");
        close(analyzed, simulated, &format!("{label} {name}"));
    }
}

fn analyze_matches_sim(vehicle: &str, file: &str) {
    let dir = scratch_dir("analyze-cli", vehicle);
    let model = path(&dir, "model.yaml");
    std::fs::write(&model, noiseless(&format!("config/sim/{file}.yaml"))).expect("model");
    let params = repo_file(&format!("config/{file}.yaml"));
    let recording = path(&dir, "sim.mcap");
    let sim_args = [
        "sim", "--model", &model, "--params", &params, "--json", "--record", &recording,
    ];
    let out = guppy(
        &[&sim_args[..], &["--report", &path(&dir, "sim")]].concat(),
        "",
    );
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "{}",
        text(&out.stderr)
    );
    let sim: Value = serde_json::from_slice(&out.stdout).expect("sim json");
    let report = path(&dir, "analyze");
    let out = guppy(
        &[
            "analyze", &recording, "--params", &params, "--json", "--report", &report,
        ],
        "",
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let analysis: Value = serde_json::from_slice(&out.stdout).expect("analyze json");
    let runs = runs(&recording);
    let scenario = |name: &str| {
        sim["scenarios"]
            .as_array()
            .expect("scenarios")
            .iter()
            .find(|s| s["name"] == name)
            .expect("scenario")["metrics"]
            .clone()
    };
    compare_hold(&analysis, &runs, "hold", &scenario("hold"), "");
    compare_hold(
        &analysis,
        &runs,
        "unaware",
        &scenario("thruster-out"),
        "unaware_",
    );
    compare_hold(
        &analysis,
        &runs,
        "disabled",
        &scenario("thruster-out"),
        "disabled_",
    );
    let steps = sections_in(&analysis, &runs, "steps", "step-");
    assert_eq!(steps.len(), 4, "{steps:?}");
    let sim_steps = scenario("steps");
    let mut compared = 0;
    for step in steps {
        for (name, value) in step["metrics"].as_object().expect("metrics") {
            if let Some(simulated) = sim_steps[name].as_f64() {
                close(value.as_f64().expect("number"), simulated, name);
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 12);
    let html = std::fs::read_to_string(Path::new(&report).join("index.html")).expect("html");
    assert!(html.contains("<h1>guppy analyze report</h1>"));
    assert!(Path::new(&report).join("metrics.json").exists());
    assert!(Path::new(&report).join("recording-recording.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn analyze_matches_sim_on_guppy() {
    analyze_matches_sim("guppy", "guppy");
}

#[test]
fn analyze_matches_sim_on_bluerov2_heavy() {
    analyze_matches_sim("bluerov2-heavy", "bluerov2_heavy");
}

#[test]
fn unusable_recordings_are_input_errors() {
    let dir = scratch_dir("analyze-cli", "bad");
    let not_mcap = path(&dir, "not.mcap");
    std::fs::write(&not_mcap, "hello").expect("write");
    let garbage = path(&dir, "garbage.mcap");
    let mut bytes = b"\x89MCAP0\r\n".to_vec();
    bytes.extend((0..4096u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8));
    std::fs::write(&garbage, bytes).expect("write");
    let missing = path(&dir, "missing.mcap");
    let recording = record_scenario(&dir, "hold", "hold.mcap");
    let cases: [(&[&str], &str); 5] = [
        (&[&not_mcap], "not a readable MCAP file"),
        (&[&garbage], "not a readable MCAP file"),
        (&[&missing], "cannot read"),
        (
            &[&recording, "--odom-topic", "/nothing"],
            "no usable nav_msgs/Odometry on /nothing",
        ),
        (&[&recording, "--params", &missing], "missing.mcap"),
    ];
    for (args, expected) in cases {
        let out = guppy(&[&["analyze"][..], args].concat(), "");
        assert_input_error(&out, &format!("{args:?}"), expected);
    }
    // Cut in the middle (a power loss): what came before is analysed, and said to be cut.
    let whole = std::fs::read(&recording).expect("read");
    let cut = path(&dir, "cut.mcap");
    std::fs::write(&cut, &whole[..whole.len() / 2]).expect("write");
    let out = guppy(&["analyze", &cut], "");
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stdout.contains("the file ends early"), "{stdout}");
    assert!(stdout.contains("hold-1"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The states scenario's recording carries `/state`: analyze lists its first value and each
/// change, at the times the scenario made them (5, 15 and 30 s into the run).
#[test]
fn analyze_lists_the_state_changes_of_a_simulated_run() {
    let dir = scratch_dir("analyze-cli", "states");
    let recording = record_scenario(&dir, "states", "states.mcap");
    let out = guppy(&["analyze", &recording, "--json"], "");
    assert!(out.status.success(), "{}", text(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).expect("json");
    let states: Vec<(String, f64)> = json["states"]
        .as_array()
        .expect("states")
        .iter()
        .map(|s| {
            (
                s["state"].as_str().expect("name").to_owned(),
                s["t_s"].as_f64().expect("t"),
            )
        })
        .collect();
    let names: Vec<&str> = states.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["DISABLED", "HOLDING", "TELEOP", "DISABLED"],
        "{states:?}"
    );
    for ((_, t), expected) in states.iter().zip([0.0, 5.0, 15.0, 30.0]) {
        assert!((t - expected).abs() <= 0.1, "{states:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
