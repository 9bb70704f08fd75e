//! What an identification writes: the model file (the simulated-vehicle format of
//! [`guppy_sim::config`], which `guppy sim --model` reads) and the fit report.

use std::fmt::Write;

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::{Holdout, Identified, Source};
use guppy_sim::SimConfig;
use guppy_sim::config::SIM_NODE_NAME;

fn list(values: impl IntoIterator<Item = f64>) -> String {
    let items: Vec<String> = values.into_iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn vector3(v: &Vector3<f64>) -> String {
    list(v.iter().copied())
}

fn matrix3(m: &Matrix3<f64>) -> String {
    list((0..3).flat_map(|r| (0..3).map(move |c| m[(r, c)])))
}

fn matrix6(m: &Matrix6<f64>) -> String {
    list((0..6).flat_map(|r| (0..6).map(move |c| m[(r, c)])))
}

/// `config` as a simulated-vehicle file (node `guppy_sim`), every parameter written;
/// `comment` lines go at the top after `# `.
pub fn model_yaml(config: &SimConfig, comment: &[String]) -> String {
    let mut s = String::new();
    for line in comment {
        // A comment holds file names: a newline in one must not end the comment and start
        // YAML of its own, so control characters are written escaped.
        let _ = writeln!(s, "# {}", guppy_msgs::printable::printable(line));
    }
    let _ = writeln!(s, "{SIM_NODE_NAME}:\n  ros__parameters:");
    for (name, value) in vehicle_parameters(config)
        .into_iter()
        .chain(settings_parameters(config))
    {
        let _ = writeln!(s, "    {name}: {value}");
    }
    s
}

/// The vehicle's parameters, as [`guppy_sim::config`] names them.
fn vehicle_parameters(config: &SimConfig) -> Vec<(&'static str, String)> {
    let v = &config.vehicle;
    let poses = v.motor_poses.iter().flat_map(|m| {
        [
            m.position_m.x,
            m.position_m.y,
            m.position_m.z,
            m.phi_deg,
            m.theta_deg,
        ]
    });
    vec![
        ("robot_mass", format!("{:?}", v.mass_kg)),
        ("robot_volume", format!("{:?}", v.volume_m3)),
        ("water_density", format!("{:?}", v.water_density_kg_m3)),
        ("gravity", format!("{:?}", v.gravity_m_s2)),
        ("inertia", matrix3(&v.inertia_cg_kg_m2)),
        ("center_of_gravity", vector3(&v.center_of_gravity_m)),
        ("center_of_buoyancy", vector3(&v.center_of_buoyancy_m)),
        ("added_mass", matrix6(&v.added_mass)),
        ("linear_damping", matrix6(&v.linear_damping)),
        (
            "quadratic_damping",
            list(v.quadratic_damping.iter().copied()),
        ),
        ("motor_positions", list(poses)),
    ]
}

/// The thrusters', current's, sensor's and run's parameters.
fn settings_parameters(config: &SimConfig) -> Vec<(&'static str, String)> {
    let t = &config.thrusters;
    let c = &config.current;
    let o = &config.odometry;
    let real = |x: f64| format!("{x:?}");
    vec![
        ("thrusters.supply_voltage_v", real(t.supply_voltage_v)),
        ("thrusters.time_constant_s", real(t.time_constant_s)),
        ("thrusters.pwm_rate_hz", real(t.pwm_rate_hz)),
        ("thrusters.frame_timeout_s", real(t.frame_timeout_s)),
        ("current.velocity_m_s", vector3(&c.velocity_world_m_s)),
        (
            "current.variation_sigma_m_s",
            vector3(&c.variation_sigma_m_s),
        ),
        (
            "current.variation_time_constant_s",
            real(c.variation_time_constant_s),
        ),
        ("odometry.rate_hz", real(o.rate_hz)),
        ("odometry.latency_s", real(o.latency_s)),
        ("odometry.position_noise_m", vector3(&o.position_noise_m)),
        (
            "odometry.position_drift_sigma_m",
            real(o.position_drift_sigma_m),
        ),
        (
            "odometry.position_drift_time_constant_s",
            real(o.position_drift_time_constant_s),
        ),
        (
            "odometry.attitude_noise_rad",
            vector3(&o.attitude_noise_rad),
        ),
        (
            "odometry.linear_velocity_noise_m_s",
            vector3(&o.linear_velocity_noise_m_s),
        ),
        (
            "odometry.angular_velocity_noise_rad_s",
            vector3(&o.angular_velocity_noise_rad_s),
        ),
        ("physics_rate_hz", config.physics_rate_hz.to_string()),
        ("seed", config.seed.to_string()),
    ]
}

/// Every figure's value and 1-sigma, as written beside the model
/// ([`crate::robust::uncertainty_path`]) for `guppy tune` to draw its models from.
pub fn uncertainty(identified: &Identified) -> crate::robust::Uncertainty {
    let figures = identified
        .figures
        .iter()
        .map(|f| crate::robust::uncertainty::FigureUncertainty {
            name: f.name.clone(),
            unit: f.unit.to_owned(),
            value: f.value,
            sigma: f.sigma,
            fitted: f.source == Source::Fitted,
        })
        .collect();
    crate::robust::Uncertainty { figures }
}

/// `value` with 4 significant digits.
fn significant(value: f64) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value}");
    }
    let digits = (3 - value.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{value:.digits$}")
}

/// The fit report in Markdown: the figures with their 1-sigma uncertainty, the prior and
/// where each came from; the held-out prediction error; the time-constant search; the notes.
pub fn report_markdown(identified: &Identified, title: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {title}\n");
    let _ = writeln!(
        s,
        "Fit on {:.1} s ({} odometry samples); held out: {:.1} s.\n",
        identified.fit_seconds, identified.fit_samples, identified.holdout.seconds
    );
    figures_markdown(&mut s, identified);
    holdout_markdown(&mut s, &identified.holdout);
    lag_markdown(&mut s, identified);
    if !identified.notes.is_empty() {
        let _ = writeln!(s, "\n## Notes\n");
        for note in &identified.notes {
            let _ = writeln!(s, "- {note}");
        }
    }
    s
}

/// The figures' table: value, 1 sigma, unit, prior and source.
fn figures_markdown(s: &mut String, identified: &Identified) {
    let _ = writeln!(s, "| figure | value | 1 sigma | unit | prior | source |");
    let _ = writeln!(s, "|---|---:|---:|---|---:|---|");
    for f in &identified.figures {
        let source = match &f.source {
            Source::Fitted => "fitted".to_owned(),
            Source::Prior(why) => format!("PRIOR KEPT ({why})"),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {source} |",
            f.name,
            significant(f.value),
            significant(f.sigma),
            f.unit,
            significant(f.prior)
        );
    }
}

/// The held-out free run's error per axis and grouped.
fn holdout_markdown(s: &mut String, h: &Holdout) {
    let _ = writeln!(
        s,
        "\n## Held-out prediction (free run of the identified model)\n"
    );
    let _ = writeln!(
        s,
        "| axis | RMS error | RMS measured | noise | error / measured | noise out |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
    for (axis, e) in super::AXES.iter().zip(&h.axes) {
        let _ = writeln!(
            s,
            "| {axis} | {:.4} | {:.4} | {:.4} | {:.1} % | {:.1} % |",
            e.rms_error,
            e.rms_measured,
            e.noise,
            100.0 * e.relative_raw(),
            100.0 * e.relative()
        );
    }
    let _ = writeln!(
        s,
        "\nRMS error over RMS measured, the measurement noise (estimated from second \
         differences) taken out of both: linear (u, v, w) {:.1} %, angular (p, q, r) {:.1} %; \
         with the noise left in: {:.1} %, {:.1} %.",
        100.0 * h.linear_relative,
        100.0 * h.angular_relative,
        100.0 * h.linear_relative_raw,
        100.0 * h.angular_relative_raw
    );
}

/// The thruster time-constant search: the dead time found and every fourth point of the curve.
fn lag_markdown(s: &mut String, identified: &Identified) {
    let _ = writeln!(
        s,
        "\n## Thruster time constant search\n\nDead time found with it: {:.1} ms.\n",
        1e3 * identified.thrust_delay_s
    );
    let _ = writeln!(s, "| time constant (s) | weighted residual |");
    let _ = writeln!(s, "|---:|---:|");
    for (tau, ssr) in identified.lag_curve.iter().step_by(4) {
        let _ = writeln!(s, "| {tau:.3} | {ssr:.1} |");
    }
}

/// The fit report as JSON: `figures` (name, unit, value, sigma, prior, source), `holdout`
/// (per axis and grouped), `thrust_delay_s`, `fit_seconds`, `notes`. Non-finite numbers are
/// null.
pub fn report_json(identified: &Identified) -> serde_json::Value {
    use serde_json::json;
    let figures: Vec<serde_json::Value> = identified
        .figures
        .iter()
        .map(|f| {
            let (source, why) = match &f.source {
                Source::Fitted => ("fitted", None),
                Source::Prior(why) => ("prior", Some(why.clone())),
            };
            json!({
                "name": f.name, "unit": f.unit, "value": f.value, "sigma": f.sigma,
                "prior": f.prior, "source": source, "prior_reason": why,
            })
        })
        .collect();
    let h = &identified.holdout;
    let axes: Vec<serde_json::Value> = super::AXES
        .iter()
        .zip(&h.axes)
        .map(|(axis, e)| {
            json!({
                "axis": axis, "rms_error": e.rms_error, "rms_measured": e.rms_measured,
                "noise": e.noise, "relative": e.relative(), "relative_raw": e.relative_raw(),
            })
        })
        .collect();
    json!({
        "figures": figures,
        "holdout": {
            "seconds": h.seconds,
            "axes": axes,
            "linear_relative": h.linear_relative,
            "angular_relative": h.angular_relative,
            "linear_relative_raw": h.linear_relative_raw,
            "angular_relative_raw": h.angular_relative_raw,
        },
        "thrust_delay_s": identified.thrust_delay_s,
        "fit_seconds": identified.fit_seconds,
        "fit_samples": identified.fit_samples,
        "notes": identified.notes,
    })
}
