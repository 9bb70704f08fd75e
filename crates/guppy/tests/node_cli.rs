//! `guppy node` start-up errors: each names what is wrong and exits 2, before any DDS traffic.

mod common;

use common::{guppy, repo_file, text};
use std::path::PathBuf;
use std::process::{Command, Output};

fn guppy_node(args: &[&str], env: &[(&str, &str)]) -> Output {
    let params = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/guppy.yaml");
    let mut command = Command::new(env!("CARGO_BIN_EXE_guppy"));
    command.arg("node").arg("--params").arg(params).args(args);
    for (name, value) in env {
        command.env(name, value);
    }
    command.output().expect("guppy node runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn missing_can_interface_is_named() {
    let out = guppy_node(&["--can", "vcan9", "--run-for", "1"], &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("vcan9"), "{}", stderr(&out));
}

#[test]
fn bad_domain_id_is_named() {
    let out = guppy_node(&["--no-can", "--run-for", "1"], &[("ROS_DOMAIN_ID", "abc")]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("ROS_DOMAIN_ID"), "{}", stderr(&out));
}

#[test]
fn bad_parameter_override_is_named_with_its_rule() {
    let out = guppy_node(
        &["--no-can", "--param", "cmd_timeout=-1", "--run-for", "1"],
        &[],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let text = stderr(&out);
    assert!(
        text.contains("cmd_timeout") && text.contains("-1"),
        "{text}"
    );
}

#[test]
fn benchmarks_live_under_guppy_bench() {
    // The node's old benchmark flags are gone: an unknown argument, exit status 2.
    let out = guppy_node(&["--bench-latency", "5", "--no-can", "--run-for", "1"], &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--bench-latency"), "{}", stderr(&out));
    let params = repo_file("config/guppy.yaml");
    let out = guppy(
        &["bench", "latency", "--params", &params, "--samples", "0"],
        "",
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("--samples"),
        "{}",
        text(&out.stderr)
    );
}
