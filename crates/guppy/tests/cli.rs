//! The `guppy` binary as a user runs it: exit codes, stdout and stderr.

use std::path::PathBuf;

mod common;
use common::{guppy, text};

fn repo_file(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn guppy_params() -> String {
    repo_file("config/guppy.yaml").display().to_string()
}

#[test]
fn check_reports_the_shipped_vehicle() {
    let out = guppy(&["check", "--params", &guppy_params()], "");
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", text(&out.stderr));
    for expected in [
        "8 motors",
        "Motor coefficient matrix",
        "condition number",
        "Largest pure wrench",
        "Regularisation bias",
        "OK",
    ] {
        assert!(
            stdout.contains(expected),
            "missing {expected:?} in\n{stdout}"
        );
    }
    // The figures, derived by hand from config/guppy.yaml: the horizontal motors at +-45 deg
    // give Fx = cos 45 x (2 x 64.23356 + 2 x 49.382) = 160.677 N; the four vertical ones push
    // along -z, so Fz reaches 4 x 49.382 = 197.528 N up and 4 x 64.23356 = 256.934 N down;
    // the node's bus budget: 8 throttle frames at 100 Hz plus the 10 Hz board state frame,
    // 810 frames of 95 bits per second, are 76950 bit/s, 15.4 % of 500 kbit/s.
    for expected in [
        "Fx    160.677 N   -160.677 N",
        "Fz    197.528 N   -256.934 N",
        "810.0 frames/s x 95 bits (worst-case stuffing) = 76950 bit/s = 15.4 % of 500000 bit/s",
        "m0   -49.38200    64.23356",
        "Fx 95.22 %",
    ] {
        assert!(
            stdout.contains(expected),
            "missing {expected:?} in\n{stdout}"
        );
    }
}

#[test]
fn alloc_csv_writes_one_line_per_wrench_with_full_precision() {
    let input = "# Fx Fy Fz Tx Ty Tz\n\n10 0 0 0 0 0\n0,0,-45, 0,0,0\n  \n0 0 0 0 0 500\n";
    let out = guppy(&["alloc", "--params", &guppy_params()], input);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 3, "{stdout}");
    for line in &lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 8);
        for field in fields {
            let mantissa = field.split('e').next().expect("mantissa");
            let digits = mantissa.chars().filter(char::is_ascii_digit).count();
            assert!(digits >= 12, "{field} has {digits} significant digits");
            field.parse::<f64>().expect("a number");
        }
    }
    // 500 N m of yaw is far beyond reach: some motor must sit on a bound.
    let last: Vec<f64> = lines[2]
        .split(',')
        .map(|f| f.parse().expect("number"))
        .collect();
    assert!(
        last.iter()
            .any(|x| (x - 64.23356).abs() < 1e-9 || (x + 49.382).abs() < 1e-9)
    );
}

#[test]
fn alloc_json_has_every_key() {
    let out = guppy(
        &["alloc", "--params", &guppy_params(), "--format", "json"],
        "0 0 -45 0 0 0\n300 0 0 0 0 80\n",
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let lines: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    assert_eq!(lines.len(), 2);
    for line in &lines {
        assert_eq!(line["thrust"].as_array().expect("thrust").len(), 8);
        assert_eq!(line["achieved"].as_array().expect("achieved").len(), 6);
        assert_eq!(line["residual"].as_array().expect("residual").len(), 6);
        assert!(line["saturated"].is_array());
        assert!(line["iterations"].as_u64().expect("iterations") >= 1);
    }
    assert!(!lines[1]["saturated"].as_array().expect("array").is_empty());
    // achieved + residual = desired.
    let fz = lines[0]["achieved"][2].as_f64().expect("number")
        + lines[0]["residual"][2].as_f64().expect("number");
    assert!((fz + 45.0).abs() < 1e-9);
}

#[test]
fn alloc_stops_at_a_malformed_line_after_writing_the_earlier_ones() {
    let input = "1 0 0 0 0 0\n2 0 0 0 0 0\n# fine\n3 0 0 zero 0 0\n4 0 0 0 0 0\n";
    let out = guppy(&["alloc", "--params", &guppy_params()], input);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(text(&out.stdout).lines().count(), 2);
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("line 4") && stderr.contains("'zero' is not a number"),
        "{stderr}"
    );
}

#[test]
fn missing_params_file_is_a_clear_error() {
    let out = guppy(&["check", "--params", "/nonexistent/guppy.yaml"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("/nonexistent/guppy.yaml"));
}

#[test]
fn replay_writes_every_term_and_stops_at_a_bad_line() {
    let line = |t: f64, vx: f64| {
        format!(
            "{{\"t\": {t}, \"cmd_vel\": [{vx}, 0, 0, 0, 0, 0], \"position\": [0, 0, -1], \
             \"orientation\": [0, 0, 0, 1], \"twist\": [0.1, 0, 0, 0, 0, 0]}}\n"
        )
    };
    let mut input = line(0.0, 0.0) + &line(0.001, 0.5);
    input += "{\"t\": 0.002, \"cmd_vel\": [0, 0, 0, 0, 0, 0], \"position\": [0, 0, -1], \
              \"orientation\": [0, 0, 0, 1], \"twist\": [0, 0, 0, 0, 0, 0], \"enabled\": false}\n";
    let good = guppy(&["replay", "--params", &guppy_params()], &input);
    assert!(good.status.success(), "{}", text(&good.stderr));
    let lines: Vec<serde_json::Value> = text(&good.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    assert_eq!(lines.len(), 3);
    for key in [
        "wrench",
        "velocity",
        "drag",
        "restoring",
        "hold",
        "achieved",
        "locked",
    ] {
        assert_eq!(lines[0][key].as_array().expect(key).len(), 6, "{key}");
    }
    assert_eq!(lines[0]["thrust"].as_array().expect("thrust").len(), 8);
    assert_eq!(lines[0]["throttle"].as_array().expect("throttle").len(), 8);
    assert!(lines[0]["fault"].is_null());
    // Guppy is buoyant: the restoring term pushes down.
    assert!(lines[0]["restoring"][2].as_f64().expect("Fz") < -40.0);
    // Surge commanded on the second line: x no longer locked.
    assert_eq!(lines[1]["locked"][0], false);
    assert!(
        lines[2]["thrust"]
            .as_array()
            .expect("thrust")
            .iter()
            .all(|t| t == 0.0)
    );

    let bad = input + "{\"t\": 0.003, \"cmd_vel\": [0, 0, 0]}\n";
    let out = guppy(&["replay", "--params", &guppy_params()], &bad);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(text(&out.stdout).lines().count(), 3);
    assert!(
        text(&out.stderr).contains("line 4"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn excite_dry_run_prints_the_sequence_from_the_params_file() {
    let params = guppy_params();
    let out = guppy(
        &[
            "excite",
            "--params",
            &params,
            "--axes",
            "surge,yaw",
            "--dry-run",
        ],
        "",
    );
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    // Surge: 40 % of the terminal speed sqrt(2 x 160.677 / (1000 x 1.0 x 0.2)) = 0.507 m/s,
    // capped at 0.4 m/s; yaw 0.3 rad/s.
    // Per axis 3 s rest, 4 x (4 s step + 3 s rest), a 20 s chirp and a 3 s rest: 54 s.
    for expected in [
        "excitation: 108.0 s",
        "surge    4.0 s  step +0.200",
        "surge    4.0 s  step -0.400",
        "surge   20.0 s  chirp 0.400, 0.2 to 1.5 Hz",
        "yaw      4.0 s  step +0.300",
        // The run's shaping: Guppy's largest pure surge force over its 53.8 kg total mass.
        "ros2 param set /control_chassis velocity_acceleration_limit \"[2.987, ",
        "ros2 param set /control_chassis velocity_jerk_limit \"[2.000, 2.000, 2.000, 4.000,",
    ] {
        assert!(stderr.contains(expected), "{expected:?} in\n{stderr}");
    }
    assert!(!stderr.contains("sway"), "{stderr}");
}

#[test]
fn excite_refuses_what_the_vehicle_must_not_do() {
    let params = guppy_params();
    for (args, needle) in [
        (
            vec!["--amplitude", "surge=5"],
            "surge amplitude 5 m/s: more than the limit",
        ),
        (vec!["--amplitude", "fast"], "\"fast\" is not a number"),
        (vec!["--amplitude", "spin=0.1"], "unknown axis \"spin\""),
        (vec!["--axes", "spin"], "unknown axis \"spin\""),
        (vec!["--amplitude", "yaw=0.1"], "pose_lock_deadband"),
        (
            vec!["--axes", "surge", "--step-s", "20"],
            "surge would travel up to",
        ),
        (vec!["--duration", "100"], "more than the limit of 100 s"),
        (vec!["--duration", "nan"], "duration_s"),
        (vec!["--chirp-s=-1"], "chirp_s -1"),
    ] {
        let mut all = vec!["excite", "--params", &params, "--dry-run"];
        all.extend(args.iter().copied());
        let out = guppy(&all, "");
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {needle:?} in {stderr}");
    }
}

/// config/guppy.yaml with `pid_gains_vel_linear` replaced by `gains`, in a temporary file.
fn guppy_params_with_velocity_gains(gains: &str, tag: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo_file("config/guppy.yaml")).expect("shipped params");
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("pid_gains_vel_linear:"))
        .expect("the shipped file sets pid_gains_vel_linear");
    let changed = text.replace(line, &format!("    pid_gains_vel_linear: {gains}"));
    let path = std::env::temp_dir().join(format!(
        "guppy-check-margins-{tag}-{}.yaml",
        std::process::id()
    ));
    std::fs::write(&path, changed).expect("write params");
    path
}

/// The sway velocity loop under P control, by hand: config/sim/guppy.yaml's sway has no
/// linear damping, 35 + 21.06 = 56.06 kg, a 0.1 s thruster lag and a dead time of 45.5 ms
/// (20 ms latency plus half of the 50 Hz odometry, 1 kHz control, 100 Hz CAN and 50 Hz PWM
/// periods). L = Kp e^(-s tau) / (M s (T s + 1)): |L| = 1 where
/// M^2 w^2 (1 + T^2 w^2) = Kp^2, the phase margin is 90 deg - atan(T w) - w tau there, and the
/// gain margin is -20 log10 |L| where atan(T w) + w tau = 90 deg.
fn sway_margins_by_hand(kp: f64) -> (f64, f64) {
    let (m, t, tau) = (56.06_f64, 0.1_f64, 0.0455_f64);
    let w2 = (-1.0 + (1.0 + 4.0 * t * t * kp * kp / (m * m)).sqrt()) / (2.0 * t * t);
    let wc = w2.sqrt();
    let pm = 90.0 - (t * wc).atan().to_degrees() - (wc * tau).to_degrees();
    let (mut lo, mut hi) = (1e-3, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (t * mid).atan() + mid * tau < std::f64::consts::FRAC_PI_2 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let gain = kp / (m * lo * (1.0 + t * t * lo * lo).sqrt());
    (pm, -20.0 * gain.log10())
}

/// The printed figure after `what` on the `axis` row ("velocity" or "hold": "PM deg at ... ,
/// GM dB").
fn printed_margins(stdout: &str, axis: &str, what: &str) -> (f64, f64) {
    let row = stdout
        .lines()
        .find(|l| l.trim_start().starts_with(&format!("{axis} ")) && l.contains(" velocity "))
        .unwrap_or_else(|| panic!("no {axis} margins row in\n{stdout}"));
    let after = row.split(&format!("{what} ")).nth(1).expect("loop figures");
    let numbers: Vec<f64> = after
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter_map(|w| w.parse().ok())
        .collect();
    (numbers[0], numbers[2])
}

#[test]
fn check_prints_the_loop_margins_and_warns_when_poor() {
    let gentle = guppy_params_with_velocity_gains("[200.0, 0.0, 0.0]", "gentle");
    let out = guppy(
        &[
            "check",
            "--params",
            &gentle.display().to_string(),
            "--vehicle",
            "guppy",
        ],
        "",
    );
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("Loop margins on the nominal model (config/sim/guppy.yaml)"),
        "{stdout}"
    );
    assert!(stdout.contains("dead time 45.5 ms"), "{stdout}");
    let (pm, gm) = printed_margins(&stdout, "y", "velocity");
    let (pm_hand, gm_hand) = sway_margins_by_hand(200.0);
    assert!(
        (pm - pm_hand).abs() < 0.1,
        "sway PM {pm} vs {pm_hand} by hand"
    );
    assert!(
        (gm - gm_hand).abs() < 0.1,
        "sway GM {gm} vs {gm_hand} by hand"
    );
    assert!(!stderr.contains("y velocity loop"), "{stderr}");

    // Ten times the gain: the crossover moves up into the lag and the dead time.
    let hard = guppy_params_with_velocity_gains("[2000.0, 0.0, 0.0]", "hard");
    let out = guppy(&["check", "--params", &hard.display().to_string()], "");
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{stdout}\n{stderr}");
    let (pm, gm) = printed_margins(&stdout, "y", "velocity");
    let (pm_hand, gm_hand) = sway_margins_by_hand(2000.0);
    assert!(pm_hand < 45.0, "the case is a poor one: {pm_hand}");
    assert!(
        (pm - pm_hand).abs() < 0.1 && (gm - gm_hand).abs() < 0.1,
        "{pm} {gm}"
    );
    assert!(stdout.contains("(poor)"), "{stdout}");
    assert!(stderr.contains("y velocity loop margins"), "{stderr}");
    assert!(stderr.contains("under 45 deg / 6 dB"), "{stderr}");
    for path in [gentle, hard] {
        let _ = std::fs::remove_file(path);
    }
}

/// Every command's help is plain text: no rustdoc links or markup (`[`...`]`), and the top
/// level names what the program is.
#[test]
fn help_texts_are_plain() {
    let top = guppy(&["--help"], "");
    assert!(top.status.success());
    assert!(
        text(&top.stdout).contains("underwater vehicles"),
        "{}",
        text(&top.stdout)
    );
    let commands: [&[&str]; 18] = [
        &["check"],
        &["alloc"],
        &["replay"],
        &["bench"],
        &["bench", "alloc"],
        &["bench", "tick"],
        &["bench", "sim"],
        &["bench", "loop"],
        &["bench", "latency"],
        &["bench", "workload"],
        &["t200"],
        &["sim"],
        &["analyze"],
        &["identify"],
        &["tune"],
        &["node"],
        &["sim-node"],
        &["excite"],
    ];
    for command in commands {
        let out = guppy(&[command, &["--help"]].concat(), "");
        let help = text(&out.stdout);
        assert!(out.status.success(), "{command:?}: {}", text(&out.stderr));
        assert!(
            !help.contains("[`"),
            "{command:?} help has rustdoc markup:\n{help}"
        );
    }
}
