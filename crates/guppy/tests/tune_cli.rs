//! `guppy tune` end to end: from the Guppy team's own gains (velocity P 20000 / 1000, pose
//! [300, 0, 12] / [100, 0, 10], which fail most scenarios) in a copy of config/guppy.yaml, on
//! the built-in Guppy model (config/sim/guppy.yaml), a small search writes a file on which
//! `guppy sim` passes every scenario, and which differs from the input only on the tuned lines
//! (their comments kept); and its input errors.

use std::collections::BTreeSet;
use std::path::Path;

mod common;
use common::{assert_input_error, guppy, path, repo_file, scratch_dir, text};

/// The team's gains: velocity P only, pose P and D.
const TEAM_GAINS: [(&str, &str); 4] = [
    ("pid_gains_vel_linear", "[20000.0, 0.0, 0.0]"),
    ("pid_gains_vel_angular", "[1000.0, 0.0, 0.0]"),
    ("pid_gains_pose_linear", "[300.0, 0.0, 12.0]"),
    ("pid_gains_pose_angular", "[100.0, 0.0, 10.0]"),
];

/// config/guppy.yaml with the team's gains on the four PID lines (comments kept).
fn team_params() -> String {
    let text = std::fs::read_to_string(repo_file("config/guppy.yaml")).expect("params");
    let mut replaced = 0;
    let mut out = String::new();
    for line in text.lines() {
        let (key, rest) = line.trim_start().split_once(':').unwrap_or(("", ""));
        let indent = &line[..line.len() - line.trim_start().len()];
        let new = match TEAM_GAINS.iter().find(|(name, _)| *name == key) {
            Some((_, gains)) => {
                replaced += 1;
                let comment = rest
                    .find('#')
                    .map_or(String::new(), |k| format!("  {}", &rest[k..]));
                format!("{indent}{key}: {gains}{comment}")
            }
            None => line.to_owned(),
        };
        out.push_str(&new);
        out.push('\n');
    }
    assert_eq!(replaced, 4, "{out}");
    out
}

/// The parameter a params-file line sets, if it sets one.
fn key(line: &str) -> Option<&str> {
    let (key, _) = line.trim_start().split_once(':')?;
    (!key.starts_with('#')).then_some(key)
}

fn comment(line: &str) -> Option<&str> {
    line.find('#').map(|k| &line[k..])
}

#[test]
fn tune_from_the_team_gains_makes_every_scenario_pass() {
    let dir = scratch_dir("tune-cli", "team");
    let (input, tuned) = (path(&dir, "team.yaml"), path(&dir, "tuned.yaml"));
    std::fs::write(&input, team_params()).expect("write");
    let report = path(&dir, "report");
    let before = guppy(&["sim", "--params", &input, "--report", &report], "");
    assert_eq!(before.status.code(), Some(1), "the team's gains fail");

    let args = [
        "tune",
        "--vehicle",
        "guppy",
        "--params",
        &input,
        "--out",
        &tuned,
    ];
    let out = guppy(
        &[
            &args[..],
            &["--single-model", "--seeds", "1", "--budget", "150"],
        ]
        .concat(),
        "",
    );
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stderr.contains("  1 start"), "{stderr}");
    for metric in ["surge_overshoot_pct", "resumed_rms_position_error_m"] {
        assert!(
            stdout.contains(metric),
            "the table names {metric}: {stdout}"
        );
    }

    // The written file, run by the simulator itself.
    let after = guppy(&["sim", "--params", &tuned, "--report", &report], "");
    assert_eq!(after.status.code(), Some(0), "{}", text(&after.stdout));

    // Only the tuned lines differ, each keeping its comment, and the gains came down.
    let (old, new) = (
        team_params(),
        std::fs::read_to_string(&tuned).expect("tuned"),
    );
    let (old, new): (Vec<&str>, Vec<&str>) = (old.lines().collect(), new.lines().collect());
    assert_eq!(old.len(), new.len());
    let mut changed = BTreeSet::new();
    for (a, b) in old.iter().zip(&new).filter(|(a, b)| a != b) {
        assert_eq!(key(a), key(b), "{a} / {b}");
        assert_eq!(comment(a), comment(b), "{a} / {b}");
        changed.insert(key(a).expect("a parameter line").to_owned());
    }
    assert!(changed.contains("pid_gains_vel_linear"), "{changed:?}");
    for name in &changed {
        assert!(
            stdout.contains(&format!("{name} (line ")),
            "{name}: {stdout}"
        );
    }
    let loaded = guppy_config::load_params_file(&tuned, "control_chassis").expect("reads");
    assert!(
        loaded.params.pid_gains_vel_linear.p < 5000.0,
        "{:?}",
        loaded.params
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_tune_arguments_are_input_errors() {
    let dir = scratch_dir("tune-cli", "bad");
    let params = repo_file("config/guppy.yaml");
    let out_file = path(&dir, "out.yaml");
    let missing = path(&dir, "missing.yaml");
    // A hard link to the params file is the params file; a missing directory takes nothing.
    let linked = path(&dir, "linked.yaml");
    // config/guppy.yaml is a symlink: link the file it names, not the link.
    let target = std::fs::canonicalize(&params).expect("the params file resolves");
    std::fs::hard_link(target, &linked).expect("hard link");
    let nowhere = path(&dir, "no-such-dir/out.yaml");
    // A gain the search may change given by an alias: refused before the search.
    let aliased = path(&dir, "aliased.yaml");
    let shipped = std::fs::read_to_string(&params).expect("params");
    let gains = shipped
        .lines()
        .find(|l| l.trim_start().starts_with("pid_gains_pose_angular:"))
        .expect("the pose gains");
    let with_alias = format!(
        "other:\n  ros__parameters:\n    g: &g [16.0, 8.0, 0.0]\n{}",
        shipped.replace(gains, "    pid_gains_pose_angular: *g")
    );
    std::fs::write(&aliased, with_alias).expect("write");
    let cases: [(&[&str], &str); 8] = [
        (
            &["--params", &params, "--out", &params],
            "is the same file as the input",
        ),
        (
            &["--params", &linked, "--out", &params],
            "is the same file as the input",
        ),
        (&["--params", &params, "--out", &nowhere], "cannot write in"),
        (
            &["--params", &params, "--out", &out_file, "--seeds", "0"],
            "--seeds 0",
        ),
        (
            &["--params", &params, "--out", &out_file, "--margin", "1.5"],
            "--margin 1.5",
        ),
        (
            &["--params", &params, "--out", &out_file, "--robust", "0"],
            "--robust 0",
        ),
        (
            &["--model", &missing, "--params", &params, "--out", &out_file],
            "missing.yaml",
        ),
        (
            &["--params", &aliased, "--out", &out_file],
            "the value of `pid_gains_pose_angular` cannot be replaced in place: it is an alias",
        ),
    ];
    for (args, expected) in cases {
        let out = guppy(&[&["tune"][..], args].concat(), "");
        assert_input_error(&out, &format!("{args:?}"), expected);
        assert!(!Path::new(&out_file).exists(), "nothing written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// With --robust N the search runs on the model and N perturbed models: a short search from
/// the shipped gains keeps every scenario passing and reports the set's pass fraction before
/// and after (the shipped gains pass both of the first two models of seed 0's set).
#[test]
fn the_robust_objective_reports_the_set() {
    let dir = scratch_dir("tune-cli", "robust");
    let params = repo_file("config/guppy.yaml");
    let out_file = path(&dir, "tuned.yaml");
    let args = [
        "tune", "--params", &params, "--out", &out_file, "--robust", "2", "--seeds", "1", "--seed",
        "0", "--budget", "3",
    ];
    let out = guppy(&args, "");
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stdout.contains("robustness: 100 % of 2 models pass every scenario before, 100 % after"),
        "{stdout}"
    );
    // The set's table: per metric the worst case and the pass share before and after.
    assert!(stdout.contains("set: scenario"), "{stdout}");
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("hold ") && l.contains("100.0")),
        "{stdout}"
    );
    assert!(stderr.contains("the robustness set's spreads"), "{stderr}");
    assert!(Path::new(&out_file).is_file(), "the tuned file");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A model with `guppy identify`'s uncertainty file beside it: the set is drawn from it (the
/// search says so), and a broken one is an input error naming the figure.
#[test]
fn the_set_is_drawn_from_the_uncertainty_beside_the_model() {
    let dir = scratch_dir("tune-cli", "sigma");
    let params = repo_file("config/guppy.yaml");
    let model = path(&dir, "pool.yaml");
    std::fs::copy(repo_file("config/sim/guppy.yaml"), &model).expect("copy");
    let sigma = path(&dir, "pool.uncertainty.json");
    let figure = |sigma: f64| {
        format!(
            r#"{{"figures": [{{"name": "inertia_p", "unit": "kg m^2", "value": 2.0,
                "sigma": {sigma}, "fitted": true}}]}}"#
        )
    };
    std::fs::write(&sigma, figure(0.05)).expect("write");
    let out_file = path(&dir, "tuned.yaml");
    let args = [
        "tune", "--model", &model, "--params", &params, "--out", &out_file, "--robust", "1",
        "--seeds", "1", "--budget", "1",
    ];
    let out = guppy(&args, "");
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("spreads from"), "{stderr}");
    assert!(stderr.contains("pool.uncertainty.json"), "{stderr}");
    std::fs::write(&sigma, figure(-1.0)).expect("write");
    assert_input_error(&guppy(&args, ""), "a negative sigma", "inertia_p");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `text` with every one-line flow list of a parameter (`    name: [a, b]  # c`) written as a
/// block list (`    name:  # c` then `    - a` lines, at the key's indentation as PyYAML's
/// default dump writes them), with `ending` as every line's end.
fn block_style(text: &str, ending: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let indent = &line[..line.len() - line.trim_start().len()];
        let list = line
            .split_once(": [")
            .and_then(|(key, rest)| rest.split_once(']').map(|(items, tail)| (key, items, tail)));
        match list {
            Some((key, items, tail)) if !indent.is_empty() && !items.trim().is_empty() => {
                out.push_str(&format!("{key}:{tail}{ending}"));
                for item in items.split(',') {
                    out.push_str(&format!("{indent}- {}{ending}", item.trim()));
                }
            }
            _ => out.push_str(&format!("{line}{ending}")),
        }
    }
    out
}

/// A params file whose lists are block lists, with CRLF line ends: `guppy tune` takes it,
/// replaces only the tuned items and keeps every other byte, CRLF included; the written file
/// reads back with the values the command prints for `ros2 param set`.
#[test]
fn tune_rewrites_block_lists_in_a_crlf_file() {
    let dir = scratch_dir("tune-cli", "block");
    let (input, tuned) = (path(&dir, "block.yaml"), path(&dir, "tuned.yaml"));
    let block = block_style(&team_params(), "\r\n");
    assert!(
        block.contains("    pid_gains_vel_linear:  # N per m/s of body velocity error\r\n    - 20000.0\r\n    - 0.0\r\n"),
        "{block}"
    );
    std::fs::write(&input, &block).expect("write");
    let args = [
        "tune",
        "--vehicle",
        "guppy",
        "--params",
        &input,
        "--out",
        &tuned,
        "--single-model",
        "--seeds",
        "1",
        "--budget",
        "6",
    ];
    let out = guppy(&args, "");
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    // Six evaluations may leave a scenario failing (exit 1); the file is written either way.
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{stdout}\n{stderr}"
    );
    let new = std::fs::read_to_string(&tuned).expect("the tuned file");
    assert_eq!(
        new.matches('\n').count(),
        new.matches("\r\n").count(),
        "CRLF kept"
    );
    let (old, new_lines): (Vec<&str>, Vec<&str>) =
        (block.split('\n').collect(), new.split('\n').collect());
    assert_eq!(old.len(), new_lines.len());
    let differing: Vec<(&str, &str)> = old
        .iter()
        .zip(&new_lines)
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (*a, *b))
        .collect();
    assert!(
        !differing.is_empty(),
        "the search changed something: {stdout}"
    );
    for (a, b) in &differing {
        // Only items change, each for another number on a line like its own.
        assert!(
            a.trim_start().starts_with("- ") && b.trim_start().starts_with("- "),
            "{a} / {b}"
        );
        assert_eq!(
            a.len() - a.trim_start().len(),
            b.len() - b.trim_start().len(),
            "{a} / {b}"
        );
        assert!(b.ends_with('\r'), "{b:?}");
    }

    // What the command printed for a running node is what the file now says.
    let written = guppy_config::read_param_map(&new, "control_chassis", "tuned").expect("reads");
    let loaded = guppy_config::load_params_file(&tuned, "control_chassis").expect("validates");
    let set_lines: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("ros2 param set /control_chassis "))
        .collect();
    assert!(!set_lines.is_empty(), "{stdout}");
    for line in set_lines {
        let rest = &line["ros2 param set /control_chassis ".len()..];
        let (name, value) = rest.split_once(' ').expect("name and value");
        let value = value.trim_matches('"');
        let in_file = written.get(name).expect("the file sets it").to_string();
        assert_eq!(in_file, value, "{name}");
        assert!(stdout.contains(&format!("{name} (line ")), "{stdout}");
    }
    assert!(loaded.params.pid_gains_vel_linear.p > 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// On a full file system the output is refused before the search (exit 1, nothing written),
/// not after it: a small tmpfs, filled, in a mount namespace of its own (root only; CI runs
/// as root, elsewhere the test says why it did not run).
#[test]
fn a_full_disk_is_found_before_the_search() {
    // SAFETY: getuid has no preconditions and cannot fail.
    if unsafe { libc::getuid() } != 0 {
        eprintln!("skipped: mounting a tmpfs needs root");
        return;
    }
    let dir = scratch_dir("tune-cli", "full-disk");
    let input = path(&dir, "team.yaml");
    std::fs::write(&input, team_params()).expect("write");
    let mount = dir.join("full");
    std::fs::create_dir_all(&mount).expect("mount point");
    let script = format!(
        "mount -t tmpfs -o size=64k none {m} && (head -c 1048576 /dev/zero > {m}/filler || true) \
         && exec \"$0\" tune --vehicle guppy --seeds 1 --budget 2 --params {input} \
         --out {m}/tuned.yaml",
        m = mount.display()
    );
    let out = std::process::Command::new("unshare")
        .args(["-m", "sh", "-c", &script, env!("CARGO_BIN_EXE_guppy")])
        .output()
        .expect("unshare runs");
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("no room for"), "{stderr}");
    assert!(stderr.contains("No space left on device"), "{stderr}");
    assert!(
        !stderr.contains("tuning "),
        "the search must not start: {stderr}"
    );
}
