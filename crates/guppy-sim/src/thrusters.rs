//! The simulated thruster chain, as on the real vehicle:
//! CAN throttle frame -> the board's sample-and-hold (PWM = 1500 + 400 x throttle, clamped to
//! 1100..1900 us, updated at 50 Hz, a motor zeroed after 500 ms without a frame) -> T200
//! bollard thrust at the supply voltage ([`guppy_control::thruster::T200Curve`]) -> first-order
//! lag (the propeller spinning up) -> force at the motor's pose.
//!
//! Or, in [`ThrusterMode::DirectForce`], a force in N per motor applied at once, as Gazebo's
//! thruster plugin takes it from the `/sim/motor_forces/m_i` topics (held until replaced, no
//! timeout, no lag, no limits).
//!
//! The lag is integrated exactly for a thrust target held over a physics step, and the force
//! applied during the step is the lag's exact mean over it, so the impulse delivered does not
//! depend on the step size.

use guppy_control::thruster::{PWM_NEUTRAL_US, T200Curve, pwm_from_throttle};
use nalgebra::Vector6;

use crate::SimError;
use crate::model::VehicleModel;
use crate::simulator::{MAX_SIM_SECONDS, MIN_SIM_RATE_HZ};

/// Settings of the simulated thrusters and their board.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrusterSettings {
    /// Supply voltage of the thrusters (V), within the T200 data's 10..20 V. Default 16 V.
    pub supply_voltage_v: f64,
    /// Time constant of the first-order thrust lag (s), >= 0 (0: thrust follows the PWM at
    /// once). Default 0.1 s.
    pub time_constant_s: f64,
    /// Rate at which the board updates each ESC's PWM from the last throttle received (Hz),
    /// > 0. Default 50 Hz (the board's and the ESC's frame rate).
    pub pwm_rate_hz: f64,
    /// A motor whose last frame is this old (s) or older at a PWM update is set to neutral
    /// (1500 us). > 0. Default 0.5 s (the board firmware's timeout).
    pub frame_timeout_s: f64,
}

/// A thruster fault the simulated vehicle suffers at a time, without telling the controller
/// (a fouled propeller, a dead ESC, a cut wire): from `at_s` on, motor `motor` gives
/// `thrust_fraction` of the thrust it is commanded (0: dead).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrusterFault {
    /// The motor (index in `motor_positions`).
    pub motor: usize,
    /// When it happens (simulated s from the start), >= 0.
    pub at_s: f64,
    /// The share of its thrust left, in [0, 1].
    pub thrust_fraction: f64,
}

impl ThrusterFault {
    /// Checks the fault against a vehicle of `motors` motors; the error names the fault.
    pub fn validate(&self, index: usize, motors: usize) -> Result<(), SimError> {
        let invalid = |rule: String| SimError::InvalidParameter {
            name: format!("thrusters.faults (fault {index})"),
            value: format!("[{}, {}, {}]", self.motor, self.at_s, self.thrust_fraction),
            rule,
        };
        if self.motor >= motors {
            return Err(invalid(format!(
                "motor {} does not exist: the vehicle has {motors} (0 to {})",
                self.motor,
                motors.saturating_sub(1)
            )));
        }
        if !(self.at_s >= 0.0 && self.at_s <= MAX_SIM_SECONDS) {
            return Err(invalid(format!(
                "the time must be >= 0 and at most {MAX_SIM_SECONDS} s"
            )));
        }
        if !(0.0..=1.0).contains(&self.thrust_fraction) {
            return Err(invalid("the thrust fraction must be in [0, 1]".to_owned()));
        }
        Ok(())
    }
}

/// Checks each fault against a vehicle of `motors` motors.
pub fn validate_faults(faults: &[ThrusterFault], motors: usize) -> Result<(), SimError> {
    for (index, fault) in faults.iter().enumerate() {
        fault.validate(index, motors)?;
    }
    Ok(())
}

impl Default for ThrusterSettings {
    fn default() -> Self {
        Self {
            supply_voltage_v: 16.0,
            time_constant_s: 0.1,
            pwm_rate_hz: 50.0,
            frame_timeout_s: 0.5,
        }
    }
}

impl ThrusterSettings {
    /// Checks the figures, including that the T200 data cover the supply voltage.
    pub fn validate(&self) -> Result<(), SimError> {
        let checks = [
            ("thrusters.time_constant_s", self.time_constant_s, true),
            ("thrusters.frame_timeout_s", self.frame_timeout_s, false),
        ];
        for (name, value, zero_ok) in checks {
            let ok = (value > 0.0 || (zero_ok && value == 0.0)) && value <= MAX_SIM_SECONDS;
            if !ok {
                let low = if zero_ok { ">= 0" } else { "> 0" };
                return Err(SimError::InvalidParameter {
                    name: name.to_owned(),
                    value: format!("{value:?}"),
                    rule: format!("must be {low} and at most {MAX_SIM_SECONDS} s"),
                });
            }
        }
        if !(MIN_SIM_RATE_HZ..=1e6).contains(&self.pwm_rate_hz) {
            return Err(SimError::InvalidParameter {
                name: "thrusters.pwm_rate_hz".to_owned(),
                value: format!("{:?}", self.pwm_rate_hz),
                rule: format!("must be a rate in [{MIN_SIM_RATE_HZ}, 1000000] Hz"),
            });
        }
        if !self.supply_voltage_v.is_finite() {
            return Err(SimError::InvalidParameter {
                name: "thrusters.supply_voltage_v".to_owned(),
                value: format!("{:?}", self.supply_voltage_v),
                rule: "must be finite".to_owned(),
            });
        }
        T200Curve::at_voltage(self.supply_voltage_v)?;
        Ok(())
    }
}

/// Where the thrusters' commands come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ThrusterMode {
    /// Throttle frames through the board, the T200 curve and the lag (the real chain).
    #[default]
    Throttle,
    /// Forces in N per motor, applied as given (Gazebo's thruster plugin).
    DirectForce,
}

/// The thrusters' evolving state (part of a simulation snapshot).
#[derive(Clone, Debug, PartialEq)]
pub struct ThrusterState {
    /// Which input drives the motors.
    pub mode: ThrusterMode,
    /// Last throttle received per motor, as sent (the board clamps it to [-1, 1]).
    pub last_throttle: Vec<f64>,
    /// When each motor's last frame arrived (simulated ns); `None` before the first.
    pub last_frame_ns: Vec<Option<u64>>,
    /// Pulse width each ESC is driven with (us).
    pub pwm_us: Vec<f64>,
    /// Steady-state thrust of the present PWM (N), the lag's target.
    pub target_thrust_n: Vec<f64>,
    /// Lagged thrust at the present time (N).
    pub thrust_n: Vec<f64>,
    /// Forces for [`ThrusterMode::DirectForce`] (N).
    pub direct_force_n: Vec<f64>,
    /// Force each motor applied during the last step (N): the lag's mean over the step, or the
    /// direct force, times the motor's thrust fraction (0 for a dead motor).
    pub applied_thrust_n: Vec<f64>,
    /// The share of its thrust each motor gives (1: healthy, 0: dead), set by the scheduled
    /// faults or [`crate::Simulator::set_thrust_fraction`].
    pub thrust_fraction: Vec<f64>,
    /// How many of the bank's scheduled faults have happened.
    pub faults_applied: usize,
    /// Simulated time of the board's next PWM update (ns).
    pub next_pwm_update_ns: u64,
}

impl ThrusterState {
    fn new(motors: usize) -> Self {
        Self {
            mode: ThrusterMode::Throttle,
            last_throttle: vec![0.0; motors],
            last_frame_ns: vec![None; motors],
            pwm_us: vec![PWM_NEUTRAL_US; motors],
            target_thrust_n: vec![0.0; motors],
            thrust_n: vec![0.0; motors],
            direct_force_n: vec![0.0; motors],
            applied_thrust_n: vec![0.0; motors],
            thrust_fraction: vec![1.0; motors],
            faults_applied: 0,
            next_pwm_update_ns: 0,
        }
    }
}

/// The thrusters' constants: curve, poses as unit wrenches, periods.
#[derive(Clone, Debug)]
pub struct ThrusterBank {
    settings: ThrusterSettings,
    /// The scheduled faults, in time order.
    faults: Vec<(u64, ThrusterFault)>,
    curve: T200Curve,
    wrench_per_newton: Vec<Vector6<f64>>,
    pwm_period_ns: u64,
    timeout_ns: u64,
}

impl ThrusterBank {
    /// The bank for `model`'s motors with `settings` and the scheduled `faults`; fails for a
    /// supply voltage outside the T200 data or a fault that does not fit the vehicle.
    pub fn new(
        model: &VehicleModel,
        settings: &ThrusterSettings,
        faults: &[ThrusterFault],
    ) -> Result<Self, SimError> {
        settings.validate()?;
        validate_faults(faults, model.motor_poses.len())?;
        let mut faults: Vec<(u64, ThrusterFault)> = faults
            .iter()
            .map(|fault| (seconds_to_ns(fault.at_s), *fault))
            .collect();
        // Stable: two faults of one motor at one time apply in the file's order.
        faults.sort_by_key(|(at_ns, _)| *at_ns);
        let curve = T200Curve::at_voltage(settings.supply_voltage_v)?;
        Ok(Self {
            settings: *settings,
            faults,
            curve,
            wrench_per_newton: model
                .motor_poses
                .iter()
                .map(|pose| pose.wrench_per_newton())
                .collect(),
            pwm_period_ns: seconds_to_ns(1.0 / settings.pwm_rate_hz).max(1),
            timeout_ns: seconds_to_ns(settings.frame_timeout_s),
        })
    }

    /// The T200 curve at the simulated supply voltage.
    pub fn curve(&self) -> &T200Curve {
        &self.curve
    }

    /// The settings in use.
    pub fn settings(&self) -> &ThrusterSettings {
        &self.settings
    }

    /// Number of motors.
    pub fn motor_count(&self) -> usize {
        self.wrench_per_newton.len()
    }

    /// A fresh state: no frame received yet, every motor at neutral.
    pub fn initial_state(&self) -> ThrusterState {
        ThrusterState::new(self.motor_count())
    }

    /// Advances the chain over the step [now, now + dt) and returns the body wrench
    /// `[Fx, Fy, Fz, Tx, Ty, Tz]` (N, N m, body FLU, about the body origin) the motors apply
    /// during it. Also fills [`ThrusterState::applied_thrust_n`].
    pub fn advance(&self, state: &mut ThrusterState, now_ns: u64, dt_s: f64) -> Vector6<f64> {
        self.apply_due_faults(state, now_ns);
        match state.mode {
            ThrusterMode::Throttle => self.advance_board(state, now_ns, dt_s),
            ThrusterMode::DirectForce => {
                let ThrusterState {
                    direct_force_n,
                    applied_thrust_n,
                    ..
                } = state;
                applied_thrust_n.copy_from_slice(direct_force_n);
            }
        }
        let mut wrench = Vector6::zeros();
        for (motor, unit) in self.wrench_per_newton.iter().enumerate() {
            let fraction = state.thrust_fraction[motor];
            // A healthy motor's force is left exactly as it is (no multiplication by 1).
            if fraction == 0.0 {
                state.applied_thrust_n[motor] = 0.0;
            } else if fraction < 1.0 {
                state.applied_thrust_n[motor] *= fraction;
            }
            wrench += unit * state.applied_thrust_n[motor];
        }
        wrench
    }

    /// Applies the scheduled faults whose time has come (a dead motor's lag restarts from 0).
    fn apply_due_faults(&self, state: &mut ThrusterState, now_ns: u64) {
        while let Some((at_ns, fault)) = self.faults.get(state.faults_applied)
            && *at_ns <= now_ns
        {
            set_fraction(state, fault.motor, fault.thrust_fraction);
            state.faults_applied += 1;
        }
    }

    fn advance_board(&self, state: &mut ThrusterState, now_ns: u64, dt_s: f64) {
        if now_ns >= state.next_pwm_update_ns {
            for motor in 0..self.motor_count() {
                let fresh = state.last_frame_ns[motor]
                    .is_some_and(|at| now_ns.saturating_sub(at) < self.timeout_ns);
                let pwm = if fresh {
                    pwm_from_throttle(state.last_throttle[motor])
                } else {
                    PWM_NEUTRAL_US
                };
                state.pwm_us[motor] = pwm;
                state.target_thrust_n[motor] = self.curve.thrust_from_pwm(pwm);
            }
            while state.next_pwm_update_ns <= now_ns {
                state.next_pwm_update_ns += self.pwm_period_ns;
            }
        }
        let tau = self.settings.time_constant_s;
        let (decay, mean_weight) = if tau > 0.0 {
            let decay = (-dt_s / tau).exp();
            // Mean over the step of exp(-t / tau): (tau / dt)(1 - exp(-dt / tau)).
            (decay, tau / dt_s * (1.0 - decay))
        } else {
            (0.0, 0.0)
        };
        for motor in 0..self.motor_count() {
            let target = state.target_thrust_n[motor];
            let offset = state.thrust_n[motor] - target;
            state.applied_thrust_n[motor] = target + offset * mean_weight;
            state.thrust_n[motor] = if state.thrust_fraction[motor] == 0.0 {
                0.0
            } else {
                target + offset * decay
            };
        }
    }
}

/// Sets `motor`'s thrust fraction (in range, checked by the caller); a dead motor's lagged
/// thrust drops to 0, so that it starts from rest if it is revived.
pub(crate) fn set_fraction(state: &mut ThrusterState, motor: usize, fraction: f64) {
    state.thrust_fraction[motor] = fraction;
    if fraction == 0.0 {
        state.thrust_n[motor] = 0.0;
    }
}

/// Seconds to whole nanoseconds, rounded (the project's one conversion,
/// [`guppy_control::supervisor::seconds_to_ns`]); the settings are validated finite and
/// non-negative before this is called, so the fallback is never taken.
pub(crate) fn seconds_to_ns(seconds: f64) -> u64 {
    guppy_control::supervisor::seconds_to_ns(seconds).unwrap_or(u64::MAX)
}
