//! The search's knobs: each scales some entries of some parameters, named as the params file
//! names them, so a knob is one row of [`KNOBS`] and a tuned parameter is a line of the file.

use std::ops::Range;

use guppy_config::param_map::names::{
    DRAG_AREAS, HOLD_CAPTURE_SPEED, PID_GAINS_POSE_ANGULAR as POSE_ANG,
    PID_GAINS_POSE_LINEAR as POSE_LIN, PID_GAINS_VEL_ANGULAR as VEL_ANG,
    PID_GAINS_VEL_LINEAR as VEL_LIN, POSE_INTEGRAL_LIMIT, VELOCITY_ACCELERATION_LIMIT as ACCEL,
    VELOCITY_INTEGRAL_LIMIT, VELOCITY_JERK_LIMIT as JERK,
};
use guppy_config::{ParamMapExt, ParamValue};
use guppy_control::params::ChassisControllerParams;

/// How a knob's factor changes its entries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scaling {
    /// Each entry times the factor (a zero entry stays zero).
    Factor,
    /// A term of a `[P, I, D]` list: times the factor, except that a zero term turned up starts
    /// at `per_p` times the list's P (1/s for an I term, s for a D term), since no factor
    /// moves a zero.
    Term {
        /// The starting term per unit of P.
        per_p: f64,
    },
}

/// One knob: a name, the entries of the parameters it scales, and how.
#[derive(Clone, Copy, Debug)]
pub struct Knob {
    /// What it scales (printed).
    pub name: &'static str,
    /// Each parameter it scales (params-file name) with the entries of its list.
    pub parameters: &'static [(&'static str, Range<usize>)],
    /// How the factor applies.
    pub scaling: Scaling,
}

/// Entries of a `[P, I, D]` list.
const P: Range<usize> = 0..1;
const I: Range<usize> = 1..2;
const D: Range<usize> = 2..3;
const PID: Range<usize> = 0..3;
/// Entries of a per-axis list x, y, z, roll, pitch, yaw.
const LINEAR: Range<usize> = 0..3;
const ANGULAR: Range<usize> = 3..6;
const ALL: Range<usize> = 0..6;

/// Where a zero I term starts, per unit of P (1/s): an integral time of 2 s.
const I_PER_P: f64 = 0.5;
/// Where a zero D term starts, per unit of P (s): 20 ms of lead.
const D_PER_P: f64 = 0.02;

const fn factor(name: &'static str, parameters: &'static [(&'static str, Range<usize>)]) -> Knob {
    Knob {
        name,
        parameters,
        scaling: Scaling::Factor,
    }
}

const fn term(name: &'static str, parameter: &'static [(&'static str, Range<usize>)]) -> Knob {
    let per_p = if parameter[0].1.start == I.start {
        I_PER_P
    } else {
        D_PER_P
    };
    Knob {
        name,
        parameters: parameter,
        scaling: Scaling::Term { per_p },
    }
}

/// The knobs the search turns, in the order of a sweep: the velocity loops' and the pose loops'
/// gains each scaled together (gains far off, the team's velocity P of 20000 against a few
/// hundred, come down in a few evaluations without first upsetting the balance of P, I and D
/// or of linear against angular), each PID gain of the four loops, the
/// shaping limits (linear, angular: acceleration and jerk together), the linear drag
/// feed-forward, the hold capture speed (a lower one captures the release target nearer where
/// the vehicle stops) and the integral limits. The fourteen after the loop knobs are in the order of the
/// remaining failures on the shipped vehicles' robustness sets: overshoot first (the
/// derivative and integral of the angular loop, the shaping), then the rest. A new knob is one
/// more row.
pub const KNOBS: &[Knob] = &[
    factor("velocity loops", &[(VEL_LIN, PID), (VEL_ANG, PID)]),
    factor("pose loops", &[(POSE_LIN, PID), (POSE_ANG, PID)]),
    term("velocity angular D", &[(VEL_ANG, D)]),
    term("velocity angular I", &[(VEL_ANG, I)]),
    factor("angular shaping", &[(ACCEL, ANGULAR), (JERK, ANGULAR)]),
    factor("linear shaping", &[(ACCEL, LINEAR), (JERK, LINEAR)]),
    term("velocity linear D", &[(VEL_LIN, D)]),
    factor("velocity linear P", &[(VEL_LIN, P)]),
    factor("pose linear P", &[(POSE_LIN, P)]),
    factor("pose angular P", &[(POSE_ANG, P)]),
    term("pose linear I", &[(POSE_LIN, I)]),
    term("pose angular I", &[(POSE_ANG, I)]),
    factor("linear drag areas", &[(DRAG_AREAS, LINEAR)]),
    term("velocity linear I", &[(VEL_LIN, I)]),
    factor("velocity angular P", &[(VEL_ANG, P)]),
    factor("hold capture speed", &[(HOLD_CAPTURE_SPEED, ALL)]),
    term("pose linear D", &[(POSE_LIN, D)]),
    term("pose angular D", &[(POSE_ANG, D)]),
    factor(
        "velocity integral limits",
        &[(VELOCITY_INTEGRAL_LIMIT, ALL)],
    ),
    factor("pose integral limits", &[(POSE_INTEGRAL_LIMIT, ALL)]),
];

impl Knob {
    /// `params` with this knob turned by `factor`, validated as a params file would be; `None`
    /// if that changes nothing (a zero turned down, a parameter the knob does not find) or the
    /// result is not valid.
    pub fn apply(
        &self,
        params: &ChassisControllerParams,
        factor: f64,
    ) -> Option<ChassisControllerParams> {
        let mut map = params.to_param_map();
        let mut changed = false;
        for (name, entries) in self.parameters {
            let Some(mut values) = map.get(name).and_then(ParamValue::as_f64_list) else {
                continue;
            };
            let p = values.first().copied().unwrap_or(0.0);
            for value in values.iter_mut().take(entries.end).skip(entries.start) {
                let new = match self.scaling {
                    Scaling::Term { per_p } if *value == 0.0 && factor > 1.0 => per_p * p,
                    _ => *value * factor,
                };
                changed |= new != *value;
                *value = new;
            }
            map.insert(*name, values);
        }
        if !changed {
            return None;
        }
        ChassisControllerParams::from_param_map(&map)
            .ok()
            .map(|(params, _)| params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guppy() -> ChassisControllerParams {
        guppy_config::Vehicle::Guppy
            .params()
            .expect("shipped params")
            .params
    }

    #[test]
    fn a_knob_scales_its_entries_only() {
        let start = guppy();
        let knob = KNOBS
            .iter()
            .find(|k| k.name == "angular shaping")
            .expect("knob");
        let turned = knob.apply(&start, 2.0).expect("a change");
        for k in 0..6 {
            let f = if k < 3 { 1.0 } else { 2.0 };
            let (a, j) = (&turned, &start);
            assert_eq!(
                a.velocity_acceleration_limit[k],
                j.velocity_acceleration_limit[k] * f
            );
            assert_eq!(a.velocity_jerk_limit[k], j.velocity_jerk_limit[k] * f);
        }
        let mut back = turned.clone();
        back.velocity_acceleration_limit = start.velocity_acceleration_limit;
        back.velocity_jerk_limit = start.velocity_jerk_limit;
        assert_eq!(back, start, "nothing else changed");
    }

    #[test]
    fn a_zero_term_starts_from_p_and_stays_zero_turned_down() {
        let mut start = guppy();
        start.pid_gains_pose_linear.d = 0.0;
        let knob = KNOBS
            .iter()
            .find(|k| k.name == "pose linear D")
            .expect("knob");
        assert!(knob.apply(&start, 0.5).is_none(), "zero turned down");
        let turned = knob.apply(&start, 4.0).expect("a change");
        assert_eq!(
            turned.pid_gains_pose_linear.d,
            D_PER_P * start.pid_gains_pose_linear.p
        );
        let again = knob.apply(&turned, 4.0).expect("a change");
        assert_eq!(
            again.pid_gains_pose_linear.d,
            4.0 * turned.pid_gains_pose_linear.d
        );
    }

    #[test]
    fn every_knob_names_a_parameter_it_finds() {
        let start = guppy();
        for knob in KNOBS {
            assert!(knob.apply(&start, 1.5).is_some(), "{}", knob.name);
        }
    }
}
