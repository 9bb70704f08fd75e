//! `guppy identify` end to end: `guppy sim --scenario excite --record`, identify from the
//! params alone (no prior), the report files, the model file run by `guppy sim --model`; and
//! the errors for files it cannot use.

use std::path::Path;

mod common;
use common::{assert_input_error, guppy, path, record_scenario, repo_file, scratch_dir, text};

#[test]
fn identify_writes_a_model_sim_runs_and_a_report() {
    let dir = scratch_dir("identify-cli", "ok");
    let recording = record_scenario(&dir, "excite", "excite.mcap");
    let model = path(&dir, "model.yaml");
    let report = path(&dir, "report");
    let params = repo_file("config/guppy.yaml");
    let out = guppy(
        &[
            "identify", &recording, "--params", &params, "--out", &model, "--report", &report,
        ],
        "",
    );
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}\n{stdout}", text(&out.stderr));
    assert!(stdout.contains("| mass_u |"), "{stdout}");
    assert!(stdout.contains("model written to"), "{stdout}");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(&report).join("identify.json")).expect("json"),
    )
    .expect("parses");
    let figures = json["figures"].as_array().expect("figures");
    assert_eq!(figures.len(), 21);
    let mass_u = figures
        .iter()
        .find(|f| f["name"] == "mass_u")
        .expect("mass_u");
    // Guppy's file: 35 kg + 18.81 kg added mass.
    let value = mass_u["value"].as_f64().expect("number");
    assert!((value - 53.81).abs() < 0.1 * 53.81, "{value}");
    assert!(Path::new(&report).join("identify.md").exists());
    // Each figure's 1-sigma beside the model, as guppy tune reads it.
    let sigma = guppy_lab::robust::uncertainty_path(Path::new(&model));
    let uncertainty = guppy_lab::robust::Uncertainty::read(&sigma).expect("beside the model");
    assert_eq!(uncertainty.figures.len(), 21);
    let fitted_mass = uncertainty
        .figures
        .iter()
        .find(|f| f.name == "mass_u" && f.fitted)
        .expect("mass_u fitted");
    assert!(fitted_mass.sigma > 0.0 && fitted_mass.sigma < 0.1 * fitted_mass.value);
    let out = guppy(
        &[
            "sim",
            "--model",
            &model,
            "--params",
            &params,
            "--scenario",
            "steps",
            "--report",
            &path(&dir, "sim2"),
        ],
        "",
    );
    assert!(
        out.status.code() == Some(0) || out.status.code() == Some(1),
        "{}",
        text(&out.stderr)
    );
    assert!(
        text(&out.stdout).contains("surge_rise_time_s"),
        "{}",
        text(&out.stdout)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unusable_recordings_are_input_errors() {
    let dir = scratch_dir("identify-cli", "bad");
    let params = repo_file("config/guppy.yaml");
    let model = path(&dir, "model.yaml");
    let not_mcap = path(&dir, "not.mcap");
    std::fs::write(&not_mcap, "hello").expect("write");
    let missing = path(&dir, "missing.mcap");
    // A recording without odometry: the sim's, read with another odometry topic.
    let recording = record_scenario(&dir, "hold", "hold.mcap");
    let cases: [(&[&str], &str); 4] = [
        (&[&not_mcap], "not a readable MCAP file"),
        (&[&missing], "cannot read"),
        (
            &[&recording, "--odom-topic", "/nothing"],
            "no nav_msgs/Odometry messages on /nothing",
        ),
        (&[&recording, "--holdout", "0.9"], "holdout_fraction = 0.9"),
    ];
    for (args, expected) in cases {
        let mut all = vec!["identify"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--params", &params, "--out", &model]);
        let out = guppy(&all, "");
        assert_input_error(&out, &format!("{args:?}"), expected);
    }
    assert!(!Path::new(&model).exists());
    // The output may be neither input: refused before anything is read, both left whole.
    let params_copy = path(&dir, "params.yaml");
    std::fs::copy(&params, &params_copy).expect("copy");
    let before = (std::fs::read(&recording), std::fs::read(&params_copy));
    for out_path in [&recording, &params_copy] {
        let out = guppy(
            &[
                "identify",
                &recording,
                "--params",
                &params_copy,
                "--out",
                out_path,
            ],
            "",
        );
        assert_input_error(&out, out_path, "is the same file as the input");
    }
    let after = (std::fs::read(&recording), std::fs::read(&params_copy));
    assert_eq!(before.0.ok(), after.0.ok(), "the recording is unchanged");
    assert_eq!(before.1.ok(), after.1.ok(), "the params file is unchanged");
    let _ = std::fs::remove_dir_all(&dir);
}
