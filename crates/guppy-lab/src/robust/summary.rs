//! A robustness run's summary: the JSON (`guppy sim --robust N --json` and `robust.json`), the
//! plain-text table, and the worst models' runs written as the usual report.

use std::io::Write;
use std::path::Path;

use serde_json::{Value, json};

use super::{ModelOutcome, RobustReport, RobustRun};
use crate::report::{ReportError, metrics_json, write_report};
use guppy_sim::SimError;

/// Models whose runs are written to the report, the worst first.
pub const REPORTED_MODELS: usize = 3;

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

/// The summary as JSON: `vehicle` (a name, or empty), the model count and pass fraction, per
/// judged metric its threshold, worst value and pass fraction, and the [`REPORTED_MODELS`]
/// worst models' perturbations.
pub fn summary_json(result: &RobustReport, vehicle: &str) -> Value {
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
        // Every failing model's draw and what it failed: what the failures have in common.
        "failing_models": result
            .models
            .iter()
            .filter(|m| m.failures() > 0)
            .map(perturbation_json)
            .collect::<Vec<_>>(),
    })
}

/// The plain-text summary: one line per judged metric (worst value, pass %), one per worst
/// model (failed metrics and its perturbation), then the fraction passing every scenario.
pub fn print_summary(out: &mut impl Write, result: &RobustReport) -> std::io::Result<()> {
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

/// The [`REPORTED_MODELS`] worst models of `result` run again with their traces (the set keeps
/// none), worst first.
pub fn rerun_worst(
    robust: &RobustRun,
    result: &RobustReport,
) -> Result<Vec<ModelOutcome>, SimError> {
    result
        .worst_models(REPORTED_MODELS)
        .into_iter()
        .map(|model| robust.run_model(model.index))
        .collect()
}

/// Writes each of `worst` (from [`rerun_worst`]) as the usual report in `dir/model-<index>`,
/// and the summary as `dir/robust.json`. `seed` is the set's, shown in the pages.
pub fn write_worst(
    dir: &Path,
    worst: &[ModelOutcome],
    result: &RobustReport,
    seed: u64,
) -> Result<(), ReportError> {
    for outcome in worst {
        let model_dir = dir.join(format!("model-{}", outcome.index));
        let json = metrics_json(&outcome.results);
        write_report(&model_dir, &outcome.results, &json, seed)?;
    }
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ReportError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let file = dir.join("robust.json");
    let text = serde_json::to_string_pretty(&summary_json(result, ""))?;
    std::fs::write(&file, text).map_err(io(&file))
}
