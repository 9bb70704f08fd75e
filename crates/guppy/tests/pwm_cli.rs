//! `guppy check`'s PWM table and `guppy pwm`'s start-up errors, as a user runs them.

mod common;
use common::{assert_input_error, guppy, repo_file, scratch_dir, text};

/// config/guppy.yaml with `extra` parameter lines, written as `dir/name`.
fn params_with(dir: &std::path::Path, name: &str, extra: &str) -> String {
    let shipped = std::fs::read_to_string(repo_file("config/guppy.yaml")).expect("shipped params");
    let marker = "  ros__parameters:\n";
    assert!(shipped.contains(marker));
    let path = dir.join(name);
    std::fs::write(
        &path,
        shipped.replacen(marker, &format!("{marker}{extra}"), 1),
    )
    .expect("write");
    path.display().to_string()
}

#[test]
fn check_prints_the_pwm_table_per_motor() {
    let dir = scratch_dir("pwm-check", "table");
    let params = params_with(
        &dir,
        "pca9685.yaml",
        "    thruster_output: pca9685\n    pwm_channels: [7, 6, 5, 4, 3, 2, 1, 0]\n    \
         pwm_reversed: [1]\n",
    );
    let out = guppy(&["check", "--params", &params], "");
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{stdout}\n{stderr}");
    // The PWM names are the output's, not unknown parameters.
    assert!(!stderr.contains("unknown"), "{stderr}");
    assert!(
        stdout.contains("Thruster output: pca9685 on /dev/i2c-1 at 0x40"),
        "{stdout}"
    );
    // 25 MHz / (4096 x 50 Hz) = 122.07: prescale 121, 50.029 Hz, 122 / 25 MHz = 4.88 us.
    assert!(stdout.contains("50.029 Hz (prescale 121"), "{stdout}");
    assert!(stdout.contains("one count 4.88 us"), "{stdout}");
    let rows: Vec<&str> = stdout
        .lines()
        .skip_while(|l| !l.contains("lower bound N -> us"))
        .skip(1)
        .take(8)
        .collect();
    assert_eq!(rows.len(), 8, "{stdout}");
    // Motor 0 on channel 7: its lower bound -49.382 N is the curve's full reverse, 1100 us,
    // 1100 x 25e6 / 122e6 = 225.4 -> 225 counts; neutral 1500 us is 307.4 -> 307.
    let m0: Vec<&str> = rows[0].split_whitespace().collect();
    assert_eq!(&m0[..3], ["0", "7", "normal"], "{stdout}");
    assert!(rows[0].contains("-49.38 -> 1100.0 ( 225)"), "{stdout}");
    assert!(rows[0].contains("1500 (307)"), "{stdout}");
    // Motor 1, reversed on channel 6: full reverse thrust is the longest pulse, 1900 us,
    // 389.3 -> 389 counts.
    let m1: Vec<&str> = rows[1].split_whitespace().collect();
    assert_eq!(&m1[..3], ["1", "6", "reversed"], "{stdout}");
    assert!(rows[1].contains("-49.38 -> 1900.0 ( 389)"), "{stdout}");
}

#[test]
fn check_refuses_bad_pwm_settings() {
    let dir = scratch_dir("pwm-check", "bad");
    for (name, extra, expected) in [
        (
            "twice.yaml",
            "    pwm_channels: [0, 1, 2, 3, 4, 5, 6, 3]\n",
            "pwm_channels = 3 (motor 7)",
        ),
        (
            "sixteen.yaml",
            "    pwm_channels: [0, 1, 2, 3, 4, 5, 6, 16]\n",
            "pwm_channels",
        ),
        ("short.yaml", "    pwm_min_us: 450.0\n", "pwm_min_us"),
        ("long.yaml", "    pwm_max_us: 2600.0\n", "pwm_max_us"),
        (
            "period.yaml",
            "    pwm_frequency_hz: 400.0\n    pwm_max_us: 2500.0\n",
            "period 2457.6 us",
        ),
    ] {
        let params = params_with(&dir, name, extra);
        let out = guppy(&["check", "--params", &params], "");
        assert_input_error(&out, name, expected);
    }
}

#[test]
fn pwm_refuses_a_missing_bus_and_bad_settings() {
    let out = guppy(&["pwm", "--i2c", "/dev/i2c-does-not-exist"], "");
    assert_input_error(
        &out,
        "missing bus",
        "cannot open I2C bus /dev/i2c-does-not-exist",
    );
    let out = guppy(&["pwm", "--i2c", "/dev/null"], "");
    assert_input_error(&out, "not an adapter", "/dev/null");
    let out = guppy(&["pwm", "--i2c", "/dev/null", "--motors", "17"], "");
    assert_input_error(&out, "17 motors", "--motors 17");
    let out = guppy(&["pwm", "--i2c", "/dev/null", "--address", "0x80"], "");
    assert_input_error(&out, "address", "0x80");
    let dir = scratch_dir("pwm-cli", "params");
    let params = params_with(&dir, "bad.yaml", "    pwm_reversed: [8]\n");
    let out = guppy(&["pwm", "--i2c", "/dev/null", "--params", &params], "");
    assert_input_error(&out, "bad params", "pwm_reversed");
}
