//! `guppy tune`'s whole job ([`tune`]): the search under the policy
//! [`SearchSettings::guppy_tune`], then the start and the tuned gains run over the seeds (the
//! before/after table), and with a model set its pass fraction before and after.

use guppy_control::params::ChassisControllerParams;
use guppy_sim::SimError;
use guppy_sim::scenario::ScenarioResult;

use super::{KNOBS, Objective, SearchSettings, SeedsRun, Step, coordinate_search, rounded};
use crate::robust::RobustRun;

/// What to tune and on what.
#[derive(Clone, Copy, Debug)]
pub struct TuneJob<'a> {
    /// The scenarios on one model over several seeds: the before/after table's runs, and the
    /// objective when there is no model set.
    pub seeds: SeedsRun<'a>,
    /// The model set and how many models of it the objective runs (`guppy tune --robust N`).
    pub set: Option<(RobustRun<'a>, u64)>,
    /// Evaluations at most, the start included.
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
    /// With a model set: the fraction passing every scenario before and after.
    pub set: Option<SetFractions>,
}

/// The share of a model set passing every scenario, with the start and the tuned gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetFractions {
    /// Models in the set.
    pub models: u64,
    /// With the start gains (0 to 1).
    pub before: f64,
    /// With the tuned gains, as rounded for the file (0 to 1).
    pub after: f64,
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
    /// The model set with the tuned gains.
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
            TuneStage::Set => "the model set with the tuned gains",
        })
    }
}

impl std::error::Error for TuneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(self.source.as_ref())
    }
}

/// Searches from `start` (`on_step` sees every evaluation), then runs the table's scenarios
/// with the start and the tuned gains and, with a model set, scores the tuned gains on it.
pub fn tune(
    job: &TuneJob,
    start: &ChassisControllerParams,
    mut on_step: impl FnMut(&Step),
) -> Result<Tuned, TuneError> {
    let objective = match job.set {
        Some((run, models)) => Objective::Robust { run, models },
        None => Objective::Seeds(job.seeds),
    };
    let settings = SearchSettings::guppy_tune(job.budget);
    // The first evaluation is the start's: its score is the set's "before".
    let mut start_score = None;
    let (best, _) = coordinate_search(&objective, start, KNOBS, settings, |step| {
        start_score.get_or_insert(step.score);
        on_step(step);
    })
    .map_err(TuneError::at(TuneStage::Search))?;
    let params = rounded(start, &best);
    let before = job
        .seeds
        .run(start)
        .map_err(TuneError::at(TuneStage::StartTable))?;
    let after = job
        .seeds
        .run(&params)
        .map_err(TuneError::at(TuneStage::TunedTable))?;
    let set = match (job.set, start_score) {
        (Some((_, models)), Some(start_score)) => Some(SetFractions {
            models,
            before: start_score.pass_fraction(),
            // The tuned values are rounded, so they are scored again as written.
            after: objective
                .score(&params)
                .map_err(TuneError::at(TuneStage::Set))?
                .pass_fraction(),
        }),
        _ => None,
    };
    Ok(Tuned {
        params,
        before,
        after,
        set,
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
