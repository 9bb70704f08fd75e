//! Gain search: a multiplicative coordinate search over the [`KNOBS`] (each scales a group of
//! the controller's parameters), on one of two objectives ([`Objective`]):
//!
//! - [`Objective::Robust`] (`guppy tune --robust N`): the nominal model and the
//!   models of a [`RobustRun`]; it ranks, in order, every scenario passing on the nominal
//!   model, the number of models passing every scenario, then the summed shortfall of the
//!   failing metrics (each relative to its threshold, at most 1), so that a change that brings
//!   failing models closer to passing counts.
//! - [`Objective::Seeds`] (`guppy tune`): one model over several seeds ([`SeedsRun`]); it ranks
//!   every scenario passing on every seed, the number of seeds on which every metric passes
//!   with the margin ([`seeds::with_margin`]), then the summed [`seeds::margin_shortfall`].
//!
//! Seeded and deterministic like the runs themselves; one evaluation costs one run of the
//! objective. [`SearchSettings::guppy_tune`] is the search policy `guppy tune` runs, and
//! [`tune`] the whole job (search, before/after runs, the set's pass fractions).

mod job;
mod knobs;
pub mod seeds;

use guppy_control::params::ChassisControllerParams;

use crate::robust::RobustRun;
use guppy_sim::SimError;
use guppy_sim::scenario::{self, Metric, ScenarioResult, Threshold};

pub use job::{SetFractions, TuneError, TuneJob, TuneStage, Tuned, tune};
pub use knobs::{KNOBS, Knob, Scaling};
pub use seeds::SeedsRun;

/// How good a parameter set is; see the module documentation for the order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// Every scenario passes on the nominal model (robust), or on every seed (seeds).
    pub nominal_passes: bool,
    /// Cases passing every scenario: models of the set (robust), or seeds with the margin.
    pub passed: usize,
    /// Cases: models in the set, or seeds.
    pub models: usize,
    /// Summed shortfall of the failing metrics (see the module documentation).
    pub shortfall: f64,
}

impl Score {
    /// Whether this ranks above `other`.
    pub fn beats(&self, other: &Score) -> bool {
        (self.nominal_passes, self.passed) > (other.nominal_passes, other.passed)
            || ((self.nominal_passes, self.passed) == (other.nominal_passes, other.passed)
                && self.shortfall < other.shortfall)
    }

    /// Whether this ranks above `other` by more than noise: more passing, or a shortfall
    /// smaller by more than the fraction `min_gain` of `other`'s (0: any smaller one).
    pub fn beats_by(&self, other: &Score, min_gain: f64) -> bool {
        let counts = |s: &Score| (s.nominal_passes, s.passed);
        counts(self) > counts(other)
            || (counts(self) == counts(other)
                && self.shortfall < other.shortfall * (1.0 - min_gain))
    }

    /// Whether nothing can beat it: every case passes and nothing falls short.
    pub fn is_perfect(&self) -> bool {
        self.nominal_passes && self.passed == self.models && self.shortfall == 0.0
    }

    /// Fraction of the cases passing every scenario.
    pub fn pass_fraction(&self) -> f64 {
        self.passed as f64 / self.models.max(1) as f64
    }
}

/// How far a failing metric is from its threshold, relative to it, at most 1 (0 if it passes).
fn shortfall(metric: &Metric) -> f64 {
    let Some(threshold) = metric.threshold else {
        return 0.0;
    };
    if metric.passes() {
        return 0.0;
    }
    let v = metric.value;
    let relative = |limit: f64| ((v - limit).abs() / limit.abs().max(1e-3)).min(1.0);
    match threshold {
        _ if v.is_nan() => 1.0,
        Threshold::AtMost(limit) | Threshold::AtLeast(limit) => relative(limit),
        Threshold::Between(min, max) => relative(if v < min { min } else { max }),
    }
}

/// `run`'s parameters on its nominal model and on `models` models of its set.
pub fn score(run: &RobustRun, models: u64) -> Result<Score, SimError> {
    let mut nominal_passes = true;
    let mut total = 0.0;
    for &kind in run.kinds {
        let result = scenario::run(kind, "nominal", run.params, run.nominal, run.settings)?;
        nominal_passes &= result.metrics.iter().all(Metric::passes);
        total += result.metrics.iter().map(shortfall).sum::<f64>();
    }
    let report = run.run(models)?;
    total += report
        .models
        .iter()
        .flat_map(|m| &m.results)
        .flat_map(|r| &r.metrics)
        .map(shortfall)
        .sum::<f64>();
    Ok(Score {
        nominal_passes,
        passed: report.models.iter().filter(|m| m.failures() == 0).count(),
        models: report.models.len(),
        shortfall: total,
    })
}

/// The score of per-seed results `runs` with `margin` (see the module documentation).
pub fn seeds_score(runs: &[Vec<ScenarioResult>], margin: f64) -> Score {
    let metrics = |run: &Vec<ScenarioResult>| -> Vec<Metric> {
        run.iter().flat_map(|r| r.metrics.iter().cloned()).collect()
    };
    let mut score = Score {
        nominal_passes: true,
        passed: 0,
        models: runs.len(),
        shortfall: 0.0,
    };
    for run in runs {
        let metrics = metrics(run);
        score.nominal_passes &= metrics.iter().all(Metric::passes);
        score.passed += usize::from(metrics.iter().all(|m| seeds::passes_with_margin(m, margin)));
        score.shortfall += metrics
            .iter()
            .map(|m| seeds::margin_shortfall(m, margin))
            .sum::<f64>();
    }
    score
}

/// What the search optimises.
#[derive(Clone, Copy, Debug)]
pub enum Objective<'a> {
    /// The nominal model and `models` models of the set (its `params` are replaced by each
    /// evaluation's).
    Robust {
        /// The set.
        run: RobustRun<'a>,
        /// Models per evaluation.
        models: u64,
    },
    /// One model over several seeds, with a margin.
    Seeds(SeedsRun<'a>),
}

impl Objective<'_> {
    /// The score of `params`.
    pub fn score(&self, params: &ChassisControllerParams) -> Result<Score, SimError> {
        match self {
            Self::Robust { run, models } => score(&RobustRun { params, ..*run }, *models),
            Self::Seeds(run) => Ok(seeds_score(&run.run(params)?, run.margin)),
        }
    }

    /// What a case is, for the printed lines: "models" or "seeds".
    fn cases(&self) -> &'static str {
        match self {
            Self::Robust { .. } => "models",
            Self::Seeds(_) => "seeds",
        }
    }
}

/// One evaluation of the search.
#[derive(Clone, Debug)]
pub struct Step {
    /// Evaluations so far, this one included.
    pub evaluation: usize,
    /// The knob turned (`None` for the starting point).
    pub knob: Option<&'static str>,
    /// The factor tried on it.
    pub factor: f64,
    /// The score of the parameters tried.
    pub score: Score,
    /// Whether they beat the best so far (with `follow`, of the two directions the better is
    /// kept).
    pub accepted: bool,
    /// "models" or "seeds".
    pub cases: &'static str,
}

impl std::fmt::Display for Step {
    /// One line per evaluation: number, knob, factor, nominal (robust) or all-seeds (seeds)
    /// verdict, fraction of the cases passing, shortfall, and a mark when it became the best.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let first = if self.cases == "seeds" {
            "all seeds"
        } else {
            "nominal"
        };
        write!(
            f,
            "{:>3} {:<24} x{:<6.3} {first} {} {:>5.1} % of {} shortfall {:>8.3}{}",
            self.evaluation,
            self.knob.unwrap_or("start"),
            self.factor,
            if self.score.nominal_passes {
                "pass"
            } else {
                "FAIL"
            },
            self.score.pass_fraction() * 100.0,
            self.cases,
            self.score.shortfall,
            if self.accepted { "  <- best" } else { "" }
        )
    }
}

/// `x` to `digits` (at least 1) significant digits; `x` itself if it is 0 or not finite.
pub fn round_significant(x: f64, digits: usize) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    format!("{:.*e}", digits.max(1) - 1, x).parse().unwrap_or(x)
}

/// `best` with every parameter entry that differs from `start`'s rounded to 4 significant
/// digits, so that a params file reads `312.5` rather than `312.50000000000006`; `best` itself
/// if the rounded set is not valid.
pub fn rounded(
    start: &ChassisControllerParams,
    best: &ChassisControllerParams,
) -> ChassisControllerParams {
    use guppy_config::{ParamMapExt, ParamValue};
    let before = start.to_param_map();
    let mut map = best.to_param_map();
    let changed: Vec<(String, Vec<f64>)> = map
        .iter()
        .filter(|(name, value)| before.get(name) != Some(value))
        .filter_map(|(name, value)| {
            let old = before.get(name).and_then(ParamValue::as_f64_list)?;
            let new = value.as_f64_list()?;
            let values = new
                .iter()
                .zip(old.iter().chain(std::iter::repeat(&f64::NAN)))
                .map(|(&n, &o)| if n == o { n } else { round_significant(n, 4) })
                .collect();
            Some((name.to_owned(), values))
        })
        .collect();
    for (name, values) in changed {
        map.insert(name, values);
    }
    ChassisControllerParams::from_param_map(&map).map_or_else(|_| best.clone(), |(p, _)| p)
}

/// The search's settings.
#[derive(Clone, Copy, Debug)]
pub struct SearchSettings {
    /// Evaluations at most, the starting point included.
    pub budget: usize,
    /// First factor tried on each knob (and its inverse), > 1.
    pub factor: f64,
    /// The search stops when the factor has shrunk below this (> 1).
    pub min_factor: f64,
    /// Try both directions of each knob, keep the better, and turn it the same way again while
    /// that keeps improving (a gain far off travels by factor^n in n + 1 evaluations); without
    /// it, the first direction that improves is kept and the search goes on to the next knob.
    pub follow: bool,
    /// A turn is kept only if it lowers the shortfall by more than this fraction of it (or
    /// passes more cases): 0 keeps any improvement; a little more stops the search spending
    /// sweeps on changes too small to matter and lets the factor shrink.
    pub min_gain: f64,
}

impl SearchSettings {
    /// Evaluations `guppy tune` spends by default: one costs about 3.2 s for Guppy with 3
    /// seeds on two busy cores, so a search that spends them all stays within 15 minutes
    /// (docs/performance.md).
    pub const DEFAULT_BUDGET: usize = 200;

    /// `guppy tune`'s policy with at most `budget` evaluations: a first factor of 4 (20000
    /// reaches 312 in three turns), both directions tried and the better followed, a turn
    /// kept only if it lowers the shortfall by 1 %, stopping when the factor is below 1.05.
    pub fn guppy_tune(budget: usize) -> Self {
        Self {
            budget,
            factor: 4.0,
            min_factor: 1.05,
            follow: true,
            min_gain: 0.01,
        }
    }
}

/// The search's state: the best so far and the evaluations spent.
struct Search<'a, F> {
    objective: &'a Objective<'a>,
    best: ChassisControllerParams,
    best_score: Score,
    evaluation: usize,
    budget: usize,
    min_gain: f64,
    on_step: F,
}

impl<F: FnMut(&Step)> Search<'_, F> {
    /// Evaluates `knob` turned by `factor` on the best: the trial and its score, or `None` if
    /// the turn changes nothing or is not valid (which costs no evaluation).
    fn evaluate(
        &mut self,
        knob: &Knob,
        factor: f64,
    ) -> Result<Option<(ChassisControllerParams, Score)>, SimError> {
        let Some(trial) = knob.apply(&self.best, factor) else {
            return Ok(None);
        };
        let score = self.objective.score(&trial)?;
        self.evaluation += 1;
        (self.on_step)(&Step {
            evaluation: self.evaluation,
            knob: Some(knob.name),
            factor,
            score,
            accepted: score.beats_by(&self.best_score, self.min_gain),
            cases: self.objective.cases(),
        });
        Ok(Some((trial, score)))
    }

    /// Makes `trial` the best if it beats it by more than `min_gain`; whether it did.
    fn accept(&mut self, trial: Option<(ChassisControllerParams, Score)>) -> bool {
        match trial {
            Some((params, score)) if score.beats_by(&self.best_score, self.min_gain) => {
                (self.best, self.best_score) = (params, score);
                true
            }
            _ => false,
        }
    }

    /// Whether the budget is spent or nothing can beat the best any more (every case passes
    /// and nothing falls short).
    fn spent(&self) -> bool {
        self.evaluation >= self.budget || self.best_score.is_perfect()
    }

    /// One knob at `factor`: up, else down, keeping the first that beats the best. With
    /// `follow`, both are tried and the better kept, then repeated while it improves. Whether
    /// the best changed.
    fn turn(&mut self, knob: &Knob, factor: f64, follow: bool) -> Result<bool, SimError> {
        if self.spent() {
            return Ok(false);
        }
        let up = self.evaluate(knob, factor)?;
        let up_perfect = up.as_ref().is_some_and(|(_, score)| score.is_perfect());
        if (!follow || up_perfect) && self.accept(up.clone()) {
            return Ok(true);
        }
        let down = if self.spent() {
            None
        } else {
            self.evaluate(knob, 1.0 / factor)?
        };
        if !follow {
            return Ok(self.accept(down));
        }
        let up_better = match (&up, &down) {
            (Some((_, u)), Some((_, d))) => !d.beats(u),
            (u, _) => u.is_some(),
        };
        let (chosen, f) = if up_better {
            (up, factor)
        } else {
            (down, 1.0 / factor)
        };
        if !self.accept(chosen) {
            return Ok(false);
        }
        while !self.spent() {
            let next = self.evaluate(knob, f)?;
            if !self.accept(next) {
                break;
            }
        }
        Ok(true)
    }
}

/// Coordinate search from `start`: each knob in turn times `factor`, then divided by it,
/// keeping what beats the best so far (with `follow`, the better of the two, repeated while it
/// improves); after a sweep without improvement the factor becomes its square root. Stops at
/// the budget, the smallest factor, or a score nothing can beat (every case passing, no
/// shortfall). `on_step` sees every evaluation. Returns the best
/// parameters and their score.
pub fn coordinate_search(
    objective: &Objective,
    start: &ChassisControllerParams,
    knobs: &[Knob],
    settings: SearchSettings,
    mut on_step: impl FnMut(&Step),
) -> Result<(ChassisControllerParams, Score), SimError> {
    let best_score = objective.score(start)?;
    on_step(&Step {
        evaluation: 1,
        knob: None,
        factor: 1.0,
        score: best_score,
        accepted: true,
        cases: objective.cases(),
    });
    let mut search = Search {
        objective,
        best: start.clone(),
        best_score,
        evaluation: 1,
        budget: settings.budget,
        min_gain: settings.min_gain,
        on_step,
    };
    let mut factor = settings.factor;
    while !search.spent() && factor >= settings.min_factor {
        let mut improved = false;
        for knob in knobs {
            improved |= search.turn(knob, factor, settings.follow)?;
        }
        if !improved {
            factor = factor.sqrt();
        }
    }
    Ok((search.best, search.best_score))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metric(value: f64, threshold: Threshold) -> Metric {
        Metric::judged("m", value, threshold)
    }

    #[test]
    fn shortfall_is_relative_and_capped() {
        assert_eq!(shortfall(&metric(12.0, Threshold::AtMost(10.0))), 0.2);
        assert_eq!(shortfall(&metric(8.0, Threshold::AtMost(10.0))), 0.0);
        assert_eq!(shortfall(&metric(0.25, Threshold::AtLeast(0.5))), 0.5);
        assert_eq!(shortfall(&metric(90.0, Threshold::AtMost(30.0))), 1.0);
        assert_eq!(shortfall(&metric(f64::NAN, Threshold::AtMost(1.0))), 1.0);
        assert!(
            (shortfall(&metric(0.6, Threshold::Between(0.5, 0.501))) - 0.099 / 0.501).abs() < 1e-9
        );
    }

    #[test]
    fn nominal_first_then_passes_then_shortfall() {
        let s = |nominal_passes, passed, shortfall| Score {
            nominal_passes,
            passed,
            models: 10,
            shortfall,
        };
        assert!(s(true, 1, 9.0).beats(&s(false, 10, 0.0)));
        assert!(s(true, 6, 9.0).beats(&s(true, 5, 0.0)));
        assert!(s(true, 5, 1.0).beats(&s(true, 5, 2.0)));
        assert!(!s(true, 5, 2.0).beats(&s(true, 5, 2.0)));
    }
}
