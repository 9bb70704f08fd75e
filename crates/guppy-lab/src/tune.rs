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

pub mod evaluate;
mod job;
mod knobs;
pub mod plan;
pub mod seeds;

use guppy_control::params::ChassisControllerParams;

use crate::robust::RobustRun;
use guppy_sim::SimError;
use guppy_sim::scenario::{self, Metric, ScenarioResult, Threshold};

pub use evaluate::{Bound, CaseOutcome, Evaluation};
pub use job::{SetOutcome, TuneError, TuneJob, TuneStage, Tuned, tune};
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
    /// `Some(k)`: the evaluation stopped after `k` cases, once it could not beat the best
    /// ([`evaluate`]); the counts and the shortfall are those of the cases run.
    pub cut: Option<usize>,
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
        if self.cut.is_some() {
            return false;
        }
        let counts = |s: &Score| (s.nominal_passes, s.passed);
        counts(self) > counts(other)
            || (counts(self) == counts(other)
                && self.shortfall < other.shortfall * (1.0 - min_gain))
    }

    /// Whether nothing can beat it: every case passes and nothing falls short.
    pub fn is_perfect(&self) -> bool {
        self.nominal_passes
            && self.passed == self.models
            && self.shortfall == 0.0
            && self.cut.is_none()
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
    Ok(robust_evaluation(run, models, None, &[])?.score)
}

/// The nominal model (case 0) and `models` models of the set (case k + 1: model k), the cases
/// in `hard` first, cut against `bound` ([`evaluate`]).
fn robust_evaluation(
    run: &RobustRun,
    models: u64,
    bound: Option<&Bound>,
    hard: &[usize],
) -> Result<Evaluation, SimError> {
    let cases = models as usize + 1;
    // The nominal model first: a candidate failing it is cut after one case.
    let mut first = vec![0];
    first.extend_from_slice(hard);
    let order = evaluate::hard_first(cases, &first);
    evaluate::evaluate_cases(&order, cases - 1, run.threads, bound, |case| {
        let results = if case == 0 {
            run.kinds
                .iter()
                .map(|&kind| scenario::run(kind, "nominal", run.params, run.nominal, run.settings))
                .collect::<Result<Vec<_>, _>>()?
        } else {
            run.run_model(case as u64 - 1)?.results
        };
        let metrics = || results.iter().flat_map(|r| &r.metrics);
        let all_pass = metrics().all(Metric::passes);
        Ok(CaseOutcome {
            nominal_passes: case != 0 || all_pass,
            passes: (case != 0).then_some(all_pass),
            shortfall: metrics().map(shortfall).sum(),
        })
    })
}

/// One seed's verdict with `margin`: every scenario passing (the first rank), passing with the
/// margin (a counted case), and the margin shortfall.
fn seed_outcome(results: &[ScenarioResult], margin: f64) -> CaseOutcome {
    let metrics = || results.iter().flat_map(|r| &r.metrics);
    CaseOutcome {
        nominal_passes: metrics().all(Metric::passes),
        passes: Some(metrics().all(|m| seeds::passes_with_margin(m, margin))),
        shortfall: metrics().map(|m| seeds::margin_shortfall(m, margin)).sum(),
    }
}

/// The score of per-seed results `runs` with `margin` (see the module documentation).
pub fn seeds_score(runs: &[Vec<ScenarioResult>], margin: f64) -> Score {
    let mut score = Score {
        nominal_passes: true,
        passed: 0,
        models: runs.len(),
        shortfall: 0.0,
        cut: None,
    };
    for run in runs {
        let case = seed_outcome(run, margin);
        score.nominal_passes &= case.nominal_passes;
        score.passed += usize::from(case.passes == Some(true));
        score.shortfall += case.shortfall;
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
    /// The score of `params`, every case run.
    pub fn score(&self, params: &ChassisControllerParams) -> Result<Score, SimError> {
        Ok(self.evaluate(params, None, &[])?.score)
    }

    /// The score of `params`, the cases in `hard` first (indices as [`Evaluation::failing`]
    /// gives them), cut once it cannot beat `bound` ([`evaluate`]).
    pub fn evaluate(
        &self,
        params: &ChassisControllerParams,
        bound: Option<&Bound>,
        hard: &[usize],
    ) -> Result<Evaluation, SimError> {
        match self {
            Self::Robust { run, models } => {
                robust_evaluation(&RobustRun { params, ..*run }, *models, bound, hard)
            }
            Self::Seeds(run) => {
                let order = evaluate::hard_first(run.seeds.len(), hard);
                evaluate::evaluate_cases(&order, run.seeds.len(), run.threads, bound, |k| {
                    Ok(seed_outcome(&run.run_seed(params, k)?, run.margin))
                })
            }
        }
    }

    /// Cases in a full evaluation: the nominal model and the set's models, or the seeds.
    pub fn case_count(&self) -> usize {
        match self {
            Self::Robust { models, .. } => *models as usize + 1,
            Self::Seeds(run) => run.seeds.len(),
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
    /// Cases this evaluation ran (each every scenario on one model or seed): the measure of
    /// its cost.
    pub runs: usize,
}

impl std::fmt::Display for Step {
    /// One line per evaluation: number, knob, factor, nominal (robust) or all-seeds (seeds)
    /// verdict, fraction of the cases passing, shortfall, and a mark when it became the best
    /// or a note when it was cut short.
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
        )?;
        match self.score.cut {
            // The figures are those of the cases run: a bound, not the candidate's score.
            Some(run) => write!(f, "  (cut after {run} cases: cannot beat the best)"),
            None => Ok(()),
        }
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
    /// After a sweep that improved, try its whole change once more (and again while that
    /// improves): where several knobs move together, one evaluation travels as far as a sweep.
    pub pattern: bool,
    /// Cut an evaluation once it cannot beat the best ([`evaluate`]): the same search path in
    /// fewer model runs.
    pub cut: bool,
}

/// The step label of a pattern move.
pub const PATTERN: &str = "pattern (sweep again)";

/// `best` moved on from `from` by the change between them: every number entry of the params
/// map that differs becomes `best * best / from` (a ratio: the knobs scale). `None` if
/// nothing differs, an entry changed sign or from zero (no ratio), or the result is not valid.
pub fn extrapolated(
    from: &ChassisControllerParams,
    best: &ChassisControllerParams,
) -> Option<ChassisControllerParams> {
    use guppy_config::{ParamMapExt, ParamValue};
    let before = from.to_param_map();
    let mut map = best.to_param_map();
    let mut changed: Vec<(String, Vec<f64>)> = Vec::new();
    for (name, value) in map.iter() {
        let (Some(new), Some(old)) = (
            value.as_f64_list(),
            before.get(name).and_then(ParamValue::as_f64_list),
        ) else {
            continue;
        };
        if new == old || new.len() != old.len() {
            continue;
        }
        let mut values = Vec::with_capacity(new.len());
        for (&n, &o) in new.iter().zip(&old) {
            if n == o {
                values.push(n);
            } else if o != 0.0 && n / o > 0.0 {
                values.push(n * (n / o));
            } else {
                return None;
            }
        }
        changed.push((name.to_owned(), values));
    }
    if changed.is_empty() {
        return None;
    }
    for (name, values) in changed {
        map.insert(name, values);
    }
    ChassisControllerParams::from_param_map(&map)
        .ok()
        .map(|(p, _)| p)
}

impl SearchSettings {
    /// Evaluations `guppy tune` spends by default: one costs about 3.2 s for Guppy with 3
    /// seeds on two busy cores, so a search that spends them all stays within 15 minutes
    /// (docs/performance.md).
    pub const DEFAULT_BUDGET: usize = 200;

    /// `guppy tune`'s policy with at most `budget` evaluations: a first factor of 4 (20000
    /// reaches 312 in three turns), both directions tried and the better followed, a turn
    /// kept only if it lowers the shortfall by 1 %, the pattern move after each sweep that
    /// improved, evaluations cut once they cannot beat the best, stopping when the factor is
    /// below 1.05.
    pub fn guppy_tune(budget: usize) -> Self {
        Self {
            budget,
            factor: 4.0,
            min_factor: 1.05,
            follow: true,
            min_gain: 0.01,
            pattern: true,
            cut: true,
        }
    }
}

/// A candidate and its evaluation.
#[derive(Clone)]
struct Trial {
    params: ChassisControllerParams,
    score: Score,
    failing: Vec<usize>,
}

/// The search's state: the best so far and the evaluations spent.
struct Search<'a, F> {
    objective: &'a Objective<'a>,
    best: ChassisControllerParams,
    best_score: Score,
    /// The cases the best fails, run first in every evaluation.
    hard: Vec<usize>,
    /// Whether evaluations are cut against the best ([`evaluate`]).
    cut: bool,
    evaluation: usize,
    budget: usize,
    min_gain: f64,
    on_step: F,
}

impl<F: FnMut(&Step)> Search<'_, F> {
    /// Evaluates `knob` turned by `factor` on the best: the trial and its score, or `None` if
    /// the turn changes nothing or is not valid (which costs no evaluation).
    fn evaluate(&mut self, knob: &Knob, factor: f64) -> Result<Option<Trial>, SimError> {
        let Some(trial) = knob.apply(&self.best, factor) else {
            return Ok(None);
        };
        self.evaluate_params(trial, knob.name, factor).map(Some)
    }

    /// Evaluates `trial` (labelled `knob` and `factor` in its step), cut against the best
    /// unless the settings say not to.
    fn evaluate_params(
        &mut self,
        trial: ChassisControllerParams,
        knob: &'static str,
        factor: f64,
    ) -> Result<Trial, SimError> {
        let bound = Bound {
            best: self.best_score,
            min_gain: self.min_gain,
        };
        let bound = self.cut.then_some(&bound);
        let evaluation = self.objective.evaluate(&trial, bound, &self.hard)?;
        let score = evaluation.score;
        self.evaluation += 1;
        (self.on_step)(&Step {
            evaluation: self.evaluation,
            knob: Some(knob),
            factor,
            score,
            accepted: score.beats_by(&self.best_score, self.min_gain),
            cases: self.objective.cases(),
            runs: score.cut.unwrap_or(self.objective.case_count()),
        });
        Ok(Trial {
            params: trial,
            score,
            failing: evaluation.failing,
        })
    }

    /// The pattern move after a sweep that improved: the change of the whole sweep, from
    /// `before` to the best, made once more (each changed entry times its own ratio), and
    /// again while that keeps beating the best. Whether the best changed.
    fn pattern(&mut self, before: &ChassisControllerParams) -> Result<bool, SimError> {
        let mut from = before.clone();
        let mut improved = false;
        while !self.spent() {
            let Some(trial) = extrapolated(&from, &self.best) else {
                break;
            };
            let trial = self.evaluate_params(trial, PATTERN, 1.0)?;
            let previous = self.best.clone();
            if !self.accept(Some(trial)) {
                break;
            }
            from = previous;
            improved = true;
        }
        Ok(improved)
    }

    /// Makes `trial` the best if it beats it by more than `min_gain`; whether it did.
    fn accept(&mut self, trial: Option<Trial>) -> bool {
        match trial {
            Some(trial) if trial.score.beats_by(&self.best_score, self.min_gain) => {
                (self.best, self.best_score) = (trial.params, trial.score);
                self.hard = trial.failing;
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
        let up_perfect = up.as_ref().is_some_and(|t| t.score.is_perfect());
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
        // A cut evaluation cannot beat the best, so it never wins over one that was not cut
        // (the choice is then the one the full scores would make whenever it matters).
        let up_better = match (&up, &down) {
            (Some(u), Some(d)) => match (u.score.cut, d.score.cut) {
                (None, Some(_)) => true,
                (Some(_), None) => false,
                _ => !d.score.beats(&u.score),
            },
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
/// improves); with `pattern`, a sweep that improved is followed by its pattern move (the
/// sweep's whole change made again, Hooke and Jeeves' step); after a sweep without
/// improvement the factor becomes its square root. Stops at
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
    let first = objective.evaluate(start, None, &[])?;
    let best_score = first.score;
    on_step(&Step {
        evaluation: 1,
        knob: None,
        factor: 1.0,
        score: best_score,
        accepted: true,
        cases: objective.cases(),
        runs: objective.case_count(),
    });
    let mut search = Search {
        objective,
        best: start.clone(),
        best_score,
        hard: first.failing,
        cut: settings.cut,
        evaluation: 1,
        budget: settings.budget,
        min_gain: settings.min_gain,
        on_step,
    };
    let mut factor = settings.factor;
    while !search.spent() && factor >= settings.min_factor {
        let before = search.best.clone();
        let mut improved = false;
        for knob in knobs {
            improved |= search.turn(knob, factor, settings.follow)?;
        }
        if improved && settings.pattern {
            search.pattern(&before)?;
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
            cut: None,
        };
        assert!(s(true, 1, 9.0).beats(&s(false, 10, 0.0)));
        assert!(s(true, 6, 9.0).beats(&s(true, 5, 0.0)));
        assert!(s(true, 5, 1.0).beats(&s(true, 5, 2.0)));
        assert!(!s(true, 5, 2.0).beats(&s(true, 5, 2.0)));
    }

    /// Guppy's shipped file with the team's gains (velocity P 20000 / 1000, pose [300, 0, 12]
    /// / [100, 0, 10]), far off.
    fn team() -> ChassisControllerParams {
        let mut p = guppy_config::Vehicle::Guppy
            .params()
            .expect("shipped params")
            .params;
        p.pid_gains_vel_linear.p = 20000.0;
        (p.pid_gains_vel_linear.i, p.pid_gains_vel_linear.d) = (0.0, 0.0);
        (p.pid_gains_vel_angular.p, p.pid_gains_vel_angular.i) = (1000.0, 0.0);
        p.pid_gains_vel_angular.d = 0.0;
        p.pid_gains_pose_linear.p = 300.0;
        (p.pid_gains_pose_linear.i, p.pid_gains_pose_linear.d) = (0.0, 12.0);
        p.pid_gains_pose_angular.p = 100.0;
        (p.pid_gains_pose_angular.i, p.pid_gains_pose_angular.d) = (0.0, 10.0);
        p
    }

    /// The cut changes the cost of a search, not its path: from the shipped gains on a small
    /// set that some of its models fail (two scenarios, four models with 0.2 to 0.8 s of
    /// thruster lag), the same evaluations with the same verdicts and the same result, with
    /// some evaluations cut.
    #[test]
    fn cutting_evaluations_keeps_the_search_path() {
        let nominal = guppy_sim::load_builtin(guppy_sim::SimVehicle::Guppy)
            .expect("built-in vehicle")
            .config;
        let start = guppy_config::Vehicle::Guppy
            .params()
            .expect("shipped params")
            .params;
        let settings = scenario::LoopSettings::defaults(start.motor_count()).expect("settings");
        let kinds = [
            scenario::ScenarioKind::Release,
            scenario::ScenarioKind::Steps,
        ];
        let run = RobustRun {
            params: &start,
            nominal: &nominal,
            settings: &settings,
            kinds: &kinds,
            spread: crate::robust::Spread {
                thruster_lag_s: crate::robust::Range {
                    low: 0.2,
                    high: 0.8,
                },
                ..Default::default()
            },
            seed: 0,
            threads: 2,
        };
        let objective = Objective::Robust { run, models: 4 };
        let search = |cut: bool| {
            let mut steps = Vec::new();
            let settings = SearchSettings {
                cut,
                ..SearchSettings::guppy_tune(6)
            };
            let best = coordinate_search(&objective, &start, &KNOBS[..2], settings, |s| {
                steps.push((s.knob, s.factor, s.accepted, s.runs, s.score.cut));
            })
            .expect("runs");
            (best, steps)
        };
        let (full, full_steps) = search(false);
        let (cut, cut_steps) = search(true);
        assert_eq!(full, cut);
        assert_eq!(full_steps.len(), cut_steps.len());
        for (f, c) in full_steps.iter().zip(&cut_steps) {
            assert_eq!(
                (f.0, f.1, f.2),
                (c.0, c.1, c.2),
                "{full_steps:?} / {cut_steps:?}"
            );
        }
        assert!(full_steps.iter().all(|s| s.4.is_none() && s.3 == 5));
        let (cut_runs, full_runs): (usize, usize) = (
            cut_steps.iter().map(|s| s.3).sum(),
            full_steps.iter().map(|s| s.3).sum(),
        );
        assert!(
            cut_runs < full_runs,
            "some evaluations were cut: {cut_steps:?}"
        );
    }

    #[test]
    fn the_pattern_move_repeats_the_change_of_the_sweep() {
        let before = team();
        let mut best = before.clone();
        best.pid_gains_vel_linear.p /= 4.0;
        best.pid_gains_pose_angular.d *= 2.0;
        let next = extrapolated(&before, &best).expect("a move");
        assert_eq!(
            next.pid_gains_vel_linear.p,
            before.pid_gains_vel_linear.p / 16.0
        );
        assert_eq!(
            next.pid_gains_pose_angular.d,
            before.pid_gains_pose_angular.d * 4.0
        );
        let mut unchanged = next.clone();
        unchanged.pid_gains_vel_linear.p = before.pid_gains_vel_linear.p;
        unchanged.pid_gains_pose_angular.d = before.pid_gains_pose_angular.d;
        assert_eq!(unchanged, before, "nothing else moved");
        assert!(
            extrapolated(&before, &before).is_none(),
            "no change, no move"
        );
        // A term that started from zero has no ratio to repeat.
        let mut from_zero = before.clone();
        from_zero.pid_gains_vel_linear.i = 10.0;
        assert!(extrapolated(&before, &from_zero).is_none());
    }
}
