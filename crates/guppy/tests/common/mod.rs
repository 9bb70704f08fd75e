//! Running the `guppy` binary from integration tests.

#![allow(dead_code)]

use std::io::Write;
use std::process::{Command, Output, Stdio};

/// Runs `guppy` with `args`, `stdin` written to its standard input; waits for it.
pub fn guppy(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_guppy"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("guppy starts");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes())
        .expect("write stdin");
    child.wait_with_output().expect("guppy ends")
}

/// Output bytes as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A file of the repository, by its path from the root.
pub fn repo_file(path: &str) -> String {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
        .display()
        .to_string()
}

/// A fresh scratch directory `guppy-<test>-<name>-<pid>` under the system's temporary one.
pub fn scratch_dir(test: &str, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("guppy-{test}-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    dir
}

/// `name` in `dir`, as an argument.
pub fn path(dir: &std::path::Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

/// Records `guppy sim --scenario SCENARIO` of the built-in Guppy as `dir/NAME` (report in
/// `dir/sim`) and returns the recording's path.
pub fn record_scenario(dir: &std::path::Path, scenario: &str, name: &str) -> String {
    let recording = path(dir, name);
    let report = path(dir, "sim");
    let out = guppy(
        &[
            "sim",
            "--scenario",
            scenario,
            "--record",
            &recording,
            "--report",
            &report,
        ],
        "",
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    recording
}

/// An input error: exit status 2, `expected` in the message, no panic.
pub fn assert_input_error(out: &Output, what: &str, expected: &str) {
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
    assert!(stderr.contains(expected), "{what}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
