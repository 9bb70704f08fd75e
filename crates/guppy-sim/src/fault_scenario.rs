//! The `thruster-fail` scenario: a thruster fails during a hold or a surge step without a word
//! to the controller; the vehicle's tick must find it (guppy-control's `fault` detector),
//! name the right motor, drop it and hold again within the thruster-out scenario's
//! thresholds. Each case runs on its own closed loop; [`run_case`] runs one.

use guppy_control::fault::{Detection, FaultSettings};
use nalgebra::{Vector3, Vector6};

use crate::SimError;
use crate::scenario::{
    Metric, Outcome, Setup, Threshold, Trace, cross_current, global, hold_errors,
    hold_when_driving, pose,
};

/// When the thruster fails (s of simulated time).
pub const FAULT_AT_S: f64 = 10.0;
/// When a surge case starts its 0.3 m/s step (s), so that the fault comes while it drives.
pub const SURGE_FROM_S: f64 = 8.0;
/// The surge case's command (m/s).
pub const SURGE_M_S: f64 = 0.3;
/// How long after the detection the hold error is measured from (s).
pub const RECOVERY_S: f64 = 5.0;
/// End of every case (s).
pub const END_S: f64 = 30.0;
/// The thruster-out scenario's thresholds on the hold after recovery: RMS and max position
/// error (m), RMS attitude error (deg).
pub const RECOVERED_THRESHOLDS: [Threshold; 3] = [
    Threshold::AtMost(0.05),
    Threshold::AtMost(0.15),
    Threshold::AtMost(2.0),
];
/// Detection time goals (s): a dead thruster, one at 50 %.
pub const DEAD_GOAL_S: f64 = 2.0;
/// See [`DEAD_GOAL_S`].
pub const HALF_GOAL_S: f64 = 5.0;

/// What fails, and when.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultCase {
    /// Dead at [`FAULT_AT_S`] during a hold in a 0.1 m/s cross current.
    DeadHold,
    /// Dead at [`FAULT_AT_S`] during a 0.3 m/s surge step begun at [`SURGE_FROM_S`].
    DeadSurge,
    /// At 50 % of its thrust from [`FAULT_AT_S`] during the hold.
    HalfHold,
}

impl FaultCase {
    /// Every case, in report order.
    pub const ALL: [FaultCase; 3] = [Self::DeadHold, Self::DeadSurge, Self::HalfHold];

    /// Its name in metric names.
    pub fn name(self) -> &'static str {
        match self {
            Self::DeadHold => "dead_hold",
            Self::DeadSurge => "dead_surge",
            Self::HalfHold => "half_hold",
        }
    }

    fn fraction(self) -> f64 {
        match self {
            Self::HalfHold => 0.5,
            Self::DeadHold | Self::DeadSurge => 0.0,
        }
    }

    /// The detection time goal (s).
    pub fn goal_s(self) -> f64 {
        match self {
            Self::HalfHold => HALF_GOAL_S,
            Self::DeadHold | Self::DeadSurge => DEAD_GOAL_S,
        }
    }
}

/// One case's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseOutcome {
    /// The failed motor.
    pub motor: usize,
    /// What failed.
    pub case: FaultCase,
    /// The first detection at or after the fault, if any.
    pub detection: Option<Detection>,
    /// Time from the fault to that detection (s).
    pub detection_time_s: Option<f64>,
    /// Detections before the fault (false alarms).
    pub early_detections: usize,
    /// The magnitude of the failed motor's mean thrust over the second before the fault (N).
    pub thrust_before_n: f64,
    /// Whether that thrust was enough to tell: at least the detector's
    /// `min_thrust_fraction` of the motor's range.
    pub detectable: bool,
    /// Hold errors from [`RECOVERY_S`] after the detection (or after the fault, when none) to
    /// [`END_S`] (RMS and max position m, RMS attitude deg); `None` for a surge case.
    pub recovered: Option<(f64, f64, f64)>,
}

impl CaseOutcome {
    /// Found, and the right motor.
    pub fn named_right(&self) -> bool {
        self.detection.is_some_and(|d| d.motor == self.motor)
    }

    /// A motor was named, but not the failed one.
    pub fn named_wrong(&self) -> bool {
        self.detection.is_some_and(|d| d.motor != self.motor)
    }
}

/// The magnitude of the failed motor's mean thrust over the second before `fault_s` (N):
/// what the loss takes away for longer than the control's chatter.
fn thrust_before(trace: &Trace, motor: usize, fault_s: f64) -> f64 {
    let window = trace
        .samples
        .iter()
        .filter(|s| s.t >= fault_s - 1.0 && s.t < fault_s);
    let (sum, count) = window.fold((0.0, 0usize), |(sum, n), s| {
        (sum + s.thrust.get(motor).copied().unwrap_or(0.0), n + 1)
    });
    (sum / count.max(1) as f64).abs()
}

/// Runs one case: `motor` fails as `case` says.
pub(crate) fn run_case(
    setup: &Setup,
    motor: usize,
    case: FaultCase,
) -> Result<(CaseOutcome, Trace), SimError> {
    let mut cl = setup.start_in(setup.params, &cross_current(setup.config))?;
    let target = pose(Vector3::zeros(), 0.0, 0.0, 0.0);
    hold_when_driving(&mut cl, global(target))?;
    if case == FaultCase::DeadSurge {
        cl.run_until(SURGE_FROM_S, |_, _| {})?;
        cl.command = Vector6::new(SURGE_M_S, 0.0, 0.0, 0.0, 0.0, 0.0);
    }
    cl.run_until(FAULT_AT_S, |_, _| {})?;
    cl.sim().set_thrust_fraction(motor, case.fraction())?;
    let fault_s = cl.time_s();
    cl.run_until(END_S, |_, _| {})?;
    let trace = cl.into_trace(&format!("m{motor}_{}", case.name()));
    let early = trace
        .detections
        .iter()
        .filter(|(t, _)| *t < fault_s)
        .count();
    let first = trace
        .detections
        .iter()
        .find(|(t, _)| *t >= fault_s)
        .copied();
    let recovered = (case != FaultCase::DeadSurge).then(|| {
        let from = first.map_or(fault_s, |(t, _)| t);
        hold_errors(&trace, &target, from + RECOVERY_S)
    });
    let thrust_before_n = thrust_before(&trace, motor, fault_s);
    let range = setup.params.motor_lower_bounds[motor]
        .abs()
        .max(setup.params.motor_upper_bounds[motor].abs());
    let least = FaultSettings::default().min_thrust_fraction * range;
    let outcome = CaseOutcome {
        motor,
        case,
        detection: first.map(|(_, d)| d),
        detection_time_s: first.map(|(t, _)| t - fault_s),
        early_detections: early,
        thrust_before_n,
        detectable: thrust_before_n >= least,
        recovered,
    };
    Ok((outcome, trace))
}

/// Every case on each of `motors`, with the controller `params` and the node's `settings` on
/// the simulated vehicle `sim_config`: the scenario on a subset of the motors.
pub fn run_on_motors(
    params: &guppy_control::params::ChassisControllerParams,
    sim_config: &crate::SimConfig,
    settings: &crate::scenario::LoopSettings,
    motors: &[usize],
) -> Result<Vec<CaseOutcome>, SimError> {
    let setup = Setup {
        params,
        config: sim_config,
        settings,
    };
    Ok(run_cases(&setup, motors)?.0)
}

/// Every case on each of `motors`.
pub(crate) fn run_cases(
    setup: &Setup,
    motors: &[usize],
) -> Result<(Vec<CaseOutcome>, Vec<Trace>), SimError> {
    let mut outcomes = Vec::new();
    let mut traces = Vec::new();
    for &motor in motors {
        for case in FaultCase::ALL {
            let (outcome, trace) = run_case(setup, motor, case)?;
            outcomes.push(outcome);
            traces.push(trace);
        }
    }
    Ok((outcomes, traces))
}

/// The scenario on every motor: per case the worst detection time, the motors named right,
/// the false alarms before the fault and the worst hold after recovery.
pub(crate) fn thruster_fail(setup: &Setup) -> Result<Outcome, SimError> {
    let motors: Vec<usize> = (0..setup.params.motor_count()).collect();
    let (outcomes, traces) = run_cases(setup, &motors)?;
    Ok((metrics(&outcomes), traces))
}

/// The scenario's metrics from its cases' outcomes.
pub fn metrics(outcomes: &[CaseOutcome]) -> Vec<Metric> {
    let mut metrics = Vec::new();
    for case in FaultCase::ALL {
        let of_case: Vec<&CaseOutcome> = outcomes.iter().filter(|o| o.case == case).collect();
        let name = case.name();
        let detectable: Vec<&CaseOutcome> =
            of_case.iter().copied().filter(|o| o.detectable).collect();
        let right = detectable.iter().filter(|o| o.named_right()).count();
        metrics.push(Metric::reported(
            format!("{name}_detectable_motors"),
            detectable.len() as f64,
        ));
        metrics.push(Metric::judged(
            format!("{name}_detectable_named_right"),
            right as f64,
            Threshold::AtLeast(detectable.len() as f64),
        ));
        let wrong = of_case.iter().filter(|o| o.named_wrong()).count();
        metrics.push(Metric::judged(
            format!("{name}_wrong_motor_named"),
            wrong as f64,
            Threshold::AtMost(0.0),
        ));
        let worst = detectable
            .iter()
            .map(|o| o.detection_time_s.unwrap_or(f64::INFINITY))
            .fold(0.0, f64::max);
        metrics.push(Metric::judged(
            format!("{name}_worst_detection_s"),
            worst,
            Threshold::AtMost(case.goal_s()),
        ));
        for o in &of_case {
            let t = o.detection_time_s.unwrap_or(f64::NAN);
            metrics.push(Metric::reported(
                format!("m{}_{name}_detection_s", o.motor),
                t,
            ));
        }
        if case != FaultCase::DeadSurge {
            metrics.extend(recovered_metrics(name, &of_case));
        }
    }
    let early: usize = outcomes.iter().map(|o| o.early_detections).sum();
    metrics.push(Metric::judged(
        "false_alarms_before_fault",
        early as f64,
        Threshold::AtMost(0.0),
    ));
    metrics
}

fn recovered_metrics(name: &str, outcomes: &[&CaseOutcome]) -> [Metric; 3] {
    let worst = |k: usize| {
        outcomes
            .iter()
            .map(|o| o.recovered.map_or(f64::INFINITY, |e| [e.0, e.1, e.2][k]))
            .fold(0.0, f64::max)
    };
    let labels = [
        "rms_position_error_m",
        "max_position_error_m",
        "rms_attitude_error_deg",
    ];
    std::array::from_fn(|k| {
        Metric::judged(
            format!("{name}_recovered_worst_{}", labels[k]),
            worst(k),
            RECOVERED_THRESHOLDS[k],
        )
    })
}
