//! Excitation sequences for identification runs: a pure function of time to a commanded body
//! twist (`/cmd_vel`: `[u, v, w, p, q, r]`, body FLU, m/s and rad/s), bounded per axis.
//!
//! The sequence excites one axis after another (surge, sway, heave, roll, pitch, yaw, those
//! selected), the others at zero. Each axis gets, after a rest at zero:
//! - four **steps**, `+a/2, -a/2, +a, -a` (`a` its amplitude), each held `step_s` and followed
//!   by a rest: the levels give the damping at two speeds either way, the edges the mass;
//! - a **chirp**, `a w(t) sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T)))`, the frequency swept
//!   linearly from `f0` to `f1` over `T`, with raised-cosine ramps `w` at both ends so the
//!   command starts and ends at zero: it excites the thrusters' lag and the loop's bandwidth;
//! - a rest.
//!
//! Each step is matched by one of the opposite sign, so the vehicle ends near where the axis
//! started. The sequence is checked against [`ExcitationLimits`]: every amplitude, the whole
//! duration, and the nominal excursion of each axis (the running integral of its command: the
//! distance (m) or angle (rad) the vehicle would travel if it tracked perfectly). It is zero
//! before 0 and from its end on. [`ExcitationLimits::for_vehicle`] and
//! [`ExcitationSettings::for_vehicle`] derive limits and defaults from a params file.
//!
//! The controller's command shaping ([`guppy_control::shaping`]) would cut the sequence: with Guppy's
//! shipped 0.4 m/s^2 and 2 m/s^3 a 0.4 m/s chirp passes under a third of its amplitude above
//! 0.5 Hz, and the run excites the vehicle too little to identify it (docs/identify.md). So
//! the run is played through [`identification_params`]: the same params with the shaping
//! limits raised to what the thrusters can do; the excite scenario does that itself and
//! `guppy excite` prints the `ros2 param set` lines that do it on the node.
//!
//! It lives here, in the pure core, because both the simulator's `excite` scenario and the
//! ROS command that drives the real vehicle play it: one sequence, no copy.

use nalgebra::Vector6;

use guppy_control::capability::{Direction, pure_axis_extreme};
use guppy_control::params::ChassisControllerParams;
use guppy_control::shaping;

/// The axes' names as the excitation speaks of them, in twist order.
pub const AXIS_LABELS: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

/// Units of each axis's command and excursion.
const UNITS: [(&str, &str); 6] = [
    ("m/s", "m"),
    ("m/s", "m"),
    ("m/s", "m"),
    ("rad/s", "rad"),
    ("rad/s", "rad"),
    ("rad/s", "rad"),
];

/// Step levels as fractions of the amplitude, in order.
pub const STEP_LEVELS: [f64; 4] = [0.5, -0.5, 1.0, -1.0];

/// Longest step or rest accepted (s).
pub const MAX_STEP_S: f64 = 60.0;
/// Longest chirp accepted (s).
pub const MAX_CHIRP_S: f64 = 300.0;
/// Highest chirp frequency accepted (Hz): beyond it a 20 Hz `/cmd_vel` cannot carry it.
pub const MAX_CHIRP_HZ: f64 = 5.0;
/// Step of the excursion check's integration (s).
const EXCURSION_DT_S: f64 = 1e-3;
/// Longest raised-cosine ramp at each end of a chirp (s).
const MAX_RAMP_S: f64 = 2.0;

/// Why a sequence or its limits were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExcitationError {
    /// No axis selected.
    #[error("no axis to excite: select at least one of surge, sway, heave, roll, pitch, yaw")]
    NoAxis,
    /// An axis name that is none of [`AXIS_LABELS`].
    #[error("unknown axis {name:?}: one of surge, sway, heave, roll, pitch, yaw")]
    UnknownAxis {
        /// What was given.
        name: String,
    },
    /// An amplitude that is not a number.
    #[error("amplitude {item}: {text:?} is not a number (m/s or rad/s)")]
    NotANumber {
        /// The whole item given (`0.2` or `surge=0.2`).
        item: String,
        /// The part that should have been a number.
        text: String,
    },
    /// An amplitude out of range.
    #[error("{axis} amplitude {value} {unit}: {rule}")]
    Amplitude {
        /// The axis.
        axis: &'static str,
        /// The amplitude given.
        value: f64,
        /// m/s or rad/s.
        unit: &'static str,
        /// What it must be.
        rule: String,
    },
    /// A duration out of range.
    #[error("{name} {value} s: {rule}")]
    Duration {
        /// Which duration (`step_s` of an axis, `rest_s`, `chirp_s`).
        name: String,
        /// The value given.
        value: f64,
        /// What it must be.
        rule: String,
    },
    /// A chirp band out of range.
    #[error("chirp band {start_hz} to {end_hz} Hz: {rule}")]
    ChirpBand {
        /// Start frequency (Hz).
        start_hz: f64,
        /// End frequency (Hz).
        end_hz: f64,
        /// What it must be.
        rule: String,
    },
    /// The whole sequence is longer than allowed.
    #[error(
        "the sequence lasts {total_s:.1} s, more than the limit of {limit_s} s: excite fewer \
         axes or shorten the steps, rests or chirp"
    )]
    TooLong {
        /// Its duration (s).
        total_s: f64,
        /// The limit (s).
        limit_s: f64,
    },
    /// An axis would travel further than allowed.
    #[error(
        "{axis} would travel up to {value:.3} {unit} from where it starts, more than its limit \
         of {limit} {unit}: lower the amplitude or shorten the steps"
    )]
    Excursion {
        /// The axis.
        axis: &'static str,
        /// The largest nominal excursion (m or rad).
        value: f64,
        /// m or rad.
        unit: &'static str,
        /// The limit (m or rad).
        limit: f64,
    },
    /// A limit that is not a finite, non-negative number (or a zero duration limit).
    #[error("excitation limit {name} = {value}: {rule}")]
    Limit {
        /// Which limit.
        name: String,
        /// Its value.
        value: f64,
        /// What it must be.
        rule: String,
    },
}

/// What a sequence may do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExcitationLimits {
    /// Largest |command| per axis (m/s, rad/s); 0 = the axis cannot be excited.
    pub amplitude: [f64; 6],
    /// Largest nominal excursion per axis (m, rad): the running integral of its command.
    pub excursion: [f64; 6],
    /// The controller's `pose_lock_deadband` (m/s, rad/s): the smaller step (`a/2`) must be
    /// outside it, or the axis would hold instead of track.
    pub deadband: [f64; 6],
    /// Longest whole sequence (s).
    pub duration_s: f64,
}

/// Default nominal excursion limits: 2 m on the linear axes (inside a small pool), 0.5 rad
/// (29 deg) of roll and pitch, half a turn of yaw.
pub const DEFAULT_EXCURSION: [f64; 6] = [2.0, 2.0, 2.0, 0.5, 0.5, std::f64::consts::PI];
/// Default longest sequence (s): 10 minutes, one battery's comfortable share.
pub const DEFAULT_MAX_DURATION_S: f64 = 600.0;
/// Largest amplitude allowed on an axis without drag data (m/s, rad/s).
const UNKNOWN_DRAG_AMPLITUDE: f64 = 1.0;

impl ExcitationLimits {
    /// Limits from a params file: on each axis the vehicle cannot push along on its own (no
    /// pure wrench within the thrust box, disabled motors at zero) the amplitude limit is 0;
    /// elsewhere it is 80 % of the terminal speed `sqrt(2 F / (rho Cd A))` where drag data
    /// exist (`F` the smaller pure force either way, less the net buoyancy on heave), capped at
    /// 1 m/s or rad/s, and 1 m/s or rad/s without drag data. Excursions and duration are the
    /// defaults above.
    pub fn for_vehicle(params: &ChassisControllerParams) -> Self {
        let amplitude = std::array::from_fn(|k| match terminal_speed(params, k) {
            Speed::Unreachable => 0.0,
            Speed::Terminal(v) => (0.8 * v).min(UNKNOWN_DRAG_AMPLITUDE),
            Speed::NoDragData => UNKNOWN_DRAG_AMPLITUDE,
        });
        Self {
            amplitude,
            excursion: DEFAULT_EXCURSION,
            deadband: params.pose_lock_deadband.into(),
            duration_s: DEFAULT_MAX_DURATION_S,
        }
    }

    fn validate(&self) -> Result<(), ExcitationError> {
        let lists = [
            ("amplitude", &self.amplitude),
            ("excursion", &self.excursion),
            ("deadband", &self.deadband),
        ];
        for (name, values) in lists {
            for (k, &value) in values.iter().enumerate() {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(ExcitationError::Limit {
                        name: format!("{name} of {}", AXIS_LABELS[k]),
                        value,
                        rule: "must be a finite number >= 0".to_owned(),
                    });
                }
            }
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(ExcitationError::Limit {
                name: "duration_s".to_owned(),
                value: self.duration_s,
                rule: "must be a finite number > 0".to_owned(),
            });
        }
        Ok(())
    }
}

/// How fast an axis can go, from the params.
enum Speed {
    /// No pure wrench along it.
    Unreachable,
    /// Its terminal speed (m/s, rad/s).
    Terminal(f64),
    /// It can be pushed, but no drag figures say how fast it goes.
    NoDragData,
}

fn terminal_speed(params: &ChassisControllerParams, axis: usize) -> Speed {
    let count = params.motor_count();
    let bounds = |list: &nalgebra::DVector<f64>| -> Vec<f64> {
        (0..count)
            .map(|i| {
                if params.disabled_motors.contains(&i) {
                    0.0
                } else {
                    list[i]
                }
            })
            .collect()
    };
    let (lower, upper) = (
        bounds(&params.motor_lower_bounds),
        bounds(&params.motor_upper_bounds),
    );
    let a = &params.motor_coefficients;
    let extreme = |d| pure_axis_extreme(a, &lower, &upper, axis, d);
    let force = match (extreme(Direction::Positive), extreme(Direction::Negative)) {
        (Some(up), Some(down)) => up.min(-down),
        _ => return Speed::Unreachable,
    };
    // Upright, heave thrust first has to cancel the net buoyancy.
    let force = if axis == 2 {
        let net = (params.water_density * params.robot_volume - params.robot_mass) * params.gravity;
        force - net.abs()
    } else {
        force
    };
    if force <= 1e-9 {
        return Speed::Unreachable;
    }
    let drag = params.water_density * params.drag_coefficients[axis] * params.drag_areas[axis];
    if drag > 0.0 && drag.is_finite() {
        Speed::Terminal((2.0 * force / drag).sqrt())
    } else {
        Speed::NoDragData
    }
}

/// What to play: which axes, how hard, how long.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExcitationSettings {
    /// Axes to excite, in twist order.
    pub axes: [bool; 6],
    /// Amplitude per axis (m/s, rad/s): the larger steps and the chirp's peak.
    pub amplitude: [f64; 6],
    /// How long each step is held, per axis (s).
    pub step_s: [f64; 6],
    /// Rest at zero before each axis and after each step and chirp (s).
    pub rest_s: f64,
    /// Duration of each axis's chirp (s); 0 = no chirp.
    pub chirp_s: f64,
    /// The chirp's start frequency (Hz).
    pub chirp_start_hz: f64,
    /// Its end frequency (Hz).
    pub chirp_end_hz: f64,
}

/// Default step hold (s): several closed-loop time constants, so each level settles.
pub const DEFAULT_STEP_S: f64 = 4.0;
/// Default rest (s).
pub const DEFAULT_REST_S: f64 = 3.0;
/// Default chirp (s, Hz).
pub const DEFAULT_CHIRP: (f64, f64, f64) = (20.0, 0.2, 1.5);

impl ExcitationSettings {
    /// Defaults within `limits`: every axis that can be excited; amplitude half the amplitude
    /// limit (40 % of the terminal speed) on the linear axes, capped at 0.4 m/s, and 0.3 rad/s
    /// of yaw, 0.2 rad/s of roll and pitch (capped at their limits), raised to 2.5 times the
    /// deadband so the smaller steps track; each step held 4 s, or less where 80 % of the excursion limit
    /// asks for it; 3 s rests; a 20 s chirp from 0.2 to 1.5 Hz.
    pub fn for_vehicle(limits: &ExcitationLimits) -> Self {
        let base = [0.4, 0.4, 0.4, 0.2, 0.2, 0.3];
        let amplitude: [f64; 6] = std::array::from_fn(|k| {
            let wanted = if k < 3 {
                (0.5 * limits.amplitude[k]).min(base[k])
            } else {
                base[k]
            };
            wanted
                .max(2.5 * limits.deadband[k])
                .min(limits.amplitude[k])
        });
        let axes = std::array::from_fn(|k| amplitude[k] > 0.0);
        let step_s = std::array::from_fn(|k| {
            if amplitude[k] > 0.0 {
                DEFAULT_STEP_S.min(0.8 * limits.excursion[k] / amplitude[k])
            } else {
                DEFAULT_STEP_S
            }
        });
        Self {
            axes,
            amplitude,
            step_s,
            rest_s: DEFAULT_REST_S,
            chirp_s: DEFAULT_CHIRP.0,
            chirp_start_hz: DEFAULT_CHIRP.1,
            chirp_end_hz: DEFAULT_CHIRP.2,
        }
    }

    /// Sets amplitudes from `items`: a number for every axis, or `AXIS=NUMBER` for one (m/s or
    /// rad/s; checked against the limits by [`Excitation::new`]).
    pub fn set_amplitudes(&mut self, items: &[&str]) -> Result<(), ExcitationError> {
        for item in items {
            let item = item.trim();
            let (axes, text) = match item.split_once('=') {
                Some((name, value)) => {
                    let k =
                        axis_index(name.trim()).ok_or_else(|| ExcitationError::UnknownAxis {
                            name: name.trim().to_owned(),
                        })?;
                    (k..k + 1, value.trim())
                }
                None => (0..6, item),
            };
            let value: f64 = text.parse().map_err(|_| ExcitationError::NotANumber {
                item: item.to_owned(),
                text: text.to_owned(),
            })?;
            for k in axes {
                self.amplitude[k] = value;
            }
        }
        Ok(())
    }

    /// Selects only the named axes (`surge`, ..., `yaw`; `all` for every one).
    pub fn select_axes(&mut self, names: &[&str]) -> Result<(), ExcitationError> {
        let mut axes = [false; 6];
        for name in names {
            if *name == "all" {
                axes = [true; 6];
                continue;
            }
            let k = axis_index(name).ok_or_else(|| ExcitationError::UnknownAxis {
                name: (*name).to_owned(),
            })?;
            axes[k] = true;
        }
        self.axes = axes;
        Ok(())
    }
}

/// The params an identification run is played through: `params` with each axis's
/// `velocity_acceleration_limit` raised to [`shaping::derived_maximum`] (the whole of its
/// largest pure wrench over `total_mass_inertia`, m/s^2 or rad/s^2; a higher given limit is
/// kept) and `velocity_jerk_limit` 0 (derived: that acceleration reached in
/// [`shaping::DERIVED_RAMP_S`]). An axis without a total mass has no maximum to raise to: both
/// limits become 0, which leaves it unshaped. Nothing else changes (gains, feed-forwards,
/// total masses): the vehicle still tracks through the same loop, but the chirps reach it
/// instead of being cut to the shipped limits' triangle waves.
pub fn identification_params(params: &ChassisControllerParams) -> ChassisControllerParams {
    let mut run = params.clone();
    let maximum = shaping::derived_maximum(params);
    for (k, &most) in maximum.iter().enumerate() {
        let given = params.velocity_acceleration_limit[k];
        run.velocity_acceleration_limit[k] = if most > 0.0 { most.max(given) } else { 0.0 };
        run.velocity_jerk_limit[k] = 0.0;
    }
    run
}

/// The index of an axis by its [`AXIS_LABELS`] name.
pub fn axis_index(name: &str) -> Option<usize> {
    AXIS_LABELS.iter().position(|label| *label == name)
}

/// What a segment plays on its axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SegmentKind {
    /// A constant command (m/s, rad/s).
    Step {
        /// The level.
        level: f64,
    },
    /// A linear chirp with raised-cosine ramps.
    Chirp {
        /// Peak (m/s, rad/s).
        amplitude: f64,
        /// Start frequency (Hz).
        start_hz: f64,
        /// End frequency (Hz).
        end_hz: f64,
    },
}

/// One segment of the sequence: a step or chirp on one axis; between segments the command is
/// zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The axis, in twist order.
    pub axis: usize,
    /// When it starts (s from the sequence's start).
    pub start_s: f64,
    /// How long it lasts (s).
    pub duration_s: f64,
    /// What it plays.
    pub kind: SegmentKind,
}

impl Segment {
    /// The command on its axis `tau` s after its start (`0 <= tau < duration_s`).
    fn value(&self, tau: f64) -> f64 {
        match self.kind {
            SegmentKind::Step { level } => level,
            SegmentKind::Chirp {
                amplitude,
                start_hz,
                end_hz,
            } => {
                let t = self.duration_s;
                let phase = std::f64::consts::TAU
                    * (start_hz * tau + (end_hz - start_hz) * tau * tau / (2.0 * t));
                amplitude * ramp(tau, t) * phase.sin()
            }
        }
    }
}

/// Raised-cosine window: rises from 0 to 1 over the first `min(T/4, 2 s)`, falls back to 0
/// over the last as long.
fn ramp(tau: f64, total: f64) -> f64 {
    let width = (0.25 * total).min(MAX_RAMP_S);
    let edge = tau.min(total - tau).max(0.0);
    if edge >= width {
        1.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * edge / width).cos())
    }
}

/// A validated excitation sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct Excitation {
    segments: Vec<Segment>,
    duration_s: f64,
    excursion: [f64; 6],
}

impl Excitation {
    /// The sequence of `settings`, checked against `limits`.
    pub fn new(
        settings: &ExcitationSettings,
        limits: &ExcitationLimits,
    ) -> Result<Self, ExcitationError> {
        limits.validate()?;
        validate_settings(settings, limits)?;
        let (segments, duration_s) = plan(settings);
        let mut excitation = Self {
            segments,
            duration_s,
            excursion: [0.0; 6],
        };
        if duration_s > limits.duration_s {
            return Err(ExcitationError::TooLong {
                total_s: duration_s,
                limit_s: limits.duration_s,
            });
        }
        excitation.excursion = excitation.nominal_excursion();
        for k in 0..6 {
            if excitation.excursion[k] > limits.excursion[k] {
                return Err(ExcitationError::Excursion {
                    axis: AXIS_LABELS[k],
                    value: excitation.excursion[k],
                    unit: UNITS[k].1,
                    limit: limits.excursion[k],
                });
            }
        }
        Ok(excitation)
    }

    /// The commanded body twist `t_s` s after the start (m/s, rad/s): zero before 0 and from
    /// [`Self::duration_s`] on, and for a NaN time.
    pub fn command(&self, t_s: f64) -> Vector6<f64> {
        let mut twist = Vector6::zeros();
        if let Some(segment) = self.segment_at(t_s) {
            twist[segment.axis] = segment.value(t_s - segment.start_s);
        }
        twist
    }

    /// The segment playing at `t_s`, if any (between segments the command is zero).
    pub fn segment_at(&self, t_s: f64) -> Option<&Segment> {
        if !(t_s >= 0.0 && t_s < self.duration_s) {
            return None;
        }
        let next = self.segments.partition_point(|s| s.start_s <= t_s);
        let segment = self.segments.get(next.checked_sub(1)?)?;
        (t_s < segment.start_s + segment.duration_s).then_some(segment)
    }

    /// Its length (s); it ends with a rest.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Its segments in time order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The largest nominal excursion per axis (m, rad): the running integral of the command.
    pub fn excursion(&self) -> [f64; 6] {
        self.excursion
    }

    fn nominal_excursion(&self) -> [f64; 6] {
        let mut integral = [0.0f64; 6];
        let mut largest = [0.0f64; 6];
        let steps = (self.duration_s / EXCURSION_DT_S).ceil() as u64;
        for i in 0..steps {
            // Midpoint rule: exact for the steps, within round-off for the chirp.
            let command = self.command((i as f64 + 0.5) * EXCURSION_DT_S);
            for k in 0..6 {
                integral[k] += command[k] * EXCURSION_DT_S;
                largest[k] = largest[k].max(integral[k].abs());
            }
        }
        largest
    }
}

fn duration_error(name: String, value: f64, rule: &str) -> ExcitationError {
    ExcitationError::Duration {
        name,
        value,
        rule: rule.to_owned(),
    }
}

fn validate_settings(
    settings: &ExcitationSettings,
    limits: &ExcitationLimits,
) -> Result<(), ExcitationError> {
    if !settings.axes.iter().any(|&on| on) {
        return Err(ExcitationError::NoAxis);
    }
    for k in (0..6).filter(|&k| settings.axes[k]) {
        validate_axis(settings, limits, k)?;
    }
    let rest = settings.rest_s;
    if !(rest.is_finite() && (0.0..=MAX_STEP_S).contains(&rest)) {
        return Err(duration_error(
            "rest_s".to_owned(),
            rest,
            &format!("must be between 0 and {MAX_STEP_S} s"),
        ));
    }
    let chirp = settings.chirp_s;
    if !(chirp.is_finite() && (0.0..=MAX_CHIRP_S).contains(&chirp)) {
        return Err(duration_error(
            "chirp_s".to_owned(),
            chirp,
            &format!("must be between 0 (no chirp) and {MAX_CHIRP_S} s"),
        ));
    }
    if chirp > 0.0 {
        validate_band(settings)?;
    }
    Ok(())
}

fn validate_axis(
    settings: &ExcitationSettings,
    limits: &ExcitationLimits,
    k: usize,
) -> Result<(), ExcitationError> {
    let a = settings.amplitude[k];
    let error = |rule: String| ExcitationError::Amplitude {
        axis: AXIS_LABELS[k],
        value: a,
        unit: UNITS[k].0,
        rule,
    };
    if limits.amplitude[k] == 0.0 {
        return Err(error(
            "the thrusters cannot push along this axis on their own (no pure wrench within \
             the bounds): leave it out"
                .to_owned(),
        ));
    }
    if !(a.is_finite() && a > 0.0) {
        return Err(error("must be a finite number > 0".to_owned()));
    }
    if a > limits.amplitude[k] {
        return Err(error(format!(
            "more than the limit of {} {}",
            limits.amplitude[k], UNITS[k].0
        )));
    }
    if 0.5 * a < limits.deadband[k] {
        return Err(error(format!(
            "the smaller steps (half of it) are inside pose_lock_deadband {}: the axis would \
             hold instead of move; at least {}",
            limits.deadband[k],
            2.0 * limits.deadband[k]
        )));
    }
    let step = settings.step_s[k];
    if !(step.is_finite() && step > 0.0 && step <= MAX_STEP_S) {
        return Err(duration_error(
            format!("step_s of {}", AXIS_LABELS[k]),
            step,
            &format!("must be > 0 and at most {MAX_STEP_S} s"),
        ));
    }
    Ok(())
}

fn validate_band(settings: &ExcitationSettings) -> Result<(), ExcitationError> {
    let (f0, f1) = (settings.chirp_start_hz, settings.chirp_end_hz);
    let error = |rule: String| ExcitationError::ChirpBand {
        start_hz: f0,
        end_hz: f1,
        rule,
    };
    if !(f0.is_finite() && f1.is_finite() && f0 > 0.0 && f0 < f1 && f1 <= MAX_CHIRP_HZ) {
        return Err(error(format!(
            "must be finite, 0 < start < end <= {MAX_CHIRP_HZ} Hz"
        )));
    }
    if settings.chirp_s * f0 < 1.0 {
        return Err(error(format!(
            "a {} s chirp must last at least one period of its start frequency",
            settings.chirp_s
        )));
    }
    Ok(())
}

/// The segments of `settings` (already validated) and the sequence's length (s).
fn plan(settings: &ExcitationSettings) -> (Vec<Segment>, f64) {
    let mut segments = Vec::new();
    let mut t = 0.0;
    for axis in (0..6).filter(|&k| settings.axes[k]) {
        t += settings.rest_s;
        for fraction in STEP_LEVELS {
            segments.push(Segment {
                axis,
                start_s: t,
                duration_s: settings.step_s[axis],
                kind: SegmentKind::Step {
                    level: fraction * settings.amplitude[axis],
                },
            });
            t += settings.step_s[axis] + settings.rest_s;
        }
        if settings.chirp_s > 0.0 {
            segments.push(Segment {
                axis,
                start_s: t,
                duration_s: settings.chirp_s,
                kind: SegmentKind::Chirp {
                    amplitude: settings.amplitude[axis],
                    start_hz: settings.chirp_start_hz,
                    end_hz: settings.chirp_end_hz,
                },
            });
            t += settings.chirp_s + settings.rest_s;
        }
    }
    // It always ends on a rest: at least one second of zero after the last segment.
    let end = segments
        .last()
        .map_or(0.0, |s| (s.start_s + s.duration_s + 1.0).max(t));
    (segments, end)
}

impl std::fmt::Display for Excitation {
    /// Its length and nominal excursion, then one line per segment (start, axis, length,
    /// step level or chirp amplitude and band).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "excitation: {:.1} s; nominal excursion per axis (m, m, m, rad, rad, rad): {:?}",
            self.duration_s(),
            self.excursion().map(|e| (e * 1000.0).round() / 1000.0)
        )?;
        for segment in self.segments() {
            let what = match segment.kind {
                SegmentKind::Step { level } => format!("step {level:+.3}"),
                SegmentKind::Chirp {
                    amplitude,
                    start_hz,
                    end_hz,
                } => format!("chirp {amplitude:.3}, {start_hz} to {end_hz} Hz"),
            };
            writeln!(
                f,
                "  {:7.1} s  {:5}  {:5.1} s  {what}",
                segment.start_s, AXIS_LABELS[segment.axis], segment.duration_s
            )?;
        }
        Ok(())
    }
}
