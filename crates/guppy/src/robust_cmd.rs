//! `guppy sim --robust N`: the scenarios on N perturbed models ([`guppy_sim::robust`]); per
//! metric the worst case and the pass fraction, the worst models listed and their runs written
//! as the usual report (one directory per model under DIR), exit 1 unless every model passes.
//! With `--tune EVALS`, a gain search on the set instead ([`guppy_sim::tune`]).

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use guppy_sim::robust::{self, RobustRun, Spread};
use guppy_sim::tune::{KNOBS, SearchSettings, coordinate_search};

use crate::scenarios_cmd::Setup;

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
    let run = RobustRun {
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
    let result = run.run(models).context("robustness run")?;
    let worst = robust::rerun_worst(&run, &result).context("re-running the worst models")?;
    robust::write_worst(report, &worst, &result, run.seed)
        .with_context(|| format!("writing the report to {}", report.display()))?;
    let mut out = std::io::stdout().lock();
    if as_json {
        let json = robust::summary_json(&result, &setup.vehicle_name);
        serde_json::to_writer_pretty(&mut out, &json)?;
        writeln!(out)?;
    } else {
        robust::print_summary(&mut out, &result)?;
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
