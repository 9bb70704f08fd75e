//! Closed-loop scenarios: the vehicle's loop ([`ClosedLoop`]: the node's supervisor and CAN
//! interface) against the simulated vehicle, with named metrics and thresholds. Metrics use the
//! true state. Everything is deterministic from the seed.

pub use crate::closed_loop::{ClosedLoop, LoopSettings, TRACE_HZ};
use crate::supervision;
use crate::{SimConfig, SimError};
use guppy_control::VehicleState;
use guppy_control::params::ChassisControllerParams;
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use nalgebra::{UnitQuaternion, Vector3, Vector6};

/// The scenarios.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioKind {
    /// 60 s station keeping in a 0.1 m/s cross current with odometry noise.
    Hold,
    /// Velocity steps on surge, sway, heave and yaw.
    Steps,
    /// Drive at 0.3 m/s, release to zero: how far the vehicle is pulled back after stopping.
    Release,
    /// A 2 m square of GLOBAL hold-pose waypoints at fixed intervals.
    Square,
    /// Hold position and depth with 30 degrees of roll, then of pitch.
    Tilt,
    /// A command beyond the thrusters' reach.
    Saturation,
    /// One simulated thruster dead: unaware, then with it in `disabled_motors`.
    ThrusterOut,
    /// Odometry outages during a hold: thrust off after `odom_timeout`, a fresh hold after.
    Dropout,
    /// The vehicle states in turn, and a cmd_vel publisher that stops.
    States,
    /// The thruster board's e-stop, then its heartbeat lost, during a hold.
    Estop,
    /// No odometry: hold, heading and depth steps, feed-forward surge from the IMU and the
    /// pressure sensor alone.
    ImuDepth,
    /// The square with odometry out for 10 s in its middle, IMU and pressure on.
    OdometryDropout,
    /// The identification run: the vehicle's excitation sequence, then DISABLED (not in
    /// [`Self::ALL`]: about 5.5 simulated minutes).
    Excite,
    /// Each thruster in turn dead during a hold, dead during a surge step, at 50 % during a
    /// hold, unknown to the controller: found, named, dropped (not in [`Self::ALL`]: three
    /// 30 s runs per motor; see [`crate::fault_scenario`]).
    ThrusterFail,
}

impl ScenarioKind {
    /// Every scenario, in report order.
    pub const ALL: [ScenarioKind; 12] = [
        Self::Hold,
        Self::Steps,
        Self::Release,
        Self::Square,
        Self::Tilt,
        Self::Saturation,
        Self::ThrusterOut,
        Self::Dropout,
        Self::States,
        Self::Estop,
        Self::ImuDepth,
        Self::OdometryDropout,
    ];

    /// The scenarios run only when named (`--scenario NAME`), not in the default set.
    pub const OPTIONAL: [ScenarioKind; 2] = [Self::Excite, Self::ThrusterFail];

    /// Its name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hold => "hold",
            Self::Steps => "steps",
            Self::Release => "release",
            Self::Square => "square",
            Self::Tilt => "tilt",
            Self::Saturation => "saturation",
            Self::ThrusterOut => "thruster-out",
            Self::Dropout => "dropout",
            Self::States => "states",
            Self::Estop => "estop",
            Self::ImuDepth => "imu-depth",
            Self::OdometryDropout => "odometry-dropout",
            Self::Excite => "excite",
            Self::ThrusterFail => "thruster-fail",
        }
    }

    /// From its name (a default or an optional scenario).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .chain(Self::OPTIONAL)
            .find(|s| s.name() == name)
    }

    /// One line on what it does.
    pub fn description(self) -> &'static str {
        match self {
            Self::Hold => "60 s station keeping in a 0.1 m/s cross current, noisy odometry",
            Self::Steps => {
                "velocity steps: surge 0.3 m/s, sway 0.2 m/s, heave 0.2 m/s, yaw 0.3 rad/s"
            }
            Self::Release => "drive at 0.3 m/s for 10 s, release the stick, hold 10 s",
            Self::Square => "2 m square of GLOBAL hold-pose waypoints, 0.5 m every 4 s",
            Self::Tilt => "hold position and depth at 30 deg roll, then 30 deg pitch",
            Self::Saturation => "command 3 m/s surge and 2 rad/s yaw, far beyond reach",
            Self::ThrusterOut => {
                "hold 30 s with the front vertical thruster dead: unaware, then disabled"
            }
            Self::Dropout => {
                "40 s hold in a 0.1 m/s current; odometry lost for 1 s at 15 s and 2 s at 30 s"
            }
            Self::States => {
                "DISABLED 5 s, HOLDING 10 s, TELEOP 0.3 m/s surge 5 s, cmd_vel stops, DISABLED"
            }
            Self::Estop => "hold; board e-stop engaged 2 s at 10 s, heartbeat lost 3 s at 20 s",
            Self::ImuDepth => {
                "no odometry, IMU and pressure only: hold 30 s, 90 deg heading step, 0.5 m depth \
                 step, 0.3 m/s surge from feed-forward"
            }
            Self::OdometryDropout => {
                "the square with odometry out for 10 s in its middle, IMU and pressure on"
            }
            Self::Excite => {
                "identification run: steps +-a/2, +-a and a 0.2-1.5 Hz chirp per axis, then DISABLED"
            }
            Self::ThrusterFail => {
                "each thruster dead at 10 s in a hold, dead in a surge step, at 50 % in a hold: found and dropped"
            }
        }
    }
}

/// How a metric is judged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Threshold {
    /// Passes when the value is at most this.
    AtMost(f64),
    /// Passes when the value is at least this.
    AtLeast(f64),
    /// Passes when the value is within `[min, max]`.
    Between(f64, f64),
}

impl Threshold {
    /// Whether `value` passes.
    pub fn passes(self, value: f64) -> bool {
        match self {
            Self::AtMost(limit) => value <= limit,
            Self::AtLeast(limit) => value >= limit,
            // Times measured as differences of ns stamps carry rounding in the last bits.
            Self::Between(min, max) => (min - 1e-12..=max + 1e-12).contains(&value),
        }
    }

    /// The lower limit, if any.
    pub fn min(self) -> Option<f64> {
        match self {
            Self::AtLeast(min) | Self::Between(min, _) => Some(min),
            Self::AtMost(_) => None,
        }
    }

    /// The upper limit, if any.
    pub fn max(self) -> Option<f64> {
        match self {
            Self::AtMost(max) | Self::Between(_, max) => Some(max),
            Self::AtLeast(_) => None,
        }
    }
}

impl std::fmt::Display for Threshold {
    /// `<= 0.03`, `>= 0.5`, `0.25 to 0.251`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::AtMost(max) => write!(f, "<= {max}"),
            Self::AtLeast(min) => write!(f, ">= {min}"),
            Self::Between(min, max) => write!(f, "{min} to {max}"),
        }
    }
}

/// One named measurement of a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    /// Name, with its unit as a suffix (`_m`, `_deg`, `_s`, `_pct`).
    pub name: String,
    /// The measured value.
    pub value: f64,
    /// The threshold, if the metric is judged.
    pub threshold: Option<Threshold>,
}

impl Metric {
    /// A metric judged against `threshold`.
    pub fn judged(name: impl Into<String>, value: f64, threshold: Threshold) -> Self {
        Self {
            name: name.into(),
            value,
            threshold: Some(threshold),
        }
    }

    /// A metric reported, not judged.
    pub fn reported(name: impl Into<String>, value: f64) -> Self {
        Self {
            name: name.into(),
            value,
            threshold: None,
        }
    }

    /// Whether it passes (a metric without threshold always does; NaN never does).
    pub fn passes(&self) -> bool {
        self.threshold.is_none_or(|t| t.passes(self.value))
    }
}

/// One sample of a run's trace (at [`TRACE_HZ`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Simulated time (s).
    pub t: f64,
    /// True position, world ENU (m).
    pub position: Vector3<f64>,
    /// True attitude as roll, pitch, yaw (deg).
    pub rpy_deg: Vector3<f64>,
    /// The controller's hold target position, world (m).
    pub target_position: Vector3<f64>,
    /// The hold target attitude as roll, pitch, yaw (deg).
    pub target_rpy_deg: Vector3<f64>,
    /// The hold target when one is in force (the controller drives and an axis holds): what
    /// the node publishes on `/control_chassis/hold_target`.
    pub hold_target: Option<Pose>,
    /// True body twist (m/s, rad/s).
    pub twist: Vector6<f64>,
    /// Commanded body twist (m/s, rad/s).
    pub command: Vector6<f64>,
    /// Thrust the controller allocated per motor (N).
    pub thrust: Vec<f64>,
    /// Thrust the simulated thrusters applied per motor (N).
    pub applied_thrust: Vec<f64>,
    /// Whether the allocation saturated.
    pub saturated: bool,
    /// Desired body wrench (N, N m).
    pub desired_wrench: Vector6<f64>,
    /// Wrench of the allocated thrusts (N, N m).
    pub achieved_wrench: Vector6<f64>,
    /// The odometry the controller read at this tick (the sensor's latest: noisy and late);
    /// `None` before the first sample arrived.
    pub measured: Option<crate::Odometry>,
    /// The vehicle state in force.
    pub state: VehicleState,
    /// Whether the controller drove the thrusters (else every thrust was exactly zero).
    pub active: bool,
}

/// The trace of one closed-loop run.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Trace {
    /// Label of the run (a scenario may have several).
    pub label: String,
    /// Samples in time order.
    pub samples: Vec<Sample>,
    /// Every odometry sample the controller received (at the sensor's rate, not the
    /// trace's), in arrival order; those an outage held back are not in it.
    pub odometry: Vec<crate::Odometry>,
    /// Lower thrust bound per motor (N).
    pub lower: Vec<f64>,
    /// Upper thrust bound per motor (N).
    pub upper: Vec<f64>,
    /// The thruster faults the vehicle's tick found, with the simulated time (s) of each.
    pub detections: Vec<(f64, guppy_control::fault::Detection)>,
}

/// A scenario's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioResult {
    /// The scenario.
    pub kind: ScenarioKind,
    /// The vehicle's name.
    pub vehicle: String,
    /// Its metrics.
    pub metrics: Vec<Metric>,
    /// Its runs' traces.
    pub traces: Vec<Trace>,
}

impl ScenarioResult {
    /// Whether every metric passes.
    pub fn pass(&self) -> bool {
        self.metrics.iter().all(Metric::passes)
    }
}

pub(crate) fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, count) = values.fold((0.0, 0usize), |(s, c), v| (s + v * v, c + 1));
    if count == 0 {
        f64::NAN
    } else {
        (sum / count as f64).sqrt()
    }
}

pub(crate) fn max(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(f64::NAN, f64::max)
}

pub(crate) fn pose(position: Vector3<f64>, roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> Pose {
    Pose {
        position,
        orientation: UnitQuaternion::from_euler_angles(
            roll_deg.to_radians(),
            pitch_deg.to_radians(),
            yaw_deg.to_radians(),
        ),
    }
}

pub(crate) fn global(target: Pose) -> HoldCommand {
    HoldCommand {
        kind: HoldType::Global,
        pose: target,
    }
}

/// Attitude error (deg) between the true attitude and a target.
fn attitude_error_deg(truth: &UnitQuaternion<f64>, target: &UnitQuaternion<f64>) -> f64 {
    truth.angle_to(target).to_degrees()
}

/// Runs `kind` with the controller `params` and the node's `settings` on the simulated vehicle
/// `sim_config`.
pub fn run(
    kind: ScenarioKind,
    vehicle: &str,
    params: &ChassisControllerParams,
    sim_config: &SimConfig,
    settings: &LoopSettings,
) -> Result<ScenarioResult, SimError> {
    let setup = Setup {
        params,
        config: sim_config,
        settings,
    };
    let (metrics, traces) = match kind {
        ScenarioKind::Hold => hold(&setup)?,
        ScenarioKind::Steps => steps(&setup)?,
        ScenarioKind::Release => release(&setup)?,
        ScenarioKind::Square => square(&setup)?,
        ScenarioKind::Tilt => tilt(&setup)?,
        ScenarioKind::Saturation => saturation(&setup)?,
        ScenarioKind::ThrusterOut => thruster_out(&setup)?,
        ScenarioKind::Dropout => supervision::dropout(&setup)?,
        ScenarioKind::States => supervision::states(&setup)?,
        ScenarioKind::Estop => supervision::estop(&setup)?,
        ScenarioKind::ImuDepth => crate::sensor_scenarios::imu_depth(&setup)?,
        ScenarioKind::OdometryDropout => crate::sensor_scenarios::odometry_dropout(&setup)?,
        ScenarioKind::Excite => crate::excite::excite(&setup)?,
        ScenarioKind::ThrusterFail => crate::fault_scenario::thruster_fail(&setup)?,
    };
    let mut metrics = metrics;
    if kind != ScenarioKind::ThrusterFail {
        // No thruster fails in these: any detection is a false alarm.
        let detections = traces.iter().map(|t| t.detections.len()).sum::<usize>();
        metrics.push(Metric::judged(
            "fault_detections",
            detections as f64,
            Threshold::AtMost(0.0),
        ));
    }
    Ok(ScenarioResult {
        kind,
        vehicle: vehicle.to_owned(),
        metrics,
        traces,
    })
}

/// What every scenario starts from: the controller's params, the vehicle, the node's settings.
pub(crate) struct Setup<'a> {
    pub(crate) params: &'a ChassisControllerParams,
    pub(crate) config: &'a SimConfig,
    pub(crate) settings: &'a LoopSettings,
}

impl Setup<'_> {
    /// A closed loop as set up.
    pub(crate) fn start(&self) -> Result<ClosedLoop, SimError> {
        self.start_in(self.params, self.config)
    }

    /// A closed loop with other params or another vehicle, the node's settings kept.
    pub(crate) fn start_in(
        &self,
        params: &ChassisControllerParams,
        config: &SimConfig,
    ) -> Result<ClosedLoop, SimError> {
        ClosedLoop::with_settings(params, config, self.settings)
    }

    /// The control period (s).
    pub(crate) fn tick_s(&self) -> f64 {
        f64::from(self.params.dt_us) * 1e-6
    }
}

pub(crate) type Outcome = (Vec<Metric>, Vec<Trace>);

/// The hold scenario's thresholds: RMS and max position error (m), RMS attitude error (deg).
pub const HOLD_THRESHOLDS: [Threshold; 3] = [
    Threshold::AtMost(0.03),
    Threshold::AtMost(0.10),
    Threshold::AtMost(1.0),
];

/// The steps scenario's thresholds: rise time (s), overshoot (%), steady-state error (%).
pub const STEP_THRESHOLDS: [Threshold; 3] = [
    Threshold::AtMost(3.0),
    Threshold::AtMost(10.0),
    Threshold::AtMost(2.0),
];

/// Longest wait for the loop to drive at the start of a scenario (s).
const START_TIMEOUT_S: f64 = 2.0;

/// Runs until the controller drives (the first odometry has arrived), then sends `command` as
/// an operator would once the vehicle is under control: a hold request while thrust is off is
/// dropped, as on the vehicle.
pub(crate) fn hold_when_driving(cl: &mut ClosedLoop, command: HoldCommand) -> Result<(), SimError> {
    while !cl.last_decision().is_some_and(|d| d.active()) {
        if cl.time_s() > START_TIMEOUT_S {
            return Err(SimError::InvalidParameter {
                name: "scenario start".to_owned(),
                value: format!("{START_TIMEOUT_S} s"),
                rule: "the loop must drive within this time of the start".to_owned(),
            });
        }
        cl.tick()?;
    }
    cl.request_hold(command);
    Ok(())
}

/// Settling time before a scenario starts measuring (s): the first odometry arrives, the
/// controller enables and takes hold.
pub const SETTLE_S: f64 = 5.0;

/// `config` with a 0.1 m/s current along world y added to its own.
pub(crate) fn cross_current(config: &SimConfig) -> SimConfig {
    let mut config = config.clone();
    config.current.velocity_world_m_s += Vector3::new(0.0, 0.1, 0.0);
    config
}

/// Station keeping errors of a held run from `from_s` on: RMS and max position error (m), RMS
/// attitude error (deg), against the fixed hold pose `target`.
pub(crate) fn hold_errors(trace: &Trace, target: &Pose, from_s: f64) -> (f64, f64, f64) {
    let held: Vec<(Vector3<f64>, UnitQuaternion<f64>)> = trace
        .samples
        .iter()
        .filter(|s| s.t >= from_s)
        .map(|s| {
            let truth = UnitQuaternion::from_euler_angles(
                s.rpy_deg.x.to_radians(),
                s.rpy_deg.y.to_radians(),
                s.rpy_deg.z.to_radians(),
            );
            (s.position, truth)
        })
        .collect();
    pose_errors(&held, target)
}

/// Station keeping errors of `poses` (world position m, attitude world <- body) against the
/// fixed hold pose `target`: RMS and max position error (m), RMS attitude error (deg); NaN
/// when there are no poses. The hold scenarios' definition, also used by
/// `guppy analyze` (guppy-lab) on recorded odometry.
pub fn pose_errors(
    poses: &[(Vector3<f64>, UnitQuaternion<f64>)],
    target: &Pose,
) -> (f64, f64, f64) {
    let position = poses.iter().map(|(p, _)| (p - target.position).norm());
    let attitude = poses
        .iter()
        .map(|(_, q)| attitude_error_deg(q, &target.orientation));
    (rms(position.clone()), max(position), rms(attitude))
}

fn hold(setup: &Setup) -> Result<Outcome, SimError> {
    let mut cl = setup.start_in(setup.params, &cross_current(setup.config))?;
    let target = pose(Vector3::zeros(), 0.0, 0.0, 0.0);
    hold_when_driving(&mut cl, global(target))?;
    cl.run_until(SETTLE_S + 60.0, |_, _| {})?;
    let trace = cl.into_trace("hold");
    let (rms_position, max_position, rms_attitude) = hold_errors(&trace, &target, SETTLE_S);
    let metrics = vec![
        Metric::judged("rms_position_error_m", rms_position, HOLD_THRESHOLDS[0]),
        Metric::judged("max_position_error_m", max_position, HOLD_THRESHOLDS[1]),
        Metric::judged("rms_attitude_error_deg", rms_attitude, HOLD_THRESHOLDS[2]),
    ];
    Ok((metrics, vec![trace]))
}

/// One velocity step of a run's trace on body axis `axis` (see [`step_metrics`]).
fn step_response(
    trace: &Trace,
    axis: usize,
    start_s: f64,
    end_s: f64,
    target: f64,
) -> (f64, f64, f64) {
    let samples = trace.samples.iter().map(|s| (s.t, s.twist[axis]));
    step_metrics(samples, start_s, end_s, target)
}

/// One velocity step from rest to `target` (m/s or rad/s, not 0) commanded from `start_s` to
/// `end_s` (s), from `samples` of (time s, velocity on the stepped axis): rise time 10-90 %
/// (s; infinite when 90 % is never reached), overshoot (% of the step), steady-state error (%
/// of the step, mean over the step's last 3 s). The steps scenario's definition, also used by
/// `guppy analyze` (guppy-lab) on recorded odometry.
pub fn step_metrics(
    samples: impl Iterator<Item = (f64, f64)>,
    start_s: f64,
    end_s: f64,
    target: f64,
) -> (f64, f64, f64) {
    let samples: Vec<(f64, f64)> = samples
        .filter(|(t, _)| *t >= start_s && *t < end_s)
        .map(|(t, v)| (t - start_s, v / target))
        .collect();
    let crossing = |level: f64| samples.iter().find(|(_, v)| *v >= level).map(|(t, _)| *t);
    let rise = match (crossing(0.1), crossing(0.9)) {
        (Some(t10), Some(t90)) => t90 - t10,
        _ => f64::INFINITY,
    };
    let overshoot = (max(samples.iter().map(|(_, v)| *v)) - 1.0).max(0.0) * 100.0;
    let tail: Vec<f64> = samples
        .iter()
        .filter(|(t, _)| *t >= end_s - start_s - 3.0)
        .map(|(_, v)| *v)
        .collect();
    let mean = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
    (rise, overshoot, (mean - 1.0).abs() * 100.0)
}

/// A step's three metrics named `<axis>_rise_time_s`, `<axis>_overshoot_pct` and
/// `<axis>_steady_state_error_pct`, judged by [`STEP_THRESHOLDS`].
pub fn step_metric_list(axis: &str, (rise, overshoot, error): (f64, f64, f64)) -> [Metric; 3] {
    [
        Metric::judged(format!("{axis}_rise_time_s"), rise, STEP_THRESHOLDS[0]),
        Metric::judged(
            format!("{axis}_overshoot_pct"),
            overshoot,
            STEP_THRESHOLDS[1],
        ),
        Metric::judged(
            format!("{axis}_steady_state_error_pct"),
            error,
            STEP_THRESHOLDS[2],
        ),
    ]
}

fn steps(setup: &Setup) -> Result<Outcome, SimError> {
    let mut cl = setup.start()?;
    cl.run_until(SETTLE_S, |_, _| {})?;
    let plan = [
        ("surge", 0, 0.3),
        ("sway", 1, 0.2),
        ("heave", 2, 0.2),
        ("yaw", 5, 0.3),
    ];
    let (on_s, off_s) = (10.0, 6.0);
    let mut windows = Vec::new();
    for (name, axis, value) in plan {
        let start = cl.time_s();
        cl.command = Vector6::zeros();
        cl.command[axis] = value;
        cl.run_until(start + on_s, |_, _| {})?;
        cl.command = Vector6::zeros();
        cl.run_until(start + on_s + off_s, |_, _| {})?;
        windows.push((name, axis, value, start, start + on_s));
    }
    let trace = cl.into_trace("steps");
    let mut metrics = Vec::new();
    for (name, axis, value, start, end) in windows {
        let (rise, overshoot, error) = step_response(&trace, axis, start, end, value);
        metrics.extend(step_metric_list(name, (rise, overshoot, error)));
    }
    Ok((metrics, vec![trace]))
}

fn release(setup: &Setup) -> Result<Outcome, SimError> {
    let mut cl = setup.start()?;
    cl.run_until(SETTLE_S, |_, _| {})?;
    cl.command[0] = 0.3;
    cl.run_until(SETTLE_S + 10.0, |_, _| {})?;
    let release_x = cl.sim().body().position_world_m.x;
    cl.command = Vector6::zeros();
    cl.run_until(SETTLE_S + 25.0, |_, _| {})?;
    let trace = cl.into_trace("release");
    let after: Vec<&Sample> = trace
        .samples
        .iter()
        .filter(|s| s.t >= SETTLE_S + 10.0)
        .collect();
    let peak = max(after.iter().map(|s| s.position.x));
    let end = after.last().map_or(f64::NAN, |s| s.position.x);
    let metrics = vec![
        Metric::judged(
            "pulled_back_m",
            (peak - end).max(0.0),
            Threshold::AtMost(0.03),
        ),
        Metric::reported("stopping_distance_m", peak - release_x),
    ];
    Ok((metrics, vec![trace]))
}

fn square(setup: &Setup) -> Result<Outcome, SimError> {
    let mut cl = setup.start()?;
    cl.run_until(SETTLE_S, |_, _| {})?;
    let corners = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(2.0, 2.0, 0.0),
        Vector3::new(0.0, 2.0, 0.0),
        Vector3::new(0.0, 0.0, 0.0),
    ];
    let (per_side, interval_s) = (4, 4.0);
    let start = cl.time_s();
    let mut waypoint_time = start;
    for side in corners.windows(2) {
        for k in 1..=per_side {
            let point = side[0] + (side[1] - side[0]) * (k as f64 / per_side as f64);
            cl.request_hold(global(pose(point, 0.0, 0.0, 0.0)));
            waypoint_time += interval_s;
            cl.run_until(waypoint_time, |_, _| {})?;
        }
    }
    let last_issued = waypoint_time - interval_s;
    cl.run_until(waypoint_time + 15.0, |_, _| {})?;
    let trace = cl.into_trace("square");
    let cross_track = |p: &Vector3<f64>| {
        corners
            .windows(2)
            .map(|side| distance_to_segment(p, &side[0], &side[1]))
            .fold(f64::INFINITY, f64::min)
    };
    let during: Vec<&Sample> = trace.samples.iter().filter(|s| s.t >= start).collect();
    let errors = during.iter().map(|s| cross_track(&s.position));
    // Done when within 10 cm of the last waypoint and staying there.
    let completion = during
        .iter()
        .rev()
        .take_while(|s| s.position.norm() <= 0.10)
        .last()
        .filter(|s| s.t >= last_issued)
        .map_or(f64::INFINITY, |s| s.t - start);
    let metrics = vec![
        Metric::judged(
            "max_cross_track_error_m",
            max(errors.clone()),
            Threshold::AtMost(0.25),
        ),
        Metric::judged(
            "rms_cross_track_error_m",
            rms(errors),
            Threshold::AtMost(0.10),
        ),
        Metric::judged("completion_time_s", completion, Threshold::AtMost(80.0)),
    ];
    Ok((metrics, vec![trace]))
}

pub(crate) fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

fn tilt(setup: &Setup) -> Result<Outcome, SimError> {
    let mut cl = setup.start()?;
    let origin = Vector3::zeros();
    hold_when_driving(&mut cl, global(pose(origin, 0.0, 0.0, 0.0)))?;
    cl.run_until(SETTLE_S, |_, _| {})?;
    let phases = [(30.0, 0.0), (0.0, 0.0), (0.0, 30.0), (0.0, 0.0)];
    let mut attitude_errors = Vec::new();
    for (k, (roll, pitch)) in phases.iter().enumerate() {
        let target = pose(origin, *roll, *pitch, 0.0);
        cl.request_hold(global(target));
        let phase_start = SETTLE_S + 15.0 * k as f64;
        cl.run_until(phase_start + 15.0, |_, _| {})?;
        let body = cl.sim().body().orientation;
        attitude_errors.push(attitude_error_deg(&body, &target.orientation));
    }
    let trace = cl.into_trace("tilt");
    let depth = trace
        .samples
        .iter()
        .filter(|s| s.t >= SETTLE_S)
        .map(|s| s.position.z.abs());
    let metrics = vec![
        Metric::judged("max_depth_error_m", max(depth), Threshold::AtMost(0.05)),
        Metric::judged(
            "roll_30_attitude_error_deg",
            attitude_errors[0],
            Threshold::AtMost(2.0),
        ),
        Metric::judged(
            "pitch_30_attitude_error_deg",
            attitude_errors[2],
            Threshold::AtMost(2.0),
        ),
    ];
    Ok((metrics, vec![trace]))
}

fn saturation(setup: &Setup) -> Result<Outcome, SimError> {
    let mut cl = setup.start()?;
    cl.run_until(SETTLE_S, |_, _| {})?;
    cl.command = Vector6::new(3.0, 0.0, 0.0, 0.0, 0.0, 2.0);
    let mut angles = Vec::new();
    let mut ticks = 0usize;
    let mut saturated = 0usize;
    cl.run_until(SETTLE_S + 10.0, |_, out| {
        ticks += 1;
        let out = &out.controller;
        if out.allocation.any_saturated() {
            saturated += 1;
            let (desired, achieved) = (out.wrench, out.allocation.achieved);
            let cosine = desired.dot(&achieved) / (desired.norm() * achieved.norm());
            angles.push(cosine.clamp(-1.0, 1.0).acos().to_degrees());
        }
    })?;
    cl.command = Vector6::zeros();
    cl.run_until(SETTLE_S + 20.0, |_, _| {})?;
    let trace = cl.into_trace("saturation");
    let mean_angle = angles.iter().sum::<f64>() / angles.len().max(1) as f64;
    let metrics = vec![
        Metric::judged(
            "saturated_fraction",
            saturated as f64 / ticks.max(1) as f64,
            Threshold::AtLeast(0.5),
        ),
        Metric::judged(
            "mean_wrench_direction_error_deg",
            mean_angle,
            Threshold::AtMost(30.0),
        ),
        Metric::reported(
            "max_wrench_direction_error_deg",
            max(angles.iter().copied()),
        ),
    ];
    Ok((metrics, vec![trace]))
}

fn thruster_out(setup: &Setup) -> Result<Outcome, SimError> {
    const DEAD: usize = 4;
    let target = pose(Vector3::zeros(), 0.0, 0.0, 0.0);
    let mut results = Vec::new();
    for aware in [false, true] {
        let mut p = setup.params.clone();
        if aware {
            p.disabled_motors = vec![DEAD];
        }
        let mut cl = setup.start_in(&p, &cross_current(setup.config))?;
        if !aware {
            // Unaware means unaware: the fault detector would find the motor (thruster-fail).
            cl.vehicle().set_fault_detector(None);
        }
        cl.sim().set_thrust_fraction(DEAD, 0.0)?;
        hold_when_driving(&mut cl, global(target))?;
        cl.run_until(SETTLE_S + 30.0, |_, _| {})?;
        let trace = cl.into_trace(if aware { "disabled" } else { "unaware" });
        let errors = hold_errors(&trace, &target, SETTLE_S);
        results.push((errors, trace));
    }
    let ((unaware_rms, unaware_max, unaware_att), _) = &results[0];
    let ((aware_rms, aware_max, aware_att), _) = &results[1];
    let metrics = vec![
        Metric::reported("unaware_rms_position_error_m", *unaware_rms),
        Metric::reported("unaware_max_position_error_m", *unaware_max),
        Metric::reported("unaware_rms_attitude_error_deg", *unaware_att),
        Metric::judged(
            "disabled_rms_position_error_m",
            *aware_rms,
            Threshold::AtMost(0.05),
        ),
        Metric::judged(
            "disabled_max_position_error_m",
            *aware_max,
            Threshold::AtMost(0.15),
        ),
        Metric::judged(
            "disabled_rms_attitude_error_deg",
            *aware_att,
            Threshold::AtMost(2.0),
        ),
    ];
    Ok((metrics, results.into_iter().map(|(_, t)| t).collect()))
}
