//! The excitation sequence: bounds, coverage of every axis, zero at the end, and the errors.

#[path = "../../guppy-control/tests/common/mod.rs"]
mod common;

use guppy_control::params::ChassisControllerParams;
use guppy_control::shaping::{Shaper, axis_limits};
use guppy_design::excitation::{
    AXIS_LABELS, Excitation, ExcitationError, ExcitationLimits, ExcitationSettings, SegmentKind,
    identification_params,
};
use nalgebra::Vector6;

fn guppy() -> (ExcitationSettings, ExcitationLimits) {
    let mut params = common::guppy_params();
    params.drag_coefficients = Vector6::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0);
    params.drag_areas = Vector6::new(0.4, 0.6, 0.55, 1.0, 1.0, 1.0);
    let limits = ExcitationLimits::for_vehicle(&params);
    (ExcitationSettings::for_vehicle(&limits), limits)
}

/// Every 5 ms over the sequence and 5 s beyond.
fn times(excitation: &Excitation) -> impl Iterator<Item = f64> {
    let n = ((excitation.duration_s() + 5.0) / 0.005) as usize;
    (0..=n).map(|i| i as f64 * 0.005)
}

#[test]
fn limits_follow_the_vehicle() {
    let (settings, limits) = guppy();
    // Surge: 160.7 N against 1/2 1000 * 1.0 * 0.4 v^2 gives 0.896 m/s; 80 % of it.
    assert!((limits.amplitude[0] - 0.8 * (2.0f64 * 160.677 / 400.0).sqrt()).abs() < 1e-3);
    // Angular axes have no drag data here: the fixed 1 rad/s.
    assert_eq!(limits.amplitude[5], 1.0);
    assert!(
        settings.axes.iter().all(|&on| on),
        "every axis can be pushed"
    );
    for (k, label) in AXIS_LABELS.iter().enumerate() {
        assert!(settings.amplitude[k] <= limits.amplitude[k]);
        assert!(0.5 * settings.amplitude[k] >= limits.deadband[k], "{label}");
    }
}

#[test]
fn an_axis_without_a_pure_wrench_is_left_out_and_refused() {
    let mut params = common::guppy_params();
    // Without the four vertical thrusters nothing pushes along heave, roll or pitch (nor along
    // surge or sway: the horizontals sit below the CM and pitch or roll the vehicle); yaw is
    // left.
    params.disabled_motors = vec![4, 5, 6, 7];
    let limits = ExcitationLimits::for_vehicle(&params);
    let mut settings = ExcitationSettings::for_vehicle(&limits);
    assert_eq!(settings.axes, [false, false, false, false, false, true]);
    Excitation::new(&settings, &limits).expect("yaw plays");
    settings.axes[2] = true;
    settings.amplitude[2] = 0.2;
    let error = Excitation::new(&settings, &limits).expect_err("heave refused");
    assert!(
        matches!(error, ExcitationError::Amplitude { axis: "heave", .. }),
        "{error}"
    );
    assert!(error.to_string().contains("cannot push"), "{error}");
}

#[test]
fn the_command_stays_within_every_amplitude_and_one_axis_at_a_time() {
    let (settings, limits) = guppy();
    let excitation = Excitation::new(&settings, &limits).expect("defaults are valid");
    for t in times(&excitation) {
        let command = excitation.command(t);
        assert!(command.iter().all(|v| v.is_finite()), "t = {t}");
        for k in 0..6 {
            assert!(
                command[k].abs() <= settings.amplitude[k] + 1e-12,
                "{} at t = {t}: {}",
                AXIS_LABELS[k],
                command[k]
            );
        }
        assert!(
            command.iter().filter(|v| **v != 0.0).count() <= 1,
            "t = {t}"
        );
    }
    for k in 0..6 {
        assert!(excitation.excursion()[k] <= limits.excursion[k]);
    }
}

#[test]
fn every_selected_axis_reaches_its_amplitude_both_ways_and_chirps() {
    let (settings, limits) = guppy();
    let excitation = Excitation::new(&settings, &limits).expect("valid");
    for (k, label) in AXIS_LABELS.iter().enumerate() {
        let values: Vec<f64> = times(&excitation)
            .map(|t| excitation.command(t)[k])
            .collect();
        let a = settings.amplitude[k];
        let top = values.iter().copied().fold(f64::MIN, f64::max);
        let bottom = values.iter().copied().fold(f64::MAX, f64::min);
        assert_eq!((top, bottom), (a, -a), "{label}");
        let chirps = excitation
            .segments()
            .iter()
            .filter(|s| s.axis == k && matches!(s.kind, SegmentKind::Chirp { .. }))
            .count();
        assert_eq!(chirps, 1, "{label}");
    }
}

#[test]
fn only_the_selected_axes_move() {
    let (mut settings, limits) = guppy();
    settings
        .select_axes(&["yaw", "surge"])
        .expect("known names");
    let excitation = Excitation::new(&settings, &limits).expect("valid");
    let mut moved = [false; 6];
    for t in times(&excitation) {
        let command = excitation.command(t);
        for k in 0..6 {
            moved[k] |= command[k] != 0.0;
        }
    }
    assert_eq!(moved, [true, false, false, false, false, true]);
    let error = settings
        .select_axes(&["surge", "spin"])
        .expect_err("unknown");
    assert_eq!(
        error,
        ExcitationError::UnknownAxis {
            name: "spin".to_owned()
        }
    );
}

#[test]
fn it_is_zero_before_the_start_at_the_end_and_after() {
    let (settings, limits) = guppy();
    let excitation = Excitation::new(&settings, &limits).expect("valid");
    let end = excitation.duration_s();
    let last = excitation.segments().last().expect("segments");
    assert!(
        end >= last.start_s + last.duration_s + 1.0,
        "a rest ends it"
    );
    for t in [
        -1.0,
        -1e-9,
        0.0,
        end - 0.999,
        end - 1e-9,
        end,
        end + 1.0,
        1e12,
    ] {
        assert_eq!(excitation.command(t), Vector6::zeros(), "t = {t}");
    }
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(excitation.command(t), Vector6::zeros(), "t = {t}");
    }
    // The chirp ends at zero too (its ramp), so the last command before the rest is small.
    let chirp_end = last.start_s + last.duration_s;
    assert!(excitation.command(chirp_end - 1e-3).norm() < 1e-4);
}

#[test]
fn bad_settings_name_what_is_wrong() {
    let (settings, limits) = guppy();
    let check = |change: &dyn Fn(&mut ExcitationSettings), needle: &str| {
        let mut s = settings;
        change(&mut s);
        let error = Excitation::new(&s, &limits).expect_err(needle);
        assert!(error.to_string().contains(needle), "{needle:?} in {error}");
    };
    check(&|s| s.axes = [false; 6], "no axis");
    check(&|s| s.amplitude[0] = f64::NAN, "surge amplitude NaN");
    check(&|s| s.amplitude[1] = -0.1, "sway amplitude -0.1");
    check(&|s| s.amplitude[0] = 5.0, "more than the limit");
    check(&|s| s.amplitude[5] = 0.15, "pose_lock_deadband");
    check(&|s| s.step_s[2] = 0.0, "step_s of heave");
    check(&|s| s.step_s[2] = f64::INFINITY, "step_s of heave inf");
    check(&|s| s.rest_s = -1.0, "rest_s -1");
    check(&|s| s.chirp_s = f64::NAN, "chirp_s NaN");
    check(&|s| s.chirp_end_hz = 0.1, "chirp band 0.2 to 0.1 Hz");
    check(&|s| s.chirp_end_hz = 50.0, "chirp band");
    check(
        &|s| {
            s.chirp_s = 2.0;
            s.chirp_start_hz = 0.2;
        },
        "at least one period",
    );
    check(&|s| s.step_s[0] = 20.0, "surge would travel up to");
    check(&|s| s.rest_s = 50.0, "more than the limit of 600 s");
}

#[test]
fn bad_limits_are_refused() {
    let (settings, mut limits) = guppy();
    limits.excursion[3] = f64::NAN;
    let error = Excitation::new(&settings, &limits).expect_err("NaN limit");
    assert!(error.to_string().contains("excursion of roll"), "{error}");
    let (settings, mut limits) = guppy();
    limits.duration_s = 0.0;
    assert!(matches!(
        Excitation::new(&settings, &limits),
        Err(ExcitationError::Limit { .. })
    ));
}

#[test]
fn without_a_chirp_only_steps_play() {
    let (mut settings, limits) = guppy();
    settings.chirp_s = 0.0;
    let excitation = Excitation::new(&settings, &limits).expect("valid");
    assert!(
        excitation
            .segments()
            .iter()
            .all(|s| matches!(s.kind, SegmentKind::Step { .. }))
    );
    assert_eq!(excitation.segments().len(), 6 * 4);
}

/// Per axis with a chirp: RMS of the shaped reference over RMS of the command (a 20 Hz
/// publisher's held commands through the controller's 1 kHz shaper) in each fifth of the chirp.
fn chirp_passed(params: &ChassisControllerParams) -> Vec<[f64; 5]> {
    let limits = ExcitationLimits::for_vehicle(params);
    let settings = ExcitationSettings::for_vehicle(&limits);
    let excitation = Excitation::new(&settings, &limits).expect("valid");
    let shaping = axis_limits(params);
    let dt = 1e-3;
    let mut out = Vec::new();
    for (k, axis_shaping) in shaping.iter().enumerate() {
        let mut shaper = Shaper::default();
        let mut sums = [(0.0f64, 0.0f64); 5];
        for i in 0..(excitation.duration_s() / dt) as usize {
            let t = i as f64 * dt;
            let command = excitation.command((t * 20.0).floor() / 20.0)[k];
            let reference = shaper.update(axis_shaping, command, dt);
            if let Some(s) = excitation.segment_at(t)
                && s.axis == k
                && matches!(s.kind, SegmentKind::Chirp { .. })
            {
                let fifth = ((5.0 * (t - s.start_s) / s.duration_s) as usize).min(4);
                sums[fifth].0 += command * command;
                sums[fifth].1 += reference * reference;
            }
        }
        out.push(sums.map(|(c, r)| (r / c).sqrt()));
    }
    out
}

/// The cause of docs/identify.md's shaping section, measured: the shipped limits cut Guppy's
/// linear chirps to under 40 % above 0.46 Hz; the identification run's limits pass every
/// fifth of every chirp at 80 % or more.
#[test]
fn the_identification_run_raises_the_shaping_the_chirps_would_be_cut_by() {
    // config/guppy.yaml's shaping and total masses.
    let mut shipped = common::guppy_params();
    shipped.velocity_acceleration_limit = Vector6::new(0.4, 0.4, 0.4, 0.8, 0.8, 0.8);
    shipped.velocity_jerk_limit = Vector6::new(2.0, 2.0, 2.0, 4.0, 4.0, 4.0);
    shipped.total_mass_inertia = Vector6::new(53.8, 56.1, 90.2, 1.54, 1.41, 1.68);
    let cut = chirp_passed(&shipped);
    for (k, fifths) in cut.iter().enumerate().take(3) {
        assert!(
            fifths[1..].iter().all(|&r| r < 0.4),
            "{}: {fifths:?}",
            AXIS_LABELS[k]
        );
    }
    let run = identification_params(&shipped);
    for (k, fifths) in chirp_passed(&run).iter().enumerate() {
        assert!(
            fifths.iter().all(|&r| r >= 0.8),
            "{}: {fifths:?}",
            AXIS_LABELS[k]
        );
    }
    // Only the shaping changes, and only upwards.
    for k in 0..6 {
        assert!(run.velocity_acceleration_limit[k] >= shipped.velocity_acceleration_limit[k]);
    }
    let mut same = run.clone();
    same.velocity_acceleration_limit = shipped.velocity_acceleration_limit;
    same.velocity_jerk_limit = shipped.velocity_jerk_limit;
    assert_eq!(same, shipped);
}
