//! `guppy sim` as a user runs it: open-loop runs checked against hand-derived solutions, bad
//! input, and the benchmark's output.

use std::process::Output;

mod common;
use common::{guppy, text};

/// Parses the output CSV into rows of 14 numbers, checking the header.
fn states(out: &Output) -> Vec<[f64; 14]> {
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let mut lines = stdout.lines();
    assert_eq!(lines.next(), Some("t,x,y,z,qx,qy,qz,qw,u,v,w,p,q,r"));
    lines
        .map(|line| {
            let values: Vec<f64> = line
                .split(',')
                .map(|field| field.parse().expect("number"))
                .collect();
            values.try_into().expect("14 columns")
        })
        .collect()
}

/// Speed and distance from rest under M u' = F - a u - b u^2 (F > 0), by hand:
/// with u1 > 0 > u2 the roots of b u^2 + a u - F, K = u1 / u2, lambda = b (u1 - u2) / M and
/// E = exp(-lambda t): u(t) = u1 (1 - E) / (1 - K E) and
/// x(t) = u1 [t - (1 - K) / (K lambda) ln((1 - K E) / (1 - K))].
fn from_rest(mass: f64, a: f64, b: f64, force: f64, t: f64) -> (f64, f64) {
    let root = (a * a + 4.0 * b * force).sqrt();
    let (u1, u2) = ((-a + root) / (2.0 * b), (-a - root) / (2.0 * b));
    let k = u1 / u2;
    let lambda = b * (u1 - u2) / mass;
    let e = (-lambda * t).exp();
    let u = u1 * (1.0 - e) / (1.0 - k * e);
    let x = u1 * (t - (1.0 - k) / (k * lambda) * ((1.0 - k * e) / (1.0 - k)).ln());
    (x, u)
}

/// Guppy (config/sim/guppy.yaml): m = 35 kg, X_u_dot = 18.81 kg, X_u = 28.23, X_u|u| = 290.5;
/// B - W = 9.81 (1000 x 0.03963 - 35) = 45.4203 N upward.
/// Horizontals m0, m1 at +20 N, m2, m3 at -20 N: Fx = 4 x 20 / sqrt 2 = 56.5685 N, no sway,
/// roll or yaw (symmetric), but a pitch torque r_z Fx = -0.0191 x 56.5685 = -1.08046 N m
/// (they sit 1.91 cm below the CG). The verticals (thrust along -z) cancel the net buoyancy,
/// (B - W) / 4 each, and the front/rear pair m4/m6 (x = +-0.29 m, +0.29 N m of pitch per N)
/// is split by delta = 1.08046 / 0.29 = 3.72573 N to cancel the pitch torque. So the motion is
/// pure surge: (m + X_u_dot) u' = Fx - X_u u - X_u|u| u^2, and everything else stays zero.
#[test]
fn open_loop_pure_surge_matches_the_hand_solution() {
    let net_buoyancy = 9.81 * (1000.0 * 0.03963 - 35.0);
    let fx = 4.0 * 20.0 * std::f64::consts::FRAC_1_SQRT_2;
    let delta = 0.0191 * fx / 0.29;
    let quarter = net_buoyancy / 4.0;
    let forces = [
        20.0,
        20.0,
        -20.0,
        -20.0,
        quarter + delta / 2.0,
        quarter,
        quarter - delta / 2.0,
        quarter,
    ];
    let mut csv = String::from("t,f0,f1,f2,f3,f4,f5,f6,f7\n");
    // Irregular times, not multiples of the 1 ms step; the last row's forces are not used.
    let times: Vec<f64> = (0..40).map(|i| f64::from(i) * 0.2537).collect();
    for t in &times {
        let row: Vec<String> = std::iter::once(format!("{t:?}"))
            .chain(forces.iter().map(|f| format!("{f:?}")))
            .collect();
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    let dir = std::env::temp_dir().join(format!("guppy-sim-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("surge.csv");
    std::fs::write(&path, &csv).expect("write input");
    let out = guppy(
        &[
            "sim",
            "--vehicle",
            "guppy",
            "--open-loop",
            path.to_str().expect("utf-8"),
        ],
        "",
    );
    let rows = states(&out);
    assert_eq!(rows.len(), times.len());
    for (row, t) in rows.iter().zip(&times) {
        assert_eq!(row[0], *t);
        let (x, u) = from_rest(35.0 + 18.81, 28.23, 290.5, fx, *t);
        assert!((row[1] - x).abs() < 1e-9, "t {t}: x {} != {x}", row[1]);
        assert!((row[8] - u).abs() < 1e-9, "t {t}: u {} != {u}", row[8]);
        for (column, name) in [(2, "y"), (3, "z"), (4, "qx"), (5, "qy"), (6, "qz")] {
            assert!(row[column].abs() < 1e-9, "t {t}: {name} = {}", row[column]);
        }
        assert!((row[7] - 1.0).abs() < 1e-12, "qw {}", row[7]);
        for (column, value) in row.iter().enumerate().skip(9) {
            assert!(value.abs() < 1e-9, "t {t}: column {column} = {value}");
        }
    }
    // It got somewhere: about 0.39 m/s terminal speed.
    assert!(rows[rows.len() - 1][8] > 0.38);
    std::fs::remove_dir_all(&dir).ok();
}

/// No forces: Guppy, 45.4 N positively buoyant, rises in pure heave:
/// (m + Z_w_dot) w' = (B - W) - Z_w w - Z_w|w| w^2 with 35 + 55.25 kg, 67.99, 391.5; the CB
/// is straight above the CG, so no torque. Forces before the first row are zero too.
#[test]
fn open_loop_release_rises_as_the_heave_equation_says() {
    let csv = "t,f0,f1,f2,f3,f4,f5,f6,f7\n0.5,0,0,0,0,0,0,0,0\n1,0,0,0,0,0,0,0,0\n\n# a comment\n3.0,0,0,0,0,0,0,0,0\n";
    let rows = states(&guppy(&["sim", "--open-loop", "-"], csv));
    assert_eq!(rows.len(), 3);
    let net = 9.81 * (1000.0 * 0.03963 - 35.0);
    for row in &rows {
        let (z, w) = from_rest(35.0 + 55.25, 67.99, 391.5, net, row[0]);
        assert!(
            (row[3] - z).abs() < 1e-9,
            "t {}: z {} != {z}",
            row[0],
            row[3]
        );
        assert!(
            (row[10] - w).abs() < 1e-9,
            "t {}: w {} != {w}",
            row[0],
            row[10]
        );
        assert!(row[1].abs() < 1e-12 && row[8].abs() < 1e-12);
    }
}

#[test]
fn open_loop_bad_input_names_the_line_and_exits_2() {
    let header = "t,f0,f1,f2,f3,f4,f5,f6,f7\n";
    let row = |t: &str| format!("{t},0,0,0,0,0,0,0,0\n");
    let cases = [
        (
            "t,f0,f1\n0,1,2\n".to_owned(),
            "line 1",
            "expected t,f0,f1,f2,f3,f4,f5,f6,f7",
        ),
        (
            format!("{header}{}# x\n0.2,0,0,abc,0,0,0,0,0\n", row("0")),
            "line 4",
            "'abc' is not a number",
        ),
        (
            format!("{header}{}{}", row("1"), row("0.5")),
            "line 3",
            "not after",
        ),
        (
            format!("{header}{}0.2,0,0\n", row("0")),
            "line 3",
            "3 fields, expected 9",
        ),
        (format!("{header}{}", row("-1")), "line 2", "negative"),
        (format!("{header}{}", row("inf")), "line 2", "not a finite"),
        (header.to_owned(), "line 1", "no data rows"),
        (String::new(), "line 1", "empty"),
    ];
    for (input, line, reason) in cases {
        let out = guppy(&["sim", "--vehicle", "guppy", "--open-loop", "-"], &input);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{input:?}: {stderr}");
        assert!(
            stderr.contains(line) && stderr.contains(reason),
            "{input:?}: {stderr}"
        );
        assert!(out.stdout.is_empty());
    }
    let missing = guppy(&["sim", "--open-loop", "/nonexistent/forces.csv"], "");
    assert_eq!(missing.status.code(), Some(2));
    assert!(text(&missing.stderr).contains("/nonexistent/forces.csv"));
}

/// The BlueROV2 Heavy's verticals thrust up (phi 90): equal forces on m4..m7 give pure heave.
#[test]
fn open_loop_bluerov2_verticals_push_straight_up() {
    let csv = "t,f0,f1,f2,f3,f4,f5,f6,f7\n0,0,0,0,0,5,5,5,5\n2,0,0,0,0,5,5,5,5\n";
    let rows = states(&guppy(
        &["sim", "--vehicle", "bluerov2-heavy", "--open-loop", "-"],
        csv,
    ));
    let last = rows[1];
    assert!(last[3] > 0.1 && last[10] > 0.0, "{last:?}");
    for column in [1, 2, 4, 5, 6, 8, 9, 11, 12, 13] {
        assert!(
            last[column].abs() < 1e-9,
            "column {column}: {}",
            last[column]
        );
    }
}

#[test]
fn bench_reports_each_vehicle() {
    let out = guppy(&["bench", "sim", "--seconds", "1"], "");
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(stdout.contains("x_real_time"), "{stdout}");
    assert!(
        stdout.contains("guppy") && stdout.contains("bluerov2-heavy"),
        "{stdout}"
    );
}
