//! Thruster faults found at run time from what the controller already knows: the thrust each
//! motor was given, and the motion the odometry shows, through a vehicle model
//! ([`VehicleModel`]: by default the params file's own figures).
//!
//! The residual wrench ([`observer`]) is what acted on the vehicle beyond the model. A motor
//! that gives only `1 - delta` of its thrust adds `-delta a_i T_i` to it (`a_i` its column of
//! the motor coefficient matrix, `T_i` its thrust): that signature names the motor. Per
//! motor, a CUSUM test (Page 1954) on the change of the residual from its slowly learned
//! baseline, along that signature, weighted by the residual's measured noise per axis:
//! per odometry sample, with `e` the change and `s = a_i T_i`,
//! `llr = delta0 <-e, s> - delta0^2 / 2 <s, s>` (the log-likelihood ratio of a loss `delta0`
//! against none, for Gaussian noise), `S = max(0, S + llr)`, detection at `S >= h`.
//!
//! What keeps it quiet where it must be:
//! - a steady current, a wrong buoyancy or centre-of-buoyancy figure: constant residuals, the
//!   baseline takes them in before the test starts and tracks them slowly after;
//! - a bad drag or mass figure: its residual lies along the axis of motion, not along one
//!   motor's column (whose torque part sets it apart); a sample whose change is not mostly
//!   along the motor's signature (squared cosine below `min_fit`) counts against it, and so
//!   does one asking for more than `max_loss` of the motor's thrust;
//! - a motor asked for too little thrust to tell (below `min_thrust_fraction` of its range, or
//!   a signature below `min_signal` in noise units): no evidence either way, the statistic
//!   fades;
//! - a saturated allocation (the thrusters' real limits then differ from the model's): no
//!   evidence either way for every motor but the saturated one, when only one is (a dead
//!   motor's command climbs to its bound as the loops ask it for more);
//! - a manoeuvre: while the controller's reference or hold target moves, for
//!   `settle_s` after, and while the vehicle turns faster than `max_turn_rate`, errors in the mass,
//!   inertia, lag and latency figures dominate the residual: no evidence either way, and the
//!   baseline follows the residual quickly (0.5 s). A fault is found once the vehicle holds or
//!   cruises steadily.
//! - a change whose force part and torque part ask for different losses of the motor: a lost
//!   thrust takes both in proportion, a model error rarely does.
//!
//! Fixed-size state and no heap: [`FaultDetector::observe`] runs on the control thread, in
//! the tick ([`crate::tick::VehicleTick`] through [`FaultMonitor`]). See
//! docs/thruster-faults.md for the thresholds, the false-alarm counts and detection times.

pub mod observer;

use nalgebra::{Vector3, Vector6};

pub use observer::{DEFAULT_THRUST_LAG_S, VehicleModel};

use crate::MAX_MOTORS;
use crate::controller::{ChassisController, Odometry, unit_quaternion};
use crate::params::ChassisControllerParams;
use crate::supervisor::{Decision, Stamped};
use observer::Observer;

/// The detector's tuning. The defaults are the ones docs/thruster-faults.md measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultSettings {
    /// Momentum observer gain (1/s): the residual's bandwidth.
    pub observer_gain: f64,
    /// The loss `delta0` (fraction of the thrust) the CUSUM is designed for.
    pub design_loss: f64,
    /// Detection threshold `h` on the CUSUM statistic (nats).
    pub threshold: f64,
    /// Least squared cosine between the residual's change and a motor's signature for a
    /// sample to count for that motor.
    pub min_fit: f64,
    /// Largest loss a sample may ask of a motor (fraction of its thrust) to count for it.
    pub max_loss: f64,
    /// Least thrust, as a fraction of the motor's largest bound, for a sample to be evidence.
    pub min_thrust_fraction: f64,
    /// Least signature energy `<s, s>` (noise units squared, per sample) to be evidence.
    pub min_signal: f64,
    /// Least residual noise assumed per axis, as a fraction of the largest wrench one motor
    /// gives on that axis (model errors below the odometry's noise).
    pub noise_floor_fraction: f64,
    /// Time constant of the residual's baseline (s).
    pub baseline_time_s: f64,
    /// Time constant of the residual noise estimate (s).
    pub noise_time_s: f64,
    /// Time after the controller starts driving during which the baseline and noise are
    /// learned and nothing is tested (s).
    pub warm_up_s: f64,
    /// Time after a detection during which the baseline follows the residual quickly and
    /// nothing is tested (s).
    pub holdoff_s: f64,
    /// Fraction of the statistic kept per sample when a sample is no evidence either way.
    pub fade: f64,
    /// Time constant of the low-pass on the residual before the test (s): the odometry's
    /// velocity noise passes the observer unfiltered. The evidence of a sample is scaled by
    /// the sample period over twice this (about one independent sample per two time
    /// constants), so the threshold stays in nats.
    pub smoothing_s: f64,
    /// Time after the reference last accelerated before samples count (s).
    pub settle_s: f64,
    /// Time after the hold target last jumped before samples count (s): a new attitude or
    /// position target takes the vehicle longer to reach than a velocity step.
    pub target_settle_s: f64,
    /// Largest body turn rate at which samples count (rad/s).
    pub max_turn_rate: f64,
}

impl Default for FaultSettings {
    fn default() -> Self {
        Self {
            observer_gain: 2.0,
            design_loss: 0.5,
            threshold: 6.0,
            min_fit: 0.6,
            max_loss: 1.3,
            min_thrust_fraction: 0.02,
            min_signal: 0.02,
            noise_floor_fraction: 0.01,
            baseline_time_s: 5.0,
            noise_time_s: 20.0,
            warm_up_s: 3.0,
            holdoff_s: 3.0,
            fade: 0.98,
            smoothing_s: 0.1,
            settle_s: 1.0,
            target_settle_s: 4.0,
            max_turn_rate: 0.15,
        }
    }
}

/// Why a detector could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FaultError {
    /// A setting is out of its range.
    #[error("fault detection setting {name} = {value} is out of range: {rule}")]
    Setting {
        /// The setting's field name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        rule: &'static str,
    },
    /// The vehicle model holds a non-finite, negative or zero figure.
    #[error("the fault detector's vehicle model has a non-finite, negative or zero figure")]
    Model,
    /// The motor count is 0 or more than [`MAX_MOTORS`].
    #[error("the fault detector takes 1 to {MAX_MOTORS} motors, not {0}")]
    MotorCount(usize),
}

impl FaultSettings {
    /// Checks every field's range; the error names the field.
    pub fn validate(&self) -> Result<(), FaultError> {
        let checks: [(&'static str, f64, bool, &'static str); 17] = [
            (
                "observer_gain",
                self.observer_gain,
                self.observer_gain > 0.0 && self.observer_gain <= 100.0,
                "in (0, 100] 1/s",
            ),
            (
                "design_loss",
                self.design_loss,
                self.design_loss > 0.0 && self.design_loss <= 1.0,
                "in (0, 1]",
            ),
            ("threshold", self.threshold, self.threshold > 0.0, "> 0"),
            (
                "min_fit",
                self.min_fit,
                (0.0..=1.0).contains(&self.min_fit),
                "in [0, 1]",
            ),
            ("max_loss", self.max_loss, self.max_loss >= 1.0, ">= 1"),
            (
                "min_thrust_fraction",
                self.min_thrust_fraction,
                (0.0..1.0).contains(&self.min_thrust_fraction),
                "in [0, 1)",
            ),
            (
                "min_signal",
                self.min_signal,
                self.min_signal >= 0.0,
                ">= 0",
            ),
            (
                "noise_floor_fraction",
                self.noise_floor_fraction,
                self.noise_floor_fraction > 0.0,
                "> 0",
            ),
            (
                "baseline_time_s",
                self.baseline_time_s,
                self.baseline_time_s > 0.0,
                "> 0 s",
            ),
            (
                "noise_time_s",
                self.noise_time_s,
                self.noise_time_s > 0.0,
                "> 0 s",
            ),
            ("warm_up_s", self.warm_up_s, self.warm_up_s >= 0.0, ">= 0 s"),
            ("holdoff_s", self.holdoff_s, self.holdoff_s >= 0.0, ">= 0 s"),
            (
                "fade",
                self.fade,
                (0.0..=1.0).contains(&self.fade),
                "in [0, 1]",
            ),
            (
                "smoothing_s",
                self.smoothing_s,
                (0.0..=1.0).contains(&self.smoothing_s),
                "in [0, 1] s",
            ),
            ("settle_s", self.settle_s, self.settle_s >= 0.0, ">= 0 s"),
            (
                "target_settle_s",
                self.target_settle_s,
                self.target_settle_s >= 0.0,
                ">= 0 s",
            ),
            (
                "max_turn_rate",
                self.max_turn_rate,
                self.max_turn_rate > 0.0,
                "> 0 rad/s",
            ),
        ];
        for (name, value, ok, rule) in checks {
            // A NaN fails every comparison above, so it lands here too.
            if !(ok && value.is_finite()) {
                return Err(FaultError::Setting { name, value, rule });
            }
        }
        Ok(())
    }
}

/// A motor found weak or dead, with the evidence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// The motor (index in the params file's motor order).
    pub motor: usize,
    /// When the test crossed its threshold (ns, the tick's clock).
    pub at_ns: u64,
    /// When the statistic last left zero: about when the fault began (ns).
    pub onset_ns: u64,
    /// The estimated loss: the fraction of its commanded thrust the motor did not give (1:
    /// dead), averaged over about the last 10 samples.
    pub loss_fraction: f64,
    /// The CUSUM statistic at detection (nats).
    pub statistic: f64,
    /// The thrust the motor was commanded at detection (N, through the spin-up lag).
    pub thrust_n: f64,
    /// The change of the residual wrench from its baseline at detection (N, N m, body FLU).
    pub residual_change: Vector6<f64>,
}

/// Time constant of the baseline while a manoeuvre or a hold-off keeps the tests off (s).
const FAST_BASELINE_S: f64 = 0.5;

/// What keeps a sample from being evidence.
struct Gates<'a> {
    manoeuvre: bool,
    saturated: &'a [bool],
    disabled: &'a [bool],
}

/// One motor's test.
#[derive(Clone, Copy, Debug, Default)]
struct MotorTest {
    statistic: f64,
    onset_ns: u64,
    /// The loss estimate, averaged over the last [`LOSS_AVERAGE_SAMPLES`] or so samples.
    loss: f64,
}

/// About how many samples the reported loss estimate averages: the observer's residual rises
/// over its first time constant, so an average since the onset would read low.
const LOSS_AVERAGE_SAMPLES: f64 = 10.0;

impl MotorTest {
    fn add(&mut self, llr: f64, loss: f64, now_ns: u64) {
        if self.statistic <= 0.0 {
            self.onset_ns = now_ns;
            self.loss = loss;
        }
        self.statistic = (self.statistic + llr).max(0.0);
        self.loss += (loss - self.loss) / LOSS_AVERAGE_SAMPLES;
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Learning the baseline and noise: samples taken in so far.
    WarmUp {
        samples: u32,
    },
    Testing,
    /// After a detection, until this time (ns).
    Holdoff {
        until_ns: u64,
    },
}

/// The residual and the per-motor tests. Fixed size; see the module's description.
#[derive(Clone, Debug)]
pub struct FaultDetector {
    settings: FaultSettings,
    model: VehicleModel,
    motor_count: usize,
    /// Column i of the motor coefficient matrix: motor i's wrench per Newton.
    columns: [[f64; 6]; MAX_MOTORS],
    /// Least thrust per motor to count as evidence (N).
    min_thrust: [f64; MAX_MOTORS],
    noise_floor: Vector6<f64>,
    observer: Observer,
    /// The residual through the low-pass (N, N m).
    smoothed: Vector6<f64>,
    /// The latest odometry twist (body, m/s and rad/s).
    last_twist: Vector6<f64>,
    /// The weight of one sample's evidence: its period over twice the smoothing's time
    /// constant, at most 1.
    independence: f64,
    baseline: Vector6<f64>,
    variance: Vector6<f64>,
    tests: [MotorTest; MAX_MOTORS],
    phase: Phase,
    started_ns: u64,
    last_sample_ns: u64,
}

impl FaultDetector {
    /// A detector for the vehicle of `params` (validated) through `model`.
    pub fn new(
        params: &ChassisControllerParams,
        model: VehicleModel,
        settings: FaultSettings,
    ) -> Result<Self, FaultError> {
        settings.validate()?;
        if !model.is_valid() {
            return Err(FaultError::Model);
        }
        let n = params.motor_coefficients.ncols();
        if n == 0 || n > MAX_MOTORS {
            return Err(FaultError::MotorCount(n));
        }
        let mut columns = [[0.0; 6]; MAX_MOTORS];
        let mut min_thrust = [0.0; MAX_MOTORS];
        let mut noise_floor = Vector6::zeros();
        for i in 0..n {
            let range = params.motor_lower_bounds[i]
                .abs()
                .max(params.motor_upper_bounds[i].abs());
            min_thrust[i] = settings.min_thrust_fraction * range;
            for k in 0..6 {
                columns[i][k] = params.motor_coefficients[(k, i)];
                let reach = columns[i][k].abs() * range * settings.noise_floor_fraction;
                noise_floor[k] = f64::max(noise_floor[k], reach);
            }
        }
        // An axis no motor acts on still needs a positive floor for the weights.
        noise_floor.apply(|v| *v = v.max(1e-6));
        Ok(Self {
            settings,
            model,
            motor_count: n,
            columns,
            min_thrust,
            noise_floor,
            observer: Observer::new(settings.observer_gain),
            smoothed: Vector6::zeros(),
            last_twist: Vector6::zeros(),
            independence: 1.0,
            baseline: Vector6::zeros(),
            variance: noise_floor.component_mul(&noise_floor),
            tests: [MotorTest::default(); MAX_MOTORS],
            phase: Phase::WarmUp { samples: 0 },
            started_ns: 0,
            last_sample_ns: 0,
        })
    }

    /// The detector on the controller's own model ([`VehicleModel::from_params`]) with the
    /// default settings.
    pub fn from_params(params: &ChassisControllerParams) -> Result<Self, FaultError> {
        Self::new(
            params,
            VehicleModel::from_params(params),
            FaultSettings::default(),
        )
    }

    /// The settings in use.
    pub fn settings(&self) -> &FaultSettings {
        &self.settings
    }

    /// The model in use.
    pub fn model(&self) -> &VehicleModel {
        &self.model
    }

    /// Forgets the residual and the tests: the next active sample starts a warm-up.
    pub fn reset(&mut self) {
        self.observer.reset();
        self.tests = [MotorTest::default(); MAX_MOTORS];
        self.phase = Phase::WarmUp { samples: 0 };
        self.variance = self.noise_floor.component_mul(&self.noise_floor);
        self.baseline = Vector6::zeros();
        self.smoothed = Vector6::zeros();
    }

    /// Each motor's CUSUM statistic now (nats), in motor order.
    pub fn statistics(&self) -> [f64; MAX_MOTORS] {
        std::array::from_fn(|i| self.tests[i].statistic)
    }

    /// The residual wrench now (N, N m, body FLU).
    pub fn residual(&self) -> Vector6<f64> {
        *self.observer.residual()
    }

    /// Integrates the model over the `dt_s` since the previous tick, with `thrust` (N per
    /// motor) the thrust commanded at that tick, at the latest odometry's twist and
    /// orientation. Call once per tick while the controller drives, before
    /// [`Self::sample`]. Allocates nothing.
    pub fn advance(&mut self, thrust: &[f64], odometry: &Odometry, dt_s: f64) {
        let Ok(orientation) = unit_quaternion(&odometry.orientation) else {
            return;
        };
        let n = self.motor_count.min(thrust.len());
        self.observer.advance(
            &self.model,
            &self.columns[..n],
            &thrust[..n],
            &odometry.twist,
            &orientation,
            dt_s,
        );
    }

    /// Takes in a new odometry sample at `now_ns` and runs the tests. `manoeuvre`: the
    /// controller manoeuvred since the previous sample (no evidence either way);
    /// `saturated`: per motor, whether it was on a bound since the previous sample (no
    /// evidence for the others); `disabled`: motors held at 0 N (not
    /// tested). Returns a detection when one motor's test crossed the threshold. Allocates
    /// nothing.
    pub fn sample(
        &mut self,
        now_ns: u64,
        odometry: &Odometry,
        manoeuvre: bool,
        saturated: &[bool],
        disabled: &[bool],
    ) -> Option<Detection> {
        if !self.observer.started() {
            self.started_ns = now_ns;
        }
        self.observer.measure(&self.model, &odometry.twist);
        self.last_twist = odometry.twist;
        let dt_s = now_ns.saturating_sub(self.last_sample_ns) as f64 * 1e-9;
        self.last_sample_ns = now_ns;
        let raw = *self.observer.residual();
        let smoothing = self.settings.smoothing_s;
        let keep = if smoothing > 0.0 {
            (-dt_s / smoothing).exp()
        } else {
            0.0
        };
        self.smoothed = raw + (self.smoothed - raw) * keep;
        self.independence = if smoothing > 0.0 {
            (dt_s / (2.0 * smoothing)).min(1.0)
        } else {
            1.0
        };
        let residual = self.smoothed;
        match self.phase {
            Phase::WarmUp { samples } => {
                self.learn_mean(&residual, samples);
                let elapsed = now_ns.saturating_sub(self.started_ns) as f64 * 1e-9;
                self.phase = if elapsed >= self.settings.warm_up_s {
                    Phase::Testing
                } else {
                    Phase::WarmUp {
                        samples: samples + 1,
                    }
                };
                None
            }
            Phase::Holdoff { until_ns } => {
                let fast = (dt_s / FAST_BASELINE_S).min(1.0);
                self.baseline += (residual - self.baseline) * fast;
                if now_ns >= until_ns {
                    self.phase = Phase::Testing;
                }
                None
            }
            Phase::Testing => {
                let gates = Gates {
                    manoeuvre,
                    saturated,
                    disabled,
                };
                self.test(now_ns, &residual, dt_s, &gates)
            }
        }
    }

    /// Warm-up: the baseline and the noise as plain means of what came so far.
    fn learn_mean(&mut self, residual: &Vector6<f64>, samples: u32) {
        let weight = 1.0 / f64::from(samples + 1);
        self.baseline += (residual - self.baseline) * weight;
        let change = residual - self.baseline;
        let floor = self.noise_floor.component_mul(&self.noise_floor);
        let estimate = self.variance + (change.component_mul(&change) - self.variance) * weight;
        self.variance = estimate.sup(&floor);
    }

    fn test(
        &mut self,
        now_ns: u64,
        residual: &Vector6<f64>,
        dt_s: f64,
        gates: &Gates<'_>,
    ) -> Option<Detection> {
        let change = residual - self.baseline;
        let weights = self.variance.map(|v| 1.0 / v);
        let energy = change.component_mul(&change).dot(&weights);
        let thrust = *self.observer.lagged_thrust();
        let turning = odometry_turn_rate(&self.last_twist) > self.settings.max_turn_rate;
        for (i, &motor_thrust) in thrust.iter().enumerate().take(self.motor_count) {
            let off = gates.disabled.get(i).copied().unwrap_or(false);
            let others_saturated = gates
                .saturated
                .iter()
                .enumerate()
                .any(|(j, &on_bound)| on_bound && j != i);
            let evidence = (!gates.manoeuvre && !others_saturated && !off && !turning)
                .then(|| self.evidence(i, motor_thrust, &change, &weights, energy))
                .flatten();
            match evidence {
                Some((llr, loss)) => self.tests[i].add(llr, loss, now_ns),
                None => self.tests[i].statistic *= self.settings.fade,
            }
        }
        let quiet = self.tests[..self.motor_count]
            .iter()
            .all(|t| t.statistic < 0.25 * self.settings.threshold);
        // A manoeuvre's residual is the model's error in motion and at the new attitude: the
        // baseline follows it quickly, so that the test starts afresh when the motion ends.
        let saturated = gates.saturated.iter().any(|&s| s);
        if gates.manoeuvre || turning {
            self.baseline += change * (dt_s / FAST_BASELINE_S).min(1.0);
        } else if quiet && !saturated {
            self.track(&change, dt_s);
        }
        self.decide(now_ns, &thrust, &change)
    }

    /// Motor `i`'s log-likelihood ratio and loss estimate for this sample, `None` when its
    /// thrust is too small to tell.
    fn evidence(
        &self,
        i: usize,
        thrust: f64,
        change: &Vector6<f64>,
        weights: &Vector6<f64>,
        energy: f64,
    ) -> Option<(f64, f64)> {
        if thrust.abs() < self.min_thrust[i] {
            return None;
        }
        let signature = Vector6::from_fn(|k, _| self.columns[i][k] * thrust);
        let signal = signature.component_mul(&signature).dot(weights);
        if signal < self.settings.min_signal {
            return None;
        }
        // A lost thrust moves the residual against the signature.
        let along = -change.component_mul(&signature).dot(weights);
        let loss = along / signal;
        let d0 = self.settings.design_loss;
        let explained = along > 0.0
            && fit(along, signal, energy) >= self.settings.min_fit
            && loss <= self.settings.max_loss
            && self.parts_fit(&signature, change, weights);
        let llr = if explained {
            d0 * along - 0.5 * d0 * d0 * signal
        } else {
            -0.5 * d0 * d0 * signal
        };
        Some((llr * self.independence, loss))
    }

    /// The force and the torque parts of the change each lie along the signature's, where the
    /// signature has a part above the noise: a lost thrust shows as both a force and its
    /// torque about the centre of mass, a drag or inertia error mostly as one of them.
    fn parts_fit(
        &self,
        signature: &Vector6<f64>,
        change: &Vector6<f64>,
        weights: &Vector6<f64>,
    ) -> bool {
        let mut losses = [None; 2];
        for (part, loss) in losses.iter_mut().enumerate() {
            let (mut signal, mut along, mut energy) = (0.0, 0.0, 0.0);
            for k in 3 * part..3 * part + 3 {
                signal += signature[k] * signature[k] * weights[k];
                along -= change[k] * signature[k] * weights[k];
                energy += change[k] * change[k] * weights[k];
            }
            if signal < self.settings.min_signal {
                continue;
            }
            if along <= 0.0 || fit(along, signal, energy) < self.settings.min_fit {
                return false;
            }
            *loss = Some(along / signal);
        }
        match losses {
            // The two estimates within a factor of two of each other.
            [Some(force), Some(torque)] => force.min(torque) >= 0.5 * force.max(torque),
            _ => true,
        }
    }

    /// Quiet tests: the baseline and the noise follow the residual slowly.
    fn track(&mut self, change: &Vector6<f64>, dt_s: f64) {
        let s = &self.settings;
        let baseline_rate = (dt_s / s.baseline_time_s).min(1.0);
        let noise_rate = (dt_s / s.noise_time_s).min(1.0);
        self.baseline += change * baseline_rate;
        let floor = self.noise_floor.component_mul(&self.noise_floor);
        let estimate = self.variance + (change.component_mul(change) - self.variance) * noise_rate;
        self.variance = estimate.sup(&floor);
    }

    /// The motor whose statistic crossed the threshold, the largest if several did.
    fn decide(
        &mut self,
        now_ns: u64,
        thrust: &[f64; MAX_MOTORS],
        change: &Vector6<f64>,
    ) -> Option<Detection> {
        let (motor, test) = self.tests[..self.motor_count]
            .iter()
            .enumerate()
            .filter(|(_, t)| t.statistic >= self.settings.threshold)
            .max_by(|a, b| a.1.statistic.total_cmp(&b.1.statistic))?;
        let detection = Detection {
            motor,
            at_ns: now_ns,
            onset_ns: test.onset_ns,
            loss_fraction: test.loss,
            statistic: test.statistic,
            thrust_n: thrust[motor],
            residual_change: *change,
        };
        self.tests = [MotorTest::default(); MAX_MOTORS];
        let holdoff_ns = (self.settings.holdoff_s * 1e9) as u64;
        self.phase = Phase::Holdoff {
            until_ns: now_ns.saturating_add(holdoff_ns),
        };
        Some(detection)
    }
}

/// The detector in the vehicle's tick: feeds it each tick, puts a detected motor into the
/// controller's disabled set at once (bounds only: nothing is allocated) and keeps it there
/// across controller swaps, until the controller's configured `disabled_motors` changes to a
/// set without it (the operator's `ros2 param set disabled_motors`, or
/// [`Self::restore`]).
#[derive(Clone, Debug)]
pub struct FaultMonitor {
    detector: Option<FaultDetector>,
    detected: [bool; MAX_MOTORS],
    configured: [bool; MAX_MOTORS],
    last_tick_ns: u64,
    last_odometry_ns: u64,
    thrust: [f64; MAX_MOTORS],
    /// Per motor, on a bound since the last sample.
    saturated: [bool; MAX_MOTORS],
    manoeuvre: bool,
    was_active: bool,
    detections: u32,
    motion: Motion,
}

/// The reference and hold target of the previous tick, and when either last moved (ns).
#[derive(Clone, Copy, Debug, Default)]
struct Motion {
    reference: Vector6<f64>,
    hold_target: crate::station_keeping::Pose,
    moved_ns: u64,
    jumped_ns: u64,
}

/// The odometry older than this stops the detector (ns): the controller's own odometry
/// timeout is the node's; this only keeps the observer from integrating over a gap.
const STALE_ODOMETRY_NS: u64 = 250_000_000;

impl FaultMonitor {
    /// A monitor around `detector` (`None`: detection off) for `controller`.
    pub fn new(detector: Option<FaultDetector>, controller: &ChassisController) -> Self {
        Self {
            detector,
            detected: [false; MAX_MOTORS],
            configured: configured(controller),
            last_tick_ns: 0,
            last_odometry_ns: 0,
            thrust: [0.0; MAX_MOTORS],
            saturated: [false; MAX_MOTORS],
            manoeuvre: false,
            was_active: false,
            detections: 0,
            motion: Motion::default(),
        }
    }

    /// Takes over `previous`'s detected motors (a detector replaced).
    pub fn keep_detected(&mut self, previous: &FaultMonitor) {
        self.detected = previous.detected;
        self.detections = previous.detections;
    }

    /// The detector, if detection is on.
    pub fn detector(&self) -> Option<&FaultDetector> {
        self.detector.as_ref()
    }

    /// The motors found faulty and still held disabled, in motor order.
    pub fn detected(&self) -> &[bool; MAX_MOTORS] {
        &self.detected
    }

    /// How many detections there were since the start.
    pub fn detection_count(&self) -> u32 {
        self.detections
    }

    /// Puts a detected motor back: the next tick's controller drives it again (unless its
    /// configured `disabled_motors` holds it) and the detector starts afresh.
    pub fn restore(&mut self, motor: usize, controller: &mut ChassisController) {
        if motor < MAX_MOTORS && self.detected[motor] {
            self.detected[motor] = false;
            let disabled = configured(controller);
            controller.set_motor_disabled(motor, disabled[motor]);
            if let Some(d) = &mut self.detector {
                d.reset();
            }
        }
    }

    /// After the supervisor's step at `now_ns` that read `odometry` and decided `decision`:
    /// keeps the detected motors disabled in `controller`, feeds the detector, and disables a
    /// newly detected motor. Allocates nothing.
    pub fn after_step(
        &mut self,
        now_ns: u64,
        odometry: &Stamped<Odometry>,
        decision: &Decision,
        controller: &mut ChassisController,
    ) -> Option<Detection> {
        self.follow_configuration(controller);
        let detection = self.feed(now_ns, odometry, decision, controller);
        if let Some(found) = &detection {
            self.detected[found.motor] = true;
            self.detections = self.detections.saturating_add(1);
        }
        for motor in 0..controller.motor_count().min(MAX_MOTORS) {
            if self.detected[motor] && !controller.disabled()[motor] {
                controller.set_motor_disabled(motor, true);
            }
        }
        detection
    }

    /// A changed configured set puts back the detected motors it leaves out.
    fn follow_configuration(&mut self, controller: &ChassisController) {
        let now = configured(controller);
        if now == self.configured {
            return;
        }
        let mut restored = false;
        for (detected, &held) in self.detected.iter_mut().zip(&now) {
            restored |= *detected && !held;
            *detected &= held;
        }
        self.configured = now;
        if restored && let Some(d) = &mut self.detector {
            d.reset();
        }
    }

    fn feed(
        &mut self,
        now_ns: u64,
        odometry: &Stamped<Odometry>,
        decision: &Decision,
        controller: &ChassisController,
    ) -> Option<Detection> {
        let detector = self.detector.as_mut()?;
        let fresh = odometry
            .age_ns(now_ns)
            .is_some_and(|age| age <= STALE_ODOMETRY_NS);
        let dt_ns = now_ns.saturating_sub(self.last_tick_ns);
        self.last_tick_ns = now_ns;
        let active = decision.active() && fresh && dt_ns <= STALE_ODOMETRY_NS;
        if !active {
            if self.was_active {
                detector.reset();
            }
            self.was_active = false;
            return None;
        }
        if self.was_active {
            detector.advance(&self.thrust, &odometry.value, dt_ns as f64 * 1e-9);
        }
        self.was_active = true;
        let n = decision.thrust().len().min(MAX_MOTORS);
        self.thrust[..n].copy_from_slice(&decision.thrust()[..n]);
        for motor in decision.controller.allocation.saturated() {
            if let Some(flag) = self.saturated.get_mut(motor) {
                *flag = true;
            }
        }
        let settings = detector.settings();
        let settle = (settings.settle_s, settings.target_settle_s);
        let moving = self.motion.manoeuvring(now_ns, decision, settle);
        self.manoeuvre |= moving;
        if odometry.received_ns == self.last_odometry_ns {
            return None;
        }
        self.last_odometry_ns = odometry.received_ns;
        let saturated = std::mem::replace(&mut self.saturated, [false; MAX_MOTORS]);
        let manoeuvre = std::mem::replace(&mut self.manoeuvre, false);
        let disabled = controller.disabled();
        let n = disabled.len();
        detector.sample(
            now_ns,
            &odometry.value,
            manoeuvre,
            &saturated[..n],
            disabled,
        )
    }
}

/// The turn rate of a body twist (rad/s).
fn odometry_turn_rate(twist: &Vector6<f64>) -> f64 {
    Vector3::new(twist[3], twist[4], twist[5]).norm()
}

/// The squared cosine between a change and a signature from their products (W metric).
fn fit(along: f64, signal: f64, energy: f64) -> f64 {
    if energy > 0.0 && signal > 0.0 {
        along * along / (signal * energy)
    } else {
        0.0
    }
}

impl Motion {
    /// Whether the controller's reference accelerated within `settle.0` (s) of `now_ns` or
    /// its hold target jumped within `settle.1`.
    fn manoeuvring(&mut self, now_ns: u64, decision: &Decision, settle: (f64, f64)) -> bool {
        let out = &decision.controller;
        let target = &out.hold_target;
        // A tracking axis's part of the target follows the vehicle: only held axes count, and
        // only a jump of a new target (5 cm, 3 deg), not the following's small moves per tick
        // or the station keeper's re-capture when the error passes its limit.
        let shift = target.position - self.hold_target.position;
        let position_moved = (0..3).any(|k| out.locked[k] && shift[k].abs() > 0.05);
        let turned = out.locked[3..].iter().any(|&held| held)
            && target.orientation.angle_to(&self.hold_target.orientation) > 0.05;
        // The reference moves while its shaping accelerates it (more than 0.01 m/s^2 or
        // rad/s^2), not in the last creep onto the command.
        let accelerating = (out.reference - self.reference).amax() > 0.01 * decision.dt_s;
        self.reference = out.reference;
        self.hold_target = *target;
        if accelerating {
            self.moved_ns = now_ns;
        }
        if position_moved || turned {
            self.jumped_ns = now_ns;
        }
        let since = |ns: u64| (now_ns.saturating_sub(ns) as f64) * 1e-9;
        since(self.moved_ns) < settle.0 || since(self.jumped_ns) < settle.1
    }
}

/// The controller's configured `disabled_motors` as flags.
fn configured(controller: &ChassisController) -> [bool; MAX_MOTORS] {
    let mut flags = [false; MAX_MOTORS];
    for &m in &controller.params().disabled_motors {
        if m < MAX_MOTORS {
            flags[m] = true;
        }
    }
    flags
}
