//! The set-up of `guppy tune` and of the Python package's `tune` (in one place, so both
//! search the same objective and write the same file): the options checked
//! ([`TuneOptions`]), the spread of the model set from the uncertainty file beside the model
//! ([`spread`]), the seeds, the set and the budget built from them ([`TunePlan`]), the search
//! run, the verdict over the seeds, and the params text with the tuned lines rewritten
//! ([`tuned_text`]).

use std::path::Path;

use guppy_config::rewrite::{self, RewriteError, Rewritten};
use guppy_control::params::ChassisControllerParams;
use guppy_sim::SimConfig;
use guppy_sim::scenario::{LoopSettings, ScenarioKind};

use super::seeds::{DEFAULT_MARGIN, SeedsRun};
use super::{KNOBS, Score, SearchSettings, Step, TuneError, TuneJob, Tuned, seeds_score, tune};
use crate::robust::{RobustRun, Spread, Uncertainty, UncertaintyError, uncertainty_path};

/// The most seeds accepted (each costs a run of every scenario per evaluation).
pub const MAX_SEEDS: u64 = 100;
/// The most perturbed models accepted in the set.
pub const MAX_MODELS: u64 = 1000;
/// Models of the set the default search ranks gains by: enough that a gain passing all of
/// them passes about 95 % of a fresh set (the chance that a model failing 1 in 20 of sets is
/// missed by all 20 is 36 %; failing 1 in 10, 12 %), few enough for 15 minutes on two cores.
pub const DEFAULT_MODELS: u64 = 20;
/// Evaluations the set search spends by default (on the model alone:
/// [`SearchSettings::DEFAULT_BUDGET`]).
pub const DEFAULT_SET_BUDGET: usize = 60;
/// Seeds of the before/after table by default.
pub const DEFAULT_SEEDS: u64 = 3;

/// How to search (`guppy tune`'s flags of the same names).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TuneOptions {
    /// Seeds (sensor noise, current variation) of the before/after table, and of every
    /// evaluation when `single_model`; 1 to [`MAX_SEEDS`].
    pub seeds: u64,
    /// First seed (the others follow it), also the set's seed; None: the model's own.
    pub seed: Option<u64>,
    /// Evaluations at most, the start included; None: [`DEFAULT_SET_BUDGET`], or when
    /// `single_model` [`SearchSettings::DEFAULT_BUDGET`].
    pub budget: Option<usize>,
    /// Each judged metric must be within this fraction of its threshold, in (0, 1].
    pub margin: f64,
    /// Models of the set the search ranks gains by; 1 to [`MAX_MODELS`].
    pub robust: u64,
    /// Search on the model alone over the seeds instead of on the set.
    pub single_model: bool,
    /// Worker threads the runs use (at least 1).
    pub threads: usize,
}

impl Default for TuneOptions {
    /// `guppy tune`'s defaults, on every core.
    fn default() -> Self {
        Self {
            seeds: DEFAULT_SEEDS,
            seed: None,
            budget: None,
            margin: DEFAULT_MARGIN,
            robust: DEFAULT_MODELS,
            single_model: false,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

/// An option out of its range: which (its flag's name without the dashes), its value, the
/// rule.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{option} {value}: {rule}")]
pub struct OptionError {
    /// The option (`seeds`, `robust`, `budget`, `margin`, `threads`).
    pub option: &'static str,
    /// Its value as given.
    pub value: String,
    /// The rule it breaks.
    pub rule: String,
}

impl TuneOptions {
    /// Checks every option's range (before anything is read or run).
    pub fn check(&self) -> Result<(), OptionError> {
        let error = |option, value: &dyn ToString, rule: String| OptionError {
            option,
            value: value.to_string(),
            rule,
        };
        if !(1..=MAX_SEEDS).contains(&self.seeds) {
            return Err(error(
                "seeds",
                &self.seeds,
                format!("must be 1 to {MAX_SEEDS}"),
            ));
        }
        if !(1..=MAX_MODELS).contains(&self.robust) {
            let rule = format!("must be 1 to {MAX_MODELS}");
            return Err(error("robust", &self.robust, rule));
        }
        if self.budget == Some(0) {
            return Err(error("budget", &0, "must be at least 1".to_owned()));
        }
        if !(self.margin > 0.0 && self.margin <= 1.0) {
            return Err(error(
                "margin",
                &self.margin,
                "must be in (0, 1]".to_owned(),
            ));
        }
        if self.threads == 0 {
            return Err(error("threads", &0, "must be at least 1".to_owned()));
        }
        Ok(())
    }

    /// The evaluations the search may spend.
    pub fn budget(&self) -> usize {
        self.budget.unwrap_or(if self.single_model {
            SearchSettings::DEFAULT_BUDGET
        } else {
            DEFAULT_SET_BUDGET
        })
    }
}

/// The spread the set is drawn with, and where it came from: `MODEL.uncertainty.json` beside
/// `model` (the model file) if there is one, else the robustness set's spreads.
pub fn spread(model: Option<&Path>) -> Result<(Spread, String), UncertaintyError> {
    let Some(path) = model.map(uncertainty_path).filter(|p| p.exists()) else {
        return Ok((Spread::default(), "the robustness set's spreads".to_owned()));
    };
    let uncertainty = Uncertainty::read(&path)?;
    Ok((
        uncertainty.spread(),
        format!("spreads from {}", path.display()),
    ))
}

/// Everything a search runs on, owned: the start gains, the closed loop's settings, the
/// model, the seeds and the set's spread.
#[derive(Clone, Debug)]
pub struct TunePlan {
    /// The gains the search starts from.
    pub start: ChassisControllerParams,
    /// The node's settings the scenarios run with.
    pub settings: LoopSettings,
    /// The simulated vehicle tuned on.
    pub model: SimConfig,
    /// The options, checked.
    pub options: TuneOptions,
    /// The table's seeds: the first (`options.seed`, else the model's) and those after it.
    pub seeds: Vec<u64>,
    /// The set's spread and where it came from (see [`spread`]).
    pub spread: (Spread, String),
}

impl TunePlan {
    /// The plan, the options checked.
    pub fn new(
        start: ChassisControllerParams,
        settings: LoopSettings,
        model: SimConfig,
        spread: (Spread, String),
        options: TuneOptions,
    ) -> Result<Self, OptionError> {
        options.check()?;
        let first = options.seed.unwrap_or(model.seed);
        let seeds = (0..options.seeds).map(|k| first.wrapping_add(k)).collect();
        Ok(Self {
            start,
            settings,
            model,
            options,
            seeds,
            spread,
        })
    }

    /// The first seed, also the set's.
    pub fn first_seed(&self) -> u64 {
        self.seeds.first().copied().unwrap_or(self.model.seed)
    }

    /// The job: the seeds run, the set unless `single_model`, the budget.
    pub fn job(&self) -> TuneJob<'_> {
        let seeds = SeedsRun {
            model: &self.model,
            settings: &self.settings,
            kinds: &ScenarioKind::ALL,
            seeds: &self.seeds,
            margin: self.options.margin,
            threads: self.options.threads,
        };
        let set = (!self.options.single_model).then(|| {
            let run = RobustRun {
                params: &self.start,
                nominal: &self.model,
                settings: &self.settings,
                kinds: &ScenarioKind::ALL,
                spread: self.spread.0,
                seed: self.first_seed(),
                threads: self.options.threads,
            };
            (run, self.options.robust)
        });
        TuneJob {
            seeds,
            set,
            budget: self.options.budget(),
        }
    }

    /// What one evaluation runs, in words (`guppy tune`'s first line on stderr).
    pub fn objective(&self) -> String {
        let (kinds, first) = (ScenarioKind::ALL.len(), self.first_seed());
        if self.options.single_model {
            format!(
                "{kinds} scenarios x {} seeds ({first}..), margin {}",
                self.options.seeds, self.options.margin
            )
        } else {
            format!(
                "{kinds} scenarios on the model and {} models (set seed {first}, {})",
                self.options.robust, self.spread.1
            )
        }
    }

    /// Runs the search and the before/after runs (`on_step` sees every evaluation).
    pub fn run(&self, on_step: impl FnMut(&Step)) -> Result<Tuned, TuneError> {
        tune(&self.job(), &self.start, on_step)
    }

    /// How the tuned gains fare over the seeds, with the margin.
    pub fn verdict(&self, tuned: &Tuned) -> Score {
        seeds_score(&tuned.after, self.options.margin)
    }
}

/// The parameters the search may change, by name.
pub fn tuned_names() -> impl Iterator<Item = &'static str> {
    KNOBS
        .iter()
        .flat_map(|knob| knob.parameters.iter().map(|(name, _)| *name))
}

/// Checks, before the search, that params text `text` (file `source`, node `node_name`) sets
/// every parameter the search may change where [`tuned_text`] can replace it.
pub fn check_replaceable(text: &str, node_name: &str, source: &str) -> Result<(), RewriteError> {
    rewrite::check_replaceable(text, node_name, source, tuned_names())
}

/// Params text `text` (file `source`, node `node_name`) with only the lines of the parameters
/// whose values `tuned` changes rewritten, and which lines.
pub fn tuned_text(
    text: &str,
    node_name: &str,
    source: &str,
    tuned: &ChassisControllerParams,
) -> Result<Rewritten, RewriteError> {
    rewrite::rewrite_params(text, node_name, source, tuned)
}

/// The `ros2 param set` line of each rewritten parameter, for node `node_name` running.
pub fn param_set_lines(
    node_name: &str,
    rewritten: &Rewritten,
    tuned: &ChassisControllerParams,
) -> Vec<String> {
    let values = guppy_config::ParamMapExt::to_param_map(tuned);
    let node = format!("/{}", node_name.trim_start_matches('/'));
    rewritten
        .lines
        .iter()
        .filter_map(|(name, _)| {
            let value = values.get(name)?;
            Some(format!("ros2 param set {node} {name} \"{value}\""))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_out_of_range_name_the_option_and_the_rule() {
        let bad = [
            (
                TuneOptions {
                    seeds: 0,
                    ..TuneOptions::default()
                },
                "seeds 0: must be 1 to 100",
            ),
            (
                TuneOptions {
                    robust: 1001,
                    ..TuneOptions::default()
                },
                "robust 1001: must be 1 to 1000",
            ),
            (
                TuneOptions {
                    budget: Some(0),
                    ..TuneOptions::default()
                },
                "budget 0: must be at least 1",
            ),
            (
                TuneOptions {
                    margin: 1.5,
                    ..TuneOptions::default()
                },
                "margin 1.5: must be in (0, 1]",
            ),
            (
                TuneOptions {
                    margin: f64::NAN,
                    ..TuneOptions::default()
                },
                "margin NaN: must be in (0, 1]",
            ),
            (
                TuneOptions {
                    threads: 0,
                    ..TuneOptions::default()
                },
                "threads 0: must be at least 1",
            ),
        ];
        for (options, expected) in bad {
            let error = options.check().expect_err(expected);
            assert_eq!(error.to_string(), expected);
        }
        assert_eq!(TuneOptions::default().check(), Ok(()));
    }

    #[test]
    fn the_budget_defaults_to_the_objective_s() {
        let set = TuneOptions::default();
        let single = TuneOptions {
            single_model: true,
            ..set
        };
        assert_eq!(set.budget(), DEFAULT_SET_BUDGET);
        assert_eq!(single.budget(), SearchSettings::DEFAULT_BUDGET);
        assert_eq!(
            TuneOptions {
                budget: Some(7),
                ..single
            }
            .budget(),
            7
        );
    }

    #[test]
    fn without_an_uncertainty_file_the_set_s_spreads_are_used() {
        let (spread, source) = spread(None).expect("no file to read");
        assert_eq!(spread, Spread::default());
        assert_eq!(source, "the robustness set's spreads");
    }
}
