//! Gain search with the robustness set as the objective: a multiplicative coordinate search
//! over a few knobs of the controller's parameters (each scales a group of gains or limits),
//! judged on the nominal model and on the models of a [`RobustRun`]. The objective ranks, in
//! order: every scenario passing on the nominal model, the number of models passing every
//! scenario, then the summed shortfall of the failing metrics (each relative to its threshold,
//! at most 1), so that a change that brings failing models closer to passing counts.
//!
//! Seeded and deterministic like the set itself; what it costs is one robustness run per
//! evaluation. `guppy sim --robust N --tune EVALS` drives it.

use guppy_control::params::ChassisControllerParams;

use crate::SimError;
use crate::robust::RobustRun;
use crate::scenario::{self, Metric, Threshold};

/// One knob: a name and how a factor applies to the parameters.
#[derive(Clone, Copy)]
pub struct Knob {
    /// What it scales (printed).
    pub name: &'static str,
    /// Multiplies the knob's parameters by the factor.
    pub apply: fn(&mut ChassisControllerParams, f64),
}

impl std::fmt::Debug for Knob {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name)
    }
}

fn scale_axes(values: &mut nalgebra::Vector6<f64>, axes: std::ops::Range<usize>, factor: f64) {
    for k in axes {
        values[k] *= factor;
    }
}

/// The knobs the search turns: each PID gain of the four loops that the shipped files use, the
/// shaping limits (linear, angular: acceleration and jerk together), the linear drag
/// feed-forward and the hold capture speed (a lower one captures the release target nearer
/// where the vehicle stops). The order is that of the remaining failures on the shipped
/// vehicles' robustness sets: overshoot first (the derivative and integral of the angular
/// loop, the shaping), then the rest.
pub const KNOBS: [Knob; 14] = [
    Knob {
        name: "velocity angular D",
        apply: |p, f| p.pid_gains_vel_angular.d *= f,
    },
    Knob {
        name: "velocity angular I",
        apply: |p, f| p.pid_gains_vel_angular.i *= f,
    },
    Knob {
        name: "angular shaping",
        apply: |p, f| {
            scale_axes(&mut p.velocity_acceleration_limit, 3..6, f);
            scale_axes(&mut p.velocity_jerk_limit, 3..6, f);
        },
    },
    Knob {
        name: "linear shaping",
        apply: |p, f| {
            scale_axes(&mut p.velocity_acceleration_limit, 0..3, f);
            scale_axes(&mut p.velocity_jerk_limit, 0..3, f);
        },
    },
    Knob {
        name: "velocity linear D",
        apply: |p, f| p.pid_gains_vel_linear.d *= f,
    },
    Knob {
        name: "velocity linear P",
        apply: |p, f| p.pid_gains_vel_linear.p *= f,
    },
    Knob {
        name: "pose linear P",
        apply: |p, f| p.pid_gains_pose_linear.p *= f,
    },
    Knob {
        name: "pose angular P",
        apply: |p, f| p.pid_gains_pose_angular.p *= f,
    },
    Knob {
        name: "pose linear I",
        apply: |p, f| p.pid_gains_pose_linear.i *= f,
    },
    Knob {
        name: "pose angular I",
        apply: |p, f| p.pid_gains_pose_angular.i *= f,
    },
    Knob {
        name: "linear drag areas",
        apply: |p, f| scale_axes(&mut p.drag_areas, 0..3, f),
    },
    Knob {
        name: "velocity linear I",
        apply: |p, f| p.pid_gains_vel_linear.i *= f,
    },
    Knob {
        name: "velocity angular P",
        apply: |p, f| p.pid_gains_vel_angular.p *= f,
    },
    Knob {
        name: "hold capture speed",
        apply: |p, f| p.hold_capture_speed *= f,
    },
];

/// How good a parameter set is; see the module documentation for the order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// Every scenario passes on the nominal model.
    pub nominal_passes: bool,
    /// Models passing every scenario.
    pub passed: usize,
    /// Models in the set.
    pub models: usize,
    /// Summed relative shortfall of the failing metrics over the set and the nominal model.
    pub shortfall: f64,
}

impl Score {
    /// Whether this ranks above `other`.
    pub fn beats(&self, other: &Score) -> bool {
        (self.nominal_passes, self.passed) > (other.nominal_passes, other.passed)
            || ((self.nominal_passes, self.passed) == (other.nominal_passes, other.passed)
                && self.shortfall < other.shortfall)
    }

    /// Fraction of the set passing every scenario.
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
    /// Whether they became the best so far.
    pub accepted: bool,
}
impl std::fmt::Display for Step {
    /// One line per evaluation: number, knob, factor, nominal verdict, pass fraction,
    /// shortfall, and a mark when it became the best.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:>3} {:<20} x{:<6.3} nominal {} {:>5.1} % shortfall {:>8.3}{}",
            self.evaluation,
            self.knob.unwrap_or("start"),
            self.factor,
            if self.score.nominal_passes {
                "pass"
            } else {
                "FAIL"
            },
            self.score.pass_fraction() * 100.0,
            self.score.shortfall,
            if self.accepted { "  <- best" } else { "" }
        )
    }
}

/// The parameters the search changes, as params-file lines (`name: [v, ...]`), after a
/// comment line with the search's result on `models` models.
pub fn tuned_lines(best: &ChassisControllerParams, score: &Score, models: u64) -> String {
    let list = |v: &[f64]| {
        let items: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
        format!("[{}]", items.join(", "))
    };
    let verdict = if score.nominal_passes {
        "passes"
    } else {
        "FAILS"
    };
    let mut lines = vec![format!(
        "# best of the search: nominal {verdict}, {:.1} % of {models} models pass every scenario",
        score.pass_fraction() * 100.0
    )];
    for (name, gains) in best.pid_gains() {
        lines.push(format!("{name}: {}", list(&gains.to_array())));
    }
    for (name, values) in [
        (
            "velocity_acceleration_limit",
            &best.velocity_acceleration_limit,
        ),
        ("velocity_jerk_limit", &best.velocity_jerk_limit),
        ("drag_areas", &best.drag_areas),
        ("hold_capture_speed", &best.hold_capture_speed),
    ] {
        lines.push(format!("{name}: {}", list(values.as_slice())));
    }
    lines.join("\n") + "\n"
}

/// The search's settings.
#[derive(Clone, Copy, Debug)]
pub struct SearchSettings {
    /// Models per evaluation.
    pub models: u64,
    /// Evaluations at most, the starting point included.
    pub budget: usize,
    /// First factor tried on each knob (and its inverse), > 1.
    pub factor: f64,
    /// The search stops when the factor has shrunk below this (> 1).
    pub min_factor: f64,
}

/// Coordinate search from `run.params`: each knob in turn times `factor`, then divided by
/// it, keeping what beats the best so far; after a sweep without improvement the factor
/// becomes its square root. Stops at the budget or the smallest factor. `on_step` sees every
/// evaluation. Returns the best parameters and their score.
pub fn coordinate_search(
    run: &RobustRun,
    knobs: &[Knob],
    settings: SearchSettings,
    mut on_step: impl FnMut(&Step),
) -> Result<(ChassisControllerParams, Score), SimError> {
    let mut best = run.params.clone();
    let mut best_score = score(run, settings.models)?;
    let mut evaluation = 1;
    on_step(&Step {
        evaluation,
        knob: None,
        factor: 1.0,
        score: best_score,
        accepted: true,
    });
    let mut factor = settings.factor;
    while evaluation < settings.budget && factor >= settings.min_factor {
        let mut improved = false;
        for knob in knobs {
            for f in [factor, 1.0 / factor] {
                if evaluation >= settings.budget {
                    break;
                }
                let mut trial = best.clone();
                (knob.apply)(&mut trial, f);
                if trial.validate().is_err() {
                    continue;
                }
                let trial_score = score(
                    &RobustRun {
                        params: &trial,
                        ..*run
                    },
                    settings.models,
                )?;
                evaluation += 1;
                let accepted = trial_score.beats(&best_score);
                on_step(&Step {
                    evaluation,
                    knob: Some(knob.name),
                    factor: f,
                    score: trial_score,
                    accepted,
                });
                if accepted {
                    (best, best_score, improved) = (trial, trial_score, true);
                    // The other direction cannot be better too, take the next knob.
                    break;
                }
            }
        }
        if !improved {
            factor = factor.sqrt();
        }
    }
    Ok((best, best_score))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metric(value: f64, threshold: Threshold) -> Metric {
        Metric {
            name: "m".to_owned(),
            value,
            threshold: Some(threshold),
        }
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
