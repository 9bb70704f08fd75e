//! `guppy sim --robust N`: the scenarios on N perturbed models ([`guppy_lab::robust`]); per
//! metric the worst case and the pass fraction, the worst models listed and their runs written
//! as the usual report (one directory per model under DIR), exit 1 unless every model passes.
//! A gain search on the set is `guppy tune --robust N`.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use guppy_lab::robust::{self, RobustRun, Spread};

use crate::scenarios_cmd::Setup;

/// The set around the setup's vehicle, on every core.
fn robust_run(setup: &Setup) -> RobustRun<'_> {
    RobustRun {
        params: &setup.params,
        nominal: &setup.sim_config,
        settings: &setup.settings,
        kinds: &setup.kinds,
        spread: Spread::default(),
        seed: setup.sim_config.seed,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
    }
}

/// Runs the set, prints the summary (or JSON), writes the worst models' reports.
pub fn run(setup: &Setup, models: u64, report: &Path, as_json: bool) -> anyhow::Result<()> {
    let run = robust_run(setup);
    if !as_json {
        eprintln!(
            "running {} scenarios on {models} models around {} ({threads} threads)",
            setup.kinds.len(),
            setup.vehicle_name,
            threads = run.threads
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
