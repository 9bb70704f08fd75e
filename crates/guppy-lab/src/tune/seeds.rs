//! The objective of `guppy tune`: every scenario on one model, over several seeds (the sensor
//! noise and current variation differ), judged with a margin inside each threshold.
//!
//! The margin rule ([`with_margin`]): an at-most threshold `<= L` (L > 0) becomes
//! `<= margin L`, an at-least `>= L` (L > 0) becomes `>= L / margin`; so with the default
//! margin 0.85 each judged metric is within 85 % of its threshold. A range (`0.25 to 0.251`:
//! the supervisor's watchdog delays, which the gains do not change) and a zero limit are kept
//! as they are.

use guppy_control::params::ChassisControllerParams;

use crate::robust::{MetricSummary, RobustReport, parallel_map, summarise};
use guppy_sim::scenario::{self, LoopSettings, Metric, ScenarioKind, ScenarioResult, Threshold};
use guppy_sim::{SimConfig, SimError};

/// The default margin: each judged metric within 85 % of its threshold.
pub const DEFAULT_MARGIN: f64 = 0.85;

/// `threshold` tightened by `margin` (in (0, 1]); see the module documentation.
pub fn with_margin(threshold: Threshold, margin: f64) -> Threshold {
    match threshold {
        Threshold::AtMost(limit) if limit > 0.0 => Threshold::AtMost(limit * margin),
        Threshold::AtLeast(limit) if limit > 0.0 => Threshold::AtLeast(limit / margin),
        other => other,
    }
}

/// Whether `metric` passes its threshold tightened by `margin` (an unjudged metric passes).
pub fn passes_with_margin(metric: &Metric, margin: f64) -> bool {
    metric
        .threshold
        .is_none_or(|t| with_margin(t, margin).passes(metric.value))
}

/// How far `metric` misses its threshold tightened by `margin`: ln(1 + the miss relative to
/// the limit), 0 when it passes, [`MAX_SHORTFALL`] for a value that is not finite. The
/// logarithm keeps a metric that misses by a factor of 20 (gains far off) telling the search
/// which way is better, without letting it outweigh every other metric.
pub fn margin_shortfall(metric: &Metric, margin: f64) -> f64 {
    let Some(threshold) = metric.threshold.map(|t| with_margin(t, margin)) else {
        return 0.0;
    };
    let v = metric.value;
    if threshold.passes(v) {
        return 0.0;
    }
    if !v.is_finite() {
        return MAX_SHORTFALL;
    }
    let limit = match threshold {
        Threshold::AtMost(limit) | Threshold::AtLeast(limit) => limit,
        Threshold::Between(min, max) => {
            if v < min {
                min
            } else {
                max
            }
        }
    };
    (1.0 + (v - limit).abs() / limit.abs().max(1e-3))
        .ln()
        .min(MAX_SHORTFALL)
}

/// The shortfall of a metric that is infinite or NaN (a rise that never came, a diverged run):
/// that of a miss by a factor of about 150.
pub const MAX_SHORTFALL: f64 = 5.0;

/// What to run: the scenarios on one model over several seeds.
#[derive(Clone, Copy, Debug)]
pub struct SeedsRun<'a> {
    /// The simulated vehicle (its own seed is replaced by each of `seeds`).
    pub model: &'a SimConfig,
    /// The node's settings.
    pub settings: &'a LoopSettings,
    /// The scenarios, in order.
    pub kinds: &'a [ScenarioKind],
    /// The simulation seeds.
    pub seeds: &'a [u64],
    /// The margin, in (0, 1] (see [`with_margin`]).
    pub margin: f64,
    /// Worker threads (at least 1).
    pub threads: usize,
}

impl SeedsRun<'_> {
    /// Every scenario with `params` on seed number `k` of [`Self::seeds`], in scenario order,
    /// traces dropped.
    pub fn run_seed(
        &self,
        params: &ChassisControllerParams,
        k: usize,
    ) -> Result<Vec<ScenarioResult>, SimError> {
        let seed = self.seeds[k];
        let config = SimConfig {
            seed,
            ..self.model.clone()
        };
        self.kinds
            .iter()
            .map(|&kind| {
                let mut result = scenario::run(
                    kind,
                    &format!("seed {seed}"),
                    params,
                    &config,
                    self.settings,
                )?;
                result.traces.clear();
                Ok(result)
            })
            .collect()
    }

    /// Every scenario with `params` for every seed, in parallel (one job per seed and
    /// scenario); per seed, the results in scenario order, traces dropped.
    pub fn run(
        &self,
        params: &ChassisControllerParams,
    ) -> Result<Vec<Vec<ScenarioResult>>, SimError> {
        let kinds = self.kinds.len().max(1);
        let flat = parallel_map(self.seeds.len() * self.kinds.len(), self.threads, |job| {
            let (seed, kind) = (self.seeds[job / kinds], self.kinds[job % kinds]);
            let config = SimConfig {
                seed,
                ..self.model.clone()
            };
            let mut result = scenario::run(
                kind,
                &format!("seed {seed}"),
                params,
                &config,
                self.settings,
            )?;
            result.traces.clear();
            Ok(result)
        })?;
        let mut per_seed = Vec::with_capacity(self.seeds.len());
        let mut flat = flat.into_iter();
        for _ in self.seeds {
            per_seed.push(flat.by_ref().take(self.kinds.len()).collect());
        }
        Ok(per_seed)
    }
}

/// `threshold` with its limits to 4 significant digits, for printing.
fn rounded_threshold(threshold: Threshold) -> Threshold {
    let r = |x| super::round_significant(x, 4);
    match threshold {
        Threshold::AtMost(l) => Threshold::AtMost(r(l)),
        Threshold::AtLeast(l) => Threshold::AtLeast(r(l)),
        Threshold::Between(a, b) => Threshold::Between(r(a), r(b)),
    }
}

/// How a metric's worst value over the seeds fares: with the margin, only the plain threshold,
/// or not at all.
fn verdict(threshold: Threshold, value: f64, margin: f64) -> &'static str {
    if with_margin(threshold, margin).passes(value) {
        "ok"
    } else if threshold.passes(value) {
        "thin"
    } else {
        "FAIL"
    }
}

/// A row of the before/after table: a judged metric over the seeds with the start and the
/// tuned gains.
#[derive(Clone, Debug, PartialEq)]
pub struct ComparisonRow {
    /// The scenario.
    pub scenario: ScenarioKind,
    /// The metric's name.
    pub metric: String,
    /// Its threshold.
    pub threshold: Threshold,
    /// The threshold with the margin ([`with_margin`]), limits to 4 significant digits.
    pub with_margin: Threshold,
    /// The worst value over the seeds with the start gains (the metric's unit).
    pub before: f64,
    /// Its verdict: `ok` within the margin, `thin` within the threshold only, `FAIL`.
    pub before_verdict: &'static str,
    /// The worst value over the seeds with the tuned gains.
    pub after: f64,
    /// Its verdict.
    pub after_verdict: &'static str,
}

/// The before/after table's rows: per judged metric, its worst value over the seeds (`before`
/// and `after`, per seed the scenarios in the same order) judged with `margin`.
pub fn comparison_rows(
    before: &[Vec<ScenarioResult>],
    after: &[Vec<ScenarioResult>],
    margin: f64,
) -> Vec<ComparisonRow> {
    let slices = |runs: &[Vec<ScenarioResult>]| -> Vec<MetricSummary> {
        let runs: Vec<&[ScenarioResult]> = runs.iter().map(Vec::as_slice).collect();
        summarise(&runs)
    };
    let (before, after) = (slices(before), slices(after));
    before
        .into_iter()
        .zip(after)
        .map(|(b, a)| ComparisonRow {
            scenario: b.scenario,
            with_margin: rounded_threshold(with_margin(b.threshold, margin)),
            before_verdict: verdict(b.threshold, b.worst, margin),
            after_verdict: verdict(a.threshold, a.worst, margin),
            metric: b.metric,
            threshold: b.threshold,
            before: b.worst,
            after: a.worst,
        })
        .collect()
}

/// The before/after table: per judged metric its scenario, name, threshold, the threshold with
/// the margin, and the worst value over the seeds before and after, each with its verdict
/// (`ok` within the margin, `thin` within the threshold only, `FAIL`).
pub fn write_comparison(
    out: &mut impl std::io::Write,
    before: &[Vec<ScenarioResult>],
    after: &[Vec<ScenarioResult>],
    margin: f64,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<13} {:<34} {:>13} {:>13} {:>11} {:<4} {:>11} {:<4}",
        "scenario", "metric", "threshold", "with margin", "before", "", "after", ""
    )?;
    for row in comparison_rows(before, after, margin) {
        writeln!(
            out,
            "{:<13} {:<34} {:>13} {:>13} {:>11.4} {:<4} {:>11.4} {:<4}",
            row.scenario.name(),
            row.metric,
            row.threshold.to_string(),
            row.with_margin.to_string(),
            row.before,
            row.before_verdict,
            row.after,
            row.after_verdict,
        )?;
    }
    Ok(())
}

/// The set's before/after table: per judged metric its scenario, name, threshold, and with the
/// start and the tuned gains the worst value over the set's models and the share of them it
/// passes on.
pub fn write_set_comparison(
    out: &mut impl std::io::Write,
    before: &RobustReport,
    after: &RobustReport,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<13} {:<34} {:>13} {:>11} {:>7} {:>11} {:>7}",
        "set: scenario", "metric", "threshold", "worst before", "pass %", "worst after", "pass %"
    )?;
    for (b, a) in before.metrics.iter().zip(&after.metrics) {
        writeln!(
            out,
            "{:<13} {:<34} {:>13} {:>11.4} {:>7.1} {:>11.4} {:>7.1}",
            b.scenario.name(),
            b.metric,
            b.threshold.to_string(),
            b.worst,
            b.pass_fraction * 100.0,
            a.worst,
            a.pass_fraction * 100.0,
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metric(value: f64, threshold: Threshold) -> Metric {
        Metric::judged("m", value, threshold)
    }

    #[test]
    fn the_margin_tightens_one_sided_limits_only() {
        assert_eq!(
            with_margin(Threshold::AtMost(10.0), 0.8),
            Threshold::AtMost(8.0)
        );
        assert_eq!(
            with_margin(Threshold::AtLeast(0.5), 0.8),
            Threshold::AtLeast(0.625)
        );
        let range = Threshold::Between(0.25, 0.251);
        assert_eq!(with_margin(range, 0.8), range);
        assert_eq!(
            with_margin(Threshold::AtMost(0.0), 0.8),
            Threshold::AtMost(0.0)
        );
        assert!(passes_with_margin(
            &metric(8.0, Threshold::AtMost(10.0)),
            0.85
        ));
        assert!(!passes_with_margin(
            &metric(9.0, Threshold::AtMost(10.0)),
            0.85
        ));
    }

    #[test]
    fn the_shortfall_grows_with_the_miss_and_is_bounded() {
        let at_most = |v| margin_shortfall(&metric(v, Threshold::AtMost(10.0)), 0.5);
        assert_eq!(at_most(5.0), 0.0);
        assert!((at_most(10.0) - 2.0_f64.ln()).abs() < 1e-12);
        assert!(at_most(100.0) > at_most(50.0));
        assert_eq!(at_most(f64::INFINITY), MAX_SHORTFALL);
        assert_eq!(at_most(f64::NAN), MAX_SHORTFALL);
        assert_eq!(at_most(1e12), MAX_SHORTFALL);
        let at_least = margin_shortfall(&metric(0.25, Threshold::AtLeast(0.5)), 1.0);
        assert!((at_least - 1.5_f64.ln()).abs() < 1e-12);
    }
}
