//! `guppy tune`'s whole job ([`tune`]): the search under the policy
//! [`SearchSettings::guppy_tune`] (with a model set: first a screening search on the model
//! alone, then the search on the set from its result), then the start and the tuned gains run
//! over the seeds (the before/after table) and, with a set, on the whole set.

use guppy_control::params::ChassisControllerParams;
use guppy_sim::SimError;
use guppy_sim::scenario::ScenarioResult;

use super::{KNOBS, Objective, SearchSettings, SeedsRun, Step, coordinate_search, rounded};
use crate::robust::{RobustReport, RobustRun};

/// Evaluations at most of the screening search that comes before a set's (on the model
/// alone and the first seed, with the margin): from the team's gains on Guppy it ends, every
/// metric within the margin, after about 90.
pub const SCREEN_BUDGET: usize = 100;

/// What to tune and on what.
#[derive(Clone, Copy, Debug)]
pub struct TuneJob<'a> {
    /// The scenarios on one model over several seeds: the before/after table's runs, and the
    /// objective when there is no model set.
    pub seeds: SeedsRun<'a>,
    /// The model set and how many models of it the objective runs (`guppy tune --robust N`).
    pub set: Option<(RobustRun<'a>, u64)>,
    /// Evaluations at most, the start included, of the search on the set (or, without a set,
    /// on the seeds); the screening search before a set's has its own [`SCREEN_BUDGET`].
    pub budget: usize,
}

/// What the job found.
#[derive(Clone, Debug)]
pub struct Tuned {
    /// The best parameters, rounded as they are written to the file.
    pub params: ChassisControllerParams,
    /// Per seed, the scenarios with the start gains.
    pub before: Vec<Vec<ScenarioResult>>,
    /// Per seed, the scenarios with the tuned gains.
    pub after: Vec<Vec<ScenarioResult>>,
    /// With a model set: the whole set run with the start and with the tuned gains.
    pub set: Option<SetOutcome>,
    /// Evaluations the searches made, each start included.
    pub evaluations: usize,
    /// Cases the search ran (each every scenario on one model or seed; a cut evaluation
    /// counts the cases it ran).
    pub runs: usize,
}

/// A model set run with the start and with the tuned gains (as rounded for the file).
#[derive(Clone, Debug, PartialEq)]
pub struct SetOutcome {
    /// Models in the set (the nominal model not counted).
    pub models: u64,
    /// With the start gains.
    pub before: RobustReport,
    /// With the tuned gains.
    pub after: RobustReport,
}

impl SetOutcome {
    /// The fraction of the set passing every scenario, before and after (0 to 1).
    pub fn fractions(&self) -> (f64, f64) {
        (self.before.pass_fraction(), self.after.pass_fraction())
    }
}

/// Where the job failed: the stage, and the simulation error as its source (boxed: a
/// `SimError` is large, and the source stays a `SimError` for the exit status's kind check).
#[derive(Debug)]
pub struct TuneError {
    /// The stage that failed.
    pub stage: TuneStage,
    source: Box<SimError>,
}

/// The stages of [`tune`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TuneStage {
    /// An evaluation of the search.
    Search,
    /// The table's runs with the start gains.
    StartTable,
    /// The table's runs with the tuned gains.
    TunedTable,
    /// The model set with the start and the tuned gains.
    Set,
}

impl TuneError {
    fn at(stage: TuneStage) -> impl FnOnce(SimError) -> Self {
        move |source| Self {
            stage,
            source: Box::new(source),
        }
    }
}

impl std::fmt::Display for TuneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self.stage {
            TuneStage::Search => "gain search",
            TuneStage::StartTable => "the scenarios with the start gains",
            TuneStage::TunedTable => "the scenarios with the tuned gains",
            TuneStage::Set => "the model set with the start and the tuned gains",
        })
    }
}

impl std::error::Error for TuneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(self.source.as_ref())
    }
}

/// Searches from `start` (`on_step` sees every evaluation), then runs the table's scenarios
/// with the start and the tuned gains and, with a model set, the whole set with each.
pub fn tune(
    job: &TuneJob,
    start: &ChassisControllerParams,
    mut on_step: impl FnMut(&Step),
) -> Result<Tuned, TuneError> {
    let (mut evaluations, mut runs) = (0, 0);
    let mut search = |objective: &Objective, from: &ChassisControllerParams, budget| {
        let settings = SearchSettings::guppy_tune(budget);
        coordinate_search(objective, from, KNOBS, settings, |step| {
            evaluations += 1;
            runs += step.runs;
            on_step(step);
        })
        .map(|(best, _)| best)
        .map_err(TuneError::at(TuneStage::Search))
    };
    let best = match job.set {
        None => search(&Objective::Seeds(job.seeds), start, job.budget)?,
        Some((run, models)) => {
            // Screening: gains far off fail the nominal model, and then every model of the set
            // fails and no evaluation can be cut; on the model alone and one seed, an
            // evaluation costs one model run instead of N + 1.
            let first = job.seeds.seeds.get(..1).unwrap_or(job.seeds.seeds);
            let screen = Objective::Seeds(SeedsRun {
                seeds: first,
                ..job.seeds
            });
            let screened = search(&screen, start, SCREEN_BUDGET)?;
            search(&Objective::Robust { run, models }, &screened, job.budget)?
        }
    };
    let params = rounded(start, &best);
    let before = job
        .seeds
        .run(start)
        .map_err(TuneError::at(TuneStage::StartTable))?;
    let after = job
        .seeds
        .run(&params)
        .map_err(TuneError::at(TuneStage::TunedTable))?;
    let set = match job.set {
        Some((run, models)) => {
            let on = |params| RobustRun { params, ..run }.run(models);
            Some(SetOutcome {
                models,
                before: on(start).map_err(TuneError::at(TuneStage::Set))?,
                after: on(&params).map_err(TuneError::at(TuneStage::Set))?,
            })
        }
        None => None,
    };
    Ok(Tuned {
        params,
        before,
        after,
        set,
        evaluations,
        runs,
    })
}

#[cfg(test)]
mod tests {
    use std::error::Error;

    use super::*;

    #[test]
    fn the_error_names_its_stage_and_its_source_is_the_simulation_error() {
        let error = TuneError::at(TuneStage::TunedTable)(SimError::InvalidParameter {
            name: "motor count".to_owned(),
            value: "0".to_owned(),
            rule: "at least 1".to_owned(),
        });
        assert_eq!(error.to_string(), "the scenarios with the tuned gains");
        let source = error.source().expect("a source");
        assert!(source.is::<SimError>(), "{source}");
        assert!(source.to_string().contains("motor count"), "{source}");
    }
}
