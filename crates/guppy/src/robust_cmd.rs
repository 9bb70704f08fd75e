//! `guppy sim --robust N`: the scenarios on N perturbed models ([`guppy_sim::robust`]); per
//! metric the worst case and the pass fraction, the worst models listed and their runs written
//! as the usual report (one directory per model under DIR), exit 1 unless every model passes.
//! With `--tune EVALS`, a gain search on the set instead ([`guppy_sim::tune`]).

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use guppy_sim::robust::{ModelOutcome, RobustReport, RobustRun, Spread};
use guppy_sim::tune::{KNOBS, SearchSettings, coordinate_search};
use serde_json::{Value, json};

use crate::sim_cmd::Setup;

/// Models whose runs are written to the report.
const REPORTED_MODELS: usize = 3;

/// `--tune`: the coordinate search on `models` models, each evaluation on stderr, the best
/// parameters' tuned values on stdout as params-file lines.
pub fn tune(setup: &Setup, models: u64, evaluations: usize) -> anyhow::Result<()> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let run = RobustRun {
        params: &setup.params,
        nominal: &setup.sim_config,
        settings: &setup.settings,
        kinds: &setup.kinds,
        spread: Spread::default(),
        seed: setup.sim_config.seed,
        threads,
    };
    let settings = SearchSettings {
        models,
        budget: evaluations,
        factor: 1.25,
        min_factor: 1.05,
    };
    let (best, score) = coordinate_search(&run, &KNOBS, settings, |step| {
        eprintln!(
            "{:>3} {:<20} x{:<6.3} nominal {} {:>5.1} % shortfall {:>8.3}{}",
            step.evaluation,
            step.knob.unwrap_or("start"),
            step.factor,
            if step.score.nominal_passes {
                "pass"
            } else {
                "FAIL"
            },
            step.score.pass_fraction() * 100.0,
            step.score.shortfall,
            if step.accepted { "  <- best" } else { "" }
        );
    })
    .context("gain search")?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "# best of the search: nominal {}, {:.1} % of {models} models pass every scenario",
        if score.nominal_passes {
            "passes"
        } else {
            "FAILS"
        },
        score.pass_fraction() * 100.0
    )?;
    let list = |v: &[f64]| {
        let items: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
        format!("[{}]", items.join(", "))
    };
    for (name, gains) in best.pid_gains() {
        writeln!(out, "{name}: {}", list(&gains.to_array()))?;
    }
    writeln!(
        out,
        "velocity_acceleration_limit: {}",
        list(best.velocity_acceleration_limit.as_slice())
    )?;
    writeln!(
        out,
        "velocity_jerk_limit: {}",
        list(best.velocity_jerk_limit.as_slice())
    )?;
    writeln!(out, "drag_areas: {}", list(best.drag_areas.as_slice()))?;
    writeln!(
        out,
        "hold_capture_speed: {}",
        list(best.hold_capture_speed.as_slice())
    )?;
    Ok(())
}

/// Runs the set, prints the summary (or JSON), writes the worst models' reports.
pub fn run(setup: &Setup, models: u64, report: &Path, as_json: bool) -> anyhow::Result<()> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let robust = RobustRun {
        params: &setup.params,
        nominal: &setup.sim_config,
        settings: &setup.settings,
        kinds: &setup.kinds,
        spread: Spread::default(),
        seed: setup.sim_config.seed,
        threads,
    };
    if !as_json {
        eprintln!(
            "running {} scenarios on {models} models around {} ({threads} threads)",
            setup.kinds.len(),
            setup.vehicle_name
        );
    }
    let result = robust.run(models).context("robustness run")?;
    let json = summary_json(&result, &setup.vehicle_name);
    write_worst(&robust, &result, report)?;
    let mut out = std::io::stdout().lock();
    if as_json {
        serde_json::to_writer_pretty(&mut out, &json)?;
        writeln!(out)?;
    } else {
        print_summary(&mut out, &result)?;
        writeln!(out, "worst models' reports: {}", report.display())?;
    }
    if result.pass_fraction() < 1.0 {
        anyhow::bail!(
            "{:.0} % of {} models pass every scenario",
            result.pass_fraction() * 100.0,
            result.models.len()
        );
    }
    Ok(())
}

fn perturbation_json(model: &ModelOutcome) -> Value {
    let p = &model.perturbation;
    json!({
        "index": model.index,
        "failed_metrics": model.failures(),
        "failed": model
            .results
            .iter()
            .flat_map(|r| {
                r.metrics
                    .iter()
                    .filter(|m| !m.passes())
                    .map(move |m| format!("{} {}", r.kind.name(), m.name))
            })
            .collect::<Vec<_>>(),
        "mass_scale": p.mass_scale,
        "added_mass_scale": p.added_mass_scale,
        "inertia_scale": p.inertia_scale,
        "damping_scale": p.damping_scale,
        "thruster_lag_s": p.thruster_lag_s,
        "odometry_latency_s": p.odometry_latency_s,
        "cob_height_offset_m": p.cob_height_offset_m,
        "current_world_m_s": [p.current_world_m_s.x, p.current_world_m_s.y],
    })
}

fn summary_json(result: &RobustReport, vehicle: &str) -> Value {
    let metrics: Vec<Value> = result
        .metrics
        .iter()
        .map(|m| {
            json!({
                "scenario": m.scenario.name(),
                "metric": m.metric,
                "threshold": m.threshold.to_string(),
                "worst": m.worst,
                "pass_fraction": m.pass_fraction,
            })
        })
        .collect();
    let worst: Vec<Value> = result
        .worst_models(REPORTED_MODELS)
        .into_iter()
        .map(perturbation_json)
        .collect();
    json!({
        "vehicle": vehicle,
        "models": result.models.len(),
        "pass_fraction": result.pass_fraction(),
        "metrics": metrics,
        "worst_models": worst,
        // Every model's draw and what it failed: what the failures have in common.
        "failing_models": result
            .models
            .iter()
            .filter(|m| m.failures() > 0)
            .map(perturbation_json)
            .collect::<Vec<_>>(),
    })
}

fn print_summary(out: &mut impl Write, result: &RobustReport) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<13} {:<36} {:>16} {:>10} {:>7}",
        "scenario", "metric", "threshold", "worst", "pass %"
    )?;
    for m in &result.metrics {
        writeln!(
            out,
            "{:<13} {:<36} {:>16} {:>10.4} {:>7.1}",
            m.scenario.name(),
            m.metric,
            m.threshold.to_string(),
            m.worst,
            m.pass_fraction * 100.0
        )?;
    }
    for model in result.worst_models(REPORTED_MODELS) {
        let p = &model.perturbation;
        writeln!(
            out,
            "model {:>3}: {} failed; mass x{:.2}, added mass x{:.2}, inertia x{:.2}, \
             damping x{:.2}, lag {:.3} s, latency {:.3} s, CoB {:+.3} m, current {:.2} m/s",
            model.index,
            model.failures(),
            p.mass_scale,
            p.added_mass_scale,
            p.inertia_scale,
            p.damping_scale,
            p.thruster_lag_s,
            p.odometry_latency_s,
            p.cob_height_offset_m,
            p.current_world_m_s.norm()
        )?;
    }
    writeln!(
        out,
        "{:.1} % of {} models pass every scenario",
        result.pass_fraction() * 100.0,
        result.models.len()
    )
}

/// Re-runs the worst models with their traces and writes each as the usual report.
fn write_worst(robust: &RobustRun, result: &RobustReport, report: &Path) -> anyhow::Result<()> {
    for model in result.worst_models(REPORTED_MODELS) {
        let outcome = robust.run_model(model.index)?;
        let dir = report.join(format!("model-{}", model.index));
        let json = guppy_sim::report::metrics_json(&outcome.results);
        guppy_sim::report::write_report(&dir, &outcome.results, &json, robust.seed)
            .with_context(|| format!("writing {}", dir.display()))?;
    }
    std::fs::create_dir_all(report)?;
    std::fs::write(
        report.join("robust.json"),
        serde_json::to_string_pretty(&summary_json(result, "")).context("robust.json")?,
    )
    .with_context(|| format!("writing {}", report.join("robust.json").display()))?;
    Ok(())
}
