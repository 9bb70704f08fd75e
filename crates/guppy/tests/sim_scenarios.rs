//! The main job: every closed-loop scenario passes its thresholds on both shipped vehicles,
//! and the JSON has the documented shape.

use std::process::Command;

fn sim_json(vehicle: &str) -> serde_json::Value {
    let report =
        std::env::temp_dir().join(format!("guppy-sim-test-{vehicle}-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_guppy"))
        .args(["sim", "--vehicle", vehicle, "--json", "--report"])
        .arg(&report)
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

#[test]
fn every_scenario_passes_on_both_vehicles() {
    for vehicle in ["guppy", "bluerov2-heavy"] {
        let json = sim_json(vehicle);
        let scenarios = json["scenarios"].as_array().expect("scenarios");
        let names: Vec<&str> = scenarios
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
                "thruster-out"
            ]
        );
        for scenario in scenarios {
            assert_eq!(scenario["vehicle"], vehicle);
            let metrics = scenario["metrics"].as_object().expect("metrics");
            let thresholds = scenario["thresholds"].as_object().expect("thresholds");
            assert!(
                !thresholds.is_empty(),
                "{} has thresholds",
                scenario["name"]
            );
            for (name, threshold) in thresholds {
                let value = metrics[name].as_f64().unwrap_or(f64::NAN);
                let ok = match (threshold.get("max"), threshold.get("min")) {
                    (Some(max), None) => value <= max.as_f64().expect("number"),
                    (None, Some(min)) => value >= min.as_f64().expect("number"),
                    _ => panic!("{name}: threshold {threshold}"),
                };
                assert!(
                    ok,
                    "{vehicle} {}: {name} = {value} misses {threshold}",
                    scenario["name"]
                );
            }
            assert_eq!(scenario["pass"], true, "{vehicle} {}", scenario["name"]);
        }
        assert_eq!(json["pass"], true, "{vehicle}");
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
        stderr.contains("loop-the-loop") && stderr.contains("hold"),
        "{stderr}"
    );
}
