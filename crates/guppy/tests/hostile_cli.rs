//! The binary against hostile or careless use: closed pipes, full disks, overflowing
//! durations, invalid UTF-8, overlong lines, disabled motors in `alloc`.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

mod common;
use common::{guppy, text};

fn repo_file(path: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
        .display()
        .to_string()
}

fn check_command() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_guppy"));
    command
        .args(["check", "--params", &repo_file("config/guppy.yaml")])
        .stdin(Stdio::null())
        .stderr(Stdio::piped());
    command
}

fn assert_no_panic(out: &Output) {
    let stderr = text(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_ne!(out.status.code(), Some(101), "{stderr}");
}

#[test]
fn a_closed_pipe_ends_quietly_with_exit_0() {
    // The reading end is closed before guppy writes a byte: every write is EPIPE.
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    let out = check_command().stdout(writer).output().expect("guppy runs");
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        !text(&out.stderr).contains("error"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn a_full_disk_is_an_error_message_with_exit_1() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let out = check_command().stdout(full).output().expect("guppy runs");
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("writing stdout"), "{stderr}");
    assert!(stderr.contains("No space left"), "{stderr}");
}

#[test]
fn overflowing_durations_and_rates_are_exit_2_naming_the_flag() {
    let params = repo_file("config/guppy.yaml");
    let heartbeat = [
        "t200",
        "--can",
        "vcan-none",
        "--require-heartbeat",
        "--heartbeat-timeout",
        "1e300",
    ];
    let cases: [(&[&str], &str); 5] = [
        (
            &["node", "--no-can", "--params", &params, "--run-for", "1e20"],
            "--run-for",
        ),
        (
            &["t200", "--can", "vcan-none", "--duration", "1e300"],
            "--duration",
        ),
        (
            &["bench", "loop", "--params", &params, "--seconds", "1e300"],
            "--seconds",
        ),
        (&heartbeat, "--heartbeat-timeout"),
        (
            &["t200", "--can", "vcan-none", "--tx-hz", "1e-300"],
            "--tx-hz",
        ),
    ];
    for (args, flag) in cases {
        let out = guppy(args, "");
        assert_no_panic(&out);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(flag), "{args:?}: {stderr}");
        assert!(stderr.len() < 300, "{args:?}: {stderr}");
    }
}

fn alloc_bytes(params: &str, input: &[u8]) -> Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_guppy"))
        .args(["alloc", "--params", params])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("guppy starts");
    let mut stdin = child.stdin.take().expect("stdin");
    // guppy may stop reading early (a bad line): a broken pipe here is expected.
    let _ = stdin.write_all(input);
    drop(stdin);
    child.wait_with_output().expect("guppy ends")
}

#[test]
fn invalid_utf8_on_stdin_is_exit_2_with_the_line() {
    let out = alloc_bytes(
        &repo_file("config/guppy.yaml"),
        b"1 2 3 4 5 6\n\xff\xfe 0\n",
    );
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("line 2") && stderr.contains("UTF-8"),
        "{stderr}"
    );
    assert_eq!(
        text(&out.stdout).lines().count(),
        1,
        "the first line is answered"
    );
}

#[test]
fn an_overlong_line_is_refused_with_its_number_and_a_short_message() {
    let mut input = b"# wrenches\n".to_vec();
    input.extend(std::iter::repeat_n(b'7', 3 << 20));
    let out = alloc_bytes(&repo_file("config/guppy.yaml"), &input);
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("line 2") && stderr.contains("longer than"),
        "{stderr}"
    );
    assert!(stderr.len() < 300, "{} bytes of stderr", stderr.len());
}

#[test]
fn a_bad_token_is_quoted_briefly() {
    let token = "x".repeat(50_000);
    let out = guppy(
        &["alloc", "--params", &repo_file("config/guppy.yaml")],
        &format!("1 2 3 4 5 {token}\n"),
    );
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("50000 characters"), "{stderr}");
    assert!(stderr.len() < 300, "{} bytes of stderr", stderr.len());
}

#[test]
fn alloc_holds_a_disabled_motor_at_zero() {
    let original = std::fs::read_to_string(repo_file("config/guppy.yaml")).expect("guppy.yaml");
    let disabled = original.replacen("disabled_motors: []", "disabled_motors: [4]", 1);
    assert_ne!(
        original, disabled,
        "guppy.yaml has no disabled_motors: [] line"
    );
    let path = std::env::temp_dir().join(format!("guppy-disabled-{}.yaml", std::process::id()));
    std::fs::write(&path, disabled).expect("write");
    let thrusts = |params: &str| -> Vec<f64> {
        let out = guppy(&["alloc", "--params", params], "0 0 30 0 0 0\n");
        assert!(out.status.success(), "{}", text(&out.stderr));
        text(&out.stdout)
            .trim()
            .split(',')
            .map(|v| v.parse().expect("number"))
            .collect()
    };
    let all = thrusts(&repo_file("config/guppy.yaml"));
    let without_m4 = thrusts(&path.display().to_string());
    std::fs::remove_file(&path).expect("clean up");
    assert!(all[4].abs() > 1.0, "m4 works when enabled: {all:?}");
    assert_eq!(without_m4[4], 0.0, "{without_m4:?}");
    assert!(
        without_m4.iter().any(|&t| t.abs() > 1.0),
        "others take over: {without_m4:?}"
    );
}

#[test]
fn a_nul_byte_in_the_params_file_is_refused_by_check() {
    let original = std::fs::read_to_string(repo_file("config/guppy.yaml")).expect("guppy.yaml");
    let text_with_nul = original.replacen(
        "disabled_motors: []",
        "# \0 hidden\n    disabled_motors: [4]",
        1,
    );
    let line = text_with_nul
        .lines()
        .position(|l| l.contains('\0'))
        .expect("NUL")
        + 1;
    let path = std::env::temp_dir().join(format!("guppy-nul-{}.yaml", std::process::id()));
    std::fs::write(&path, text_with_nul).expect("write");
    let out = guppy(&["check", "--params", &path.display().to_string()], "");
    std::fs::remove_file(&path).expect("clean up");
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(stderr.contains(&format!("yaml:{line}:")), "{stderr}");
    assert!(stderr.contains("U+0000"), "{stderr}");
}

#[test]
fn open_loop_row_at_1e12_s_is_refused() {
    let header = "t,f0,f1,f2,f3,f4,f5,f6,f7\n";
    let out = guppy(
        &["sim", "--open-loop", "-"],
        &format!("{header}0,0,0,0,0,0,0,0,0\n1e12,0,0,0,0,0,0,0,0\n"),
    );
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("line 3") && stderr.contains("3600"),
        "{stderr}"
    );
}

#[test]
fn thousands_of_warnings_are_counted_not_listed() {
    let original = std::fs::read_to_string(repo_file("config/guppy.yaml")).expect("guppy.yaml");
    let unknown: String = (0..2000)
        .map(|i| format!("    unknown_parameter_{i}: 1\n"))
        .collect();
    let many = original.replacen(
        "    disabled_motors: []\n",
        &format!("    disabled_motors: []\n{unknown}"),
        1,
    );
    let path = std::env::temp_dir().join(format!("guppy-warnings-{}.yaml", std::process::id()));
    std::fs::write(&path, many).expect("write");
    let out = guppy(&["check", "--params", &path.display().to_string()], "");
    std::fs::remove_file(&path).expect("clean up");
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stderr = text(&out.stderr);
    let lines = stderr
        .lines()
        .filter(|l| l.contains("unknown_parameter_"))
        .count();
    assert_eq!(lines, 20, "{stderr}");
    assert!(
        stderr.contains("1980 more warning(s) not shown (2000 in all)"),
        "{stderr}"
    );
}
