//! One evaluation of the search, cut short once it cannot beat the best.
//!
//! An objective's score is made of cases (the nominal model and the set's models, or the
//! seeds), each judged on its own: whether it keeps the first rank (every scenario passing on
//! the nominal model, or on a seed without the margin), whether it counts as a passing case,
//! and its shortfall. The counts only fall and the shortfall only grows as cases are added, so
//! after each case the best the candidate can still reach is known: when even that does not
//! beat the best so far by the search's rule ([`super::Score::beats_by`]), the rest is not run.
//! A cut evaluation is never accepted, and one that is not cut is the full objective, so the
//! search takes the same path as without the cut, only sooner.
//!
//! The cases run in an order the caller gives: those the best failed first (a candidate close
//! to the best most likely fails those too), which is what makes the cut come early.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use guppy_sim::SimError;

use super::Score;

/// One case's verdict.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CaseOutcome {
    /// It keeps the first rank (every scenario passes on it).
    pub nominal_passes: bool,
    /// It counts as a passing case (`None`: not a counted case, as the nominal model of a set).
    pub passes: Option<bool>,
    /// Its summed shortfall.
    pub shortfall: f64,
}

/// The best score so far and the search's noise rule, against which an evaluation is cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// The score to beat.
    pub best: Score,
    /// The fraction of its shortfall a candidate must gain to beat it on shortfall alone.
    pub min_gain: f64,
}

/// The cases run so far.
#[derive(Clone, Copy, Debug)]
struct Tally {
    nominal_passes: bool,
    passed: usize,
    shortfall: f64,
    counted_left: usize,
    run: usize,
}

impl Tally {
    fn add(&mut self, case: &CaseOutcome) {
        self.nominal_passes &= case.nominal_passes;
        if let Some(passes) = case.passes {
            self.passed += usize::from(passes);
            self.counted_left = self.counted_left.saturating_sub(1);
        }
        self.shortfall += case.shortfall;
        self.run += 1;
    }
}

impl Bound {
    /// Whether a candidate at `tally` can no longer beat the best: even if every counted case
    /// left passes with no shortfall, its counts are below the best's, or equal with a
    /// shortfall already too large. The shortfall test keeps a small slack, so that the order
    /// in which the cases were summed never decides it.
    fn cannot_beat(&self, tally: &Tally) -> bool {
        let best = (self.best.nominal_passes, self.best.passed);
        let most = (tally.nominal_passes, tally.passed + tally.counted_left);
        let to_beat = self.best.shortfall * (1.0 - self.min_gain);
        let slack = 1e-9 * self.best.shortfall.abs().max(1.0);
        most < best || (most == best && tally.shortfall >= to_beat + slack)
    }
}

/// What the workers share: the tally, each case's outcome with its index, the first error.
struct Shared {
    tally: Tally,
    cases: Vec<(usize, CaseOutcome)>,
    error: Option<SimError>,
}

/// What an evaluation found.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Its score; with [`Score::cut`] set, that of the cases run.
    pub score: Score,
    /// The cases (indices as `job` takes them) that did not pass, in index order.
    pub failing: Vec<usize>,
}

/// Runs `job(order[0])`, `job(order[1])`, ... on `threads` workers (each takes the next case
/// when it is free) until every case has run or, with a `bound`, the candidate cannot beat
/// it. `counted` cases of `order` count toward the passing ones. The score of a full run
/// sums the cases in index order, so it does not depend on which worker ran what.
pub fn evaluate_cases(
    order: &[usize],
    counted: usize,
    threads: usize,
    bound: Option<&Bound>,
    job: impl Fn(usize) -> Result<CaseOutcome, SimError> + Sync,
) -> Result<Evaluation, SimError> {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let start = Tally {
        nominal_passes: true,
        passed: 0,
        shortfall: 0.0,
        counted_left: counted,
        run: 0,
    };
    let state = Mutex::new(Shared {
        tally: start,
        cases: Vec::with_capacity(order.len()),
        error: None,
    });
    let work = || {
        loop {
            let slot = next.fetch_add(1, Ordering::Relaxed);
            if slot >= order.len() || stop.load(Ordering::Relaxed) {
                return;
            }
            let outcome = job(order[slot]);
            let Ok(mut state) = state.lock() else {
                return;
            };
            match outcome {
                Ok(case) => {
                    state.tally.add(&case);
                    state.cases.push((order[slot], case));
                    if bound.is_some_and(|b| b.cannot_beat(&state.tally)) {
                        stop.store(true, Ordering::Relaxed);
                    }
                }
                Err(error) => {
                    state.error.get_or_insert(error);
                    stop.store(true, Ordering::Relaxed);
                }
            }
        }
    };
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(work);
        }
    });
    let Shared {
        tally,
        mut cases,
        error,
    } = state.into_inner().unwrap_or_else(|e| e.into_inner());
    if let Some(error) = error {
        return Err(error);
    }
    cases.sort_by_key(|(index, _)| *index);
    let cut = cases.len() < order.len();
    let failing = cases
        .iter()
        .filter(|(_, c)| !c.nominal_passes || c.passes == Some(false))
        .map(|(index, _)| *index)
        .collect();
    Ok(Evaluation {
        score: Score {
            nominal_passes: tally.nominal_passes,
            passed: tally.passed,
            models: counted,
            shortfall: cases.iter().map(|(_, c)| c.shortfall).sum(),
            cut: cut.then_some(tally.run),
        },
        failing,
    })
}

/// `0..count` with `first` (those in range, in their order, without repeats) moved to the
/// front.
pub fn hard_first(count: usize, first: &[usize]) -> Vec<usize> {
    let mut order: Vec<usize> = Vec::with_capacity(count);
    for &index in first {
        if index < count && !order.contains(&index) {
            order.push(index);
        }
    }
    order.extend((0..count).filter(|index| !first.contains(index)));
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(nominal_passes: bool, passes: bool, shortfall: f64) -> CaseOutcome {
        CaseOutcome {
            nominal_passes,
            passes: Some(passes),
            shortfall,
        }
    }

    fn best(passed: usize, shortfall: f64) -> Bound {
        Bound {
            best: Score {
                nominal_passes: true,
                passed,
                models: 6,
                shortfall,
                cut: None,
            },
            min_gain: 0.01,
        }
    }

    /// Six cases: 0 and 3 fail.
    fn cases(index: usize) -> Result<CaseOutcome, SimError> {
        Ok(match index {
            0 | 3 => case(true, false, 1.0),
            _ => case(true, true, 0.0),
        })
    }

    #[test]
    fn without_a_bound_every_case_runs_and_sums_in_index_order() {
        let order = hard_first(6, &[3, 5, 3, 9]);
        assert_eq!(order, vec![3, 5, 0, 1, 2, 4]);
        for threads in [1, 2, 4] {
            let e = evaluate_cases(&order, 6, threads, None, cases).expect("runs");
            assert_eq!(e.score.cut, None);
            assert_eq!((e.score.passed, e.score.shortfall), (4, 2.0));
            assert_eq!(e.failing, vec![0, 3]);
        }
    }

    #[test]
    fn a_candidate_that_cannot_beat_the_best_is_cut_and_one_that_can_is_not() {
        // The best passes 5 of 6 with a shortfall of 0.5: after case 3 fails, at most 5 can
        // pass, with a shortfall of at least 1.
        let order = hard_first(6, &[3, 0]);
        let e = evaluate_cases(&order, 6, 1, Some(&best(5, 0.5)), cases).expect("runs");
        assert_eq!(e.score.cut, Some(1), "stopped after the first failing case");
        assert!(!e.score.beats_by(&best(5, 0.5).best, 0.01));
        // The best passes 4 with more shortfall: the candidate may beat it, so all cases run.
        let e = evaluate_cases(&order, 6, 1, Some(&best(4, 3.0)), cases).expect("runs");
        assert_eq!(e.score.cut, None);
        assert!(e.score.beats_by(&best(4, 3.0).best, 0.01));
        // Equal counts and a shortfall already at the best's: cut.
        let e = evaluate_cases(&order, 6, 1, Some(&best(4, 2.0)), cases).expect("runs");
        assert_eq!(e.score.cut, Some(2));
    }

    #[test]
    fn a_failing_nominal_case_cuts_against_a_best_that_passes_it() {
        let order = hard_first(3, &[]);
        let job = |index: usize| {
            Ok(CaseOutcome {
                nominal_passes: index != 0,
                passes: (index > 0).then_some(true),
                shortfall: 0.0,
            })
        };
        let e = evaluate_cases(&order, 2, 1, Some(&best(0, 9.0)), job).expect("runs");
        assert_eq!(e.score.cut, Some(1));
        assert!(!e.score.nominal_passes);
        assert_eq!(e.failing, vec![0]);
    }

    #[test]
    fn an_error_is_returned() {
        let job = |index: usize| {
            if index == 2 {
                Err(SimError::InvalidParameter {
                    name: "x".into(),
                    value: "1".into(),
                    rule: "r".into(),
                })
            } else {
                cases(index)
            }
        };
        assert!(evaluate_cases(&hard_first(6, &[]), 6, 2, None, job).is_err());
    }
}
