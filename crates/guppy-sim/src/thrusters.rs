//! The simulated thruster chain, as on the real vehicle:
//! CAN throttle frame -> the board's sample-and-hold (PWM = 1500 + 400 x throttle, clamped to
//! 1100..1900 us, updated at 50 Hz, a motor zeroed after 500 ms without a frame) -> T200
//! bollard thrust at the supply voltage ([`guppy_control::thruster::T200Curve`]) -> first-order
//! lag (the propeller spinning up) -> force at the motor's pose.
//!
//! With [`PwmOutput::Pca9685`] the ESCs are driven by a PCA9685 instead of the board's own PWM:
//! each pulse is the one the chip puts out for the commanded pulse (its prescale and 12-bit
//! count rounding, guppy-pwm's [`guppy_pwm::regs`]: about 4.88 us per count at 50 Hz from
//! 25 MHz), updated once per period of the frequency the chip actually runs at. The ESC's dead
//! band is not added on top: Blue Robotics' measured T200 table already gives zero thrust from
//! 1472 to 1528 us at 16 V (1476 to 1528 us at 20 V), wider than the Basic ESC's nominal +-25 us,
//! so a quantised pulse that lands inside it gives no thrust through the curve alone.
//!
//! Or, in [`ThrusterMode::DirectForce`], a force in N per motor applied at once, as Gazebo's
//! thruster plugin takes it from the `/sim/motor_forces/m_i` topics (held until replaced, no
//! timeout, no lag, no limits).
//!
//! The lag is integrated exactly for a thrust target held over a physics step, and the force
//! applied during the step is the lag's exact mean over it, so the impulse delivered does not
//! depend on the step size.

use guppy_control::thruster::{PWM_NEUTRAL_US, T200Curve, pwm_from_throttle};
use guppy_pwm::regs;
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
    /// What generates the ESCs' pulses. Default [`PwmOutput::Board`] (exact pulses).
    pub pwm_output: PwmOutput,
    /// The PWM frequency asked of the PCA9685 (Hz), > 0 and at most 400 Hz, within the
    /// prescale's reach (3 to 255) from the oscillator (the checks of guppy-pwm's
    /// `pwm_frequency_hz`; its period then always holds the 1900 us pulse). Used only with
    /// [`PwmOutput::Pca9685`]; default 50 Hz.
    pub pca9685_frequency_hz: f64,
    /// The PCA9685's oscillator (Hz), in (0, 50 MHz]. Used only with [`PwmOutput::Pca9685`];
    /// default 25 MHz (the internal one, nominal).
    pub pca9685_oscillator_hz: f64,
}

/// What puts out the pulse each ESC sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PwmOutput {
    /// Guppy's thruster board: the pulse 1500 + 400 x throttle us exactly, updated at
    /// [`ThrusterSettings::pwm_rate_hz`].
    #[default]
    Board,
    /// A PCA9685: the pulse rounded to the chip's 12-bit counts, updated at the frequency its
    /// prescale gives (`thrusters.pca9685_frequency_hz` and `pca9685_oscillator_hz`).
    Pca9685,
}

impl PwmOutput {
    /// Every output, in the order the file's rule names them.
    pub const ALL: [Self; 2] = [Self::Board, Self::Pca9685];

    /// The output of a vehicle file's `thrusters.pwm_output` value.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|output| output.name() == name)
    }

    /// The value `thrusters.pwm_output` spells it with.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Board => "board",
            Self::Pca9685 => "pca9685",
        }
    }
}

/// A PCA9685's timing, from the settings: what turns a pulse into the one the chip puts out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pca9685Timing {
    /// The chip's oscillator (Hz).
    pub oscillator_hz: f64,
    /// The PRE_SCALE value for the frequency asked.
    pub prescale: u8,
    /// The frequency it gives (Hz): the rate of the pulse updates.
    pub frequency_hz: f64,
}

impl Pca9685Timing {
    /// The timing for `frequency_hz` from `oscillator_hz` by guppy-pwm's register math; the
    /// error names the parameter, the value and the rule.
    pub fn new(oscillator_hz: f64, frequency_hz: f64) -> Result<Self, SimError> {
        if !(frequency_hz > 0.0 && frequency_hz <= guppy_pwm::params::MAX_FREQUENCY_HZ) {
            return Err(SimError::InvalidParameter {
                name: "thrusters.pca9685_frequency_hz".to_owned(),
                value: format!("{frequency_hz:?}"),
                rule: format!(
                    "must be > 0 and at most {} Hz (what ESCs take)",
                    guppy_pwm::params::MAX_FREQUENCY_HZ
                ),
            });
        }
        regs::check_oscillator(oscillator_hz).map_err(|_| SimError::InvalidParameter {
            name: "thrusters.pca9685_oscillator_hz".to_owned(),
            value: format!("{oscillator_hz:?}"),
            rule: format!("must be > 0 and at most {} Hz", regs::OSC_MAX_HZ),
        })?;
        let prescale = regs::prescale(oscillator_hz, frequency_hz).map_err(|e| {
            SimError::InvalidParameter {
                name: "thrusters.pca9685_frequency_hz".to_owned(),
                value: format!("{frequency_hz:?}"),
                rule: format!("must be within the prescale's reach: {e}"),
            }
        })?;
        // No check of the period against the longest pulse (1900 us) is needed: a prescale of
        // at least 3 rounds from at least 3.5, so the chip runs at most 4.5 / 4 of the 400 Hz
        // asked, a period of at least 2222 us.
        Ok(Self {
            oscillator_hz,
            prescale,
            frequency_hz: regs::frequency_hz(oscillator_hz, prescale),
        })
    }

    /// The OFF count the chip is given for `pulse_us` (guppy-pwm's [`regs::off_count`]).
    #[must_use]
    pub fn count(&self, pulse_us: f64) -> u16 {
        regs::off_count(pulse_us, self.oscillator_hz, self.prescale)
    }

    /// The pulse (us) the chip puts out for `pulse_us`: its count times the count's length.
    #[must_use]
    pub fn quantise(&self, pulse_us: f64) -> f64 {
        regs::pulse_us(self.count(pulse_us), self.oscillator_hz, self.prescale)
    }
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
            pwm_output: PwmOutput::Board,
            pca9685_frequency_hz: guppy_pwm::motor::DEFAULT_FREQUENCY_HZ,
            pca9685_oscillator_hz: regs::INTERNAL_OSC_HZ,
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
        self.pca9685()?;
        Ok(())
    }

    /// The PCA9685's timing from `pca9685_frequency_hz` and `pca9685_oscillator_hz` (checked
    /// whichever output is chosen, so a bad figure is reported before it is switched on).
    pub fn pca9685(&self) -> Result<Pca9685Timing, SimError> {
        Pca9685Timing::new(self.pca9685_oscillator_hz, self.pca9685_frequency_hz)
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
    /// The PCA9685 that quantises the pulses, if it drives the ESCs.
    pca9685: Option<Pca9685Timing>,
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
        let (pca9685, pwm_rate_hz) = match settings.pwm_output {
            PwmOutput::Board => (None, settings.pwm_rate_hz),
            PwmOutput::Pca9685 => {
                let timing = settings.pca9685()?;
                (Some(timing), timing.frequency_hz)
            }
        };
        Ok(Self {
            settings: *settings,
            faults,
            curve,
            wrench_per_newton: model
                .motor_poses
                .iter()
                .map(|pose| pose.wrench_per_newton())
                .collect(),
            pca9685,
            pwm_period_ns: seconds_to_ns(1.0 / pwm_rate_hz).max(1),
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

    /// The PCA9685's timing when one drives the ESCs ([`PwmOutput::Pca9685`]).
    pub fn pca9685(&self) -> Option<&Pca9685Timing> {
        self.pca9685.as_ref()
    }

    /// The pulse (us) the ESCs see for `throttle` as the last one received: the board's
    /// 1500 + 400 x throttle (clamped to 1100..1900 us), rounded to the PCA9685's counts when
    /// one drives them.
    pub fn pulse_us(&self, throttle: f64) -> f64 {
        let pulse = pwm_from_throttle(throttle);
        match &self.pca9685 {
            None => pulse,
            Some(chip) => chip.quantise(pulse),
        }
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
                // A neutral from the timeout is quantised too: the chip puts out its count.
                let pwm = self.pulse_us(if fresh {
                    state.last_throttle[motor]
                } else {
                    0.0
                });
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::SimVehicle;

    fn bank(settings: &ThrusterSettings) -> ThrusterBank {
        let config = crate::load_builtin(SimVehicle::Guppy).unwrap().config;
        ThrusterBank::new(&config.vehicle, settings, &[]).unwrap()
    }

    fn pca9685() -> ThrusterSettings {
        ThrusterSettings {
            pwm_output: PwmOutput::Pca9685,
            ..ThrusterSettings::default()
        }
    }

    /// Every motor given `throttle` at time 0, then one board update: (pulse us, target N).
    fn update(bank: &ThrusterBank, throttle: f64) -> (f64, f64) {
        let mut state = bank.initial_state();
        state.last_throttle.fill(throttle);
        state.last_frame_ns.fill(Some(0));
        bank.advance(&mut state, 0, 0.001);
        (state.pwm_us[0], state.target_thrust_n[0])
    }

    /// Throttles at the bounds, beyond them, inside the measured dead band (1472 or 1476 to
    /// 1528 us), at the Basic ESC's nominal +-25 us, and just outside the dead band.
    const THROTTLES: [f64; 17] = [
        -1.5, -1.0, -0.5, -0.08, -0.0705, -0.0625, -0.01, 0.0, 0.01, 0.0625, 0.069, 0.0705, 0.08,
        0.5, 0.999, 1.0, 1.5,
    ];

    #[test]
    fn the_pca9685_pulse_is_guppy_pwms_count_times_the_count_period() {
        let bank = bank(&pca9685());
        let chip = *bank.pca9685().unwrap();
        assert_eq!(chip.prescale, 121);
        let count_us = regs::pulse_us(1, 25e6, 121);
        assert!((count_us - 4.88).abs() < 1e-12, "{count_us}");
        for throttle in THROTTLES.into_iter().chain([f64::NAN]) {
            let commanded = pwm_from_throttle(throttle);
            let count = regs::off_count(commanded, 25e6, 121);
            let (pulse, _) = update(&bank, throttle);
            assert!(
                (pulse - f64::from(count) * count_us).abs() < 1e-9,
                "{throttle}: {pulse} us, count {count}"
            );
            // Never more than half a count from the commanded pulse.
            assert!((pulse - commanded).abs() <= count_us / 2.0, "{throttle}");
        }
        // The datasheet's figures: 1100, 1500, 1900 us are 225, 307, 389 counts.
        assert_eq!(update(&bank, -1.0).0, regs::pulse_us(225, 25e6, 121));
        assert_eq!(update(&bank, 0.0).0, regs::pulse_us(307, 25e6, 121));
        assert_eq!(update(&bank, 1.0).0, regs::pulse_us(389, 25e6, 121));
    }

    #[test]
    fn no_thrust_inside_the_dead_band_and_none_added_outside() {
        let quantised = bank(&pca9685());
        let board = bank(&ThrusterSettings::default());
        let (low, high) = quantised.curve().dead_band_us();
        assert_eq!((low, high), (1472.0, 1528.0));
        for throttle in THROTTLES {
            let (pulse, thrust) = update(&quantised, throttle);
            if (low..=high).contains(&pulse) {
                assert_eq!(thrust, 0.0, "{throttle}: {pulse} us");
            } else {
                assert_ne!(thrust, 0.0, "{throttle}: {pulse} us");
                assert_eq!(thrust, quantised.curve().thrust_from_pwm(pulse));
            }
        }
        // Just outside the measured band the board's exact pulse gives a little thrust, and the
        // chip's count falls back inside it: 1528.2 us is 313.2 counts, 313 is 1527.44 us;
        // 1471.8 us is 301.6 counts, 302 is 1473.76 us.
        for throttle in [0.0705, -0.0705] {
            assert_ne!(update(&board, throttle).1, 0.0, "{throttle}");
            assert_eq!(update(&quantised, throttle).1, 0.0, "{throttle}");
        }
        // The ESC's nominal +-25 us lies inside the measured band, so it is not applied again:
        // 1525 us (count 313) and 1475 us (count 302) give no thrust either way.
        for throttle in [0.0625, -0.0625] {
            assert_eq!(update(&board, throttle).1, 0.0);
            assert_eq!(update(&quantised, throttle).1, 0.0);
        }
    }

    #[test]
    fn the_default_board_output_is_the_exact_pulse_bit_for_bit() {
        let bank = bank(&ThrusterSettings::default());
        assert!(bank.pca9685().is_none());
        let sweep = (-1200..=1200).map(|i| f64::from(i) / 1000.0);
        for throttle in sweep.chain([f64::NAN, f64::INFINITY, f64::NEG_INFINITY]) {
            let (pulse, thrust) = update(&bank, throttle);
            let pwm = pwm_from_throttle(throttle);
            assert_eq!(pulse.to_bits(), pwm.to_bits(), "{throttle}");
            assert_eq!(
                thrust.to_bits(),
                bank.curve().thrust_from_pwm(pwm).to_bits(),
                "{throttle}"
            );
        }
    }

    #[test]
    fn the_update_rate_follows_the_chips_frequency() {
        let next_update = |settings: &ThrusterSettings| {
            let bank = bank(settings);
            let mut state = bank.initial_state();
            bank.advance(&mut state, 0, 0.001);
            state.next_pwm_update_ns
        };
        // The board: 50 Hz exactly. The chip at prescale 121: 122 x 4096 / 25 MHz = 19.98848 ms
        // (50.03 Hz), whatever pwm_rate_hz says; at 400 Hz, prescale 14: 2.4576 ms.
        assert_eq!(next_update(&ThrusterSettings::default()), 20_000_000);
        let slow_board = ThrusterSettings {
            pwm_rate_hz: 10.0,
            ..pca9685()
        };
        assert_eq!(next_update(&slow_board), 19_988_480);
        let fast = ThrusterSettings {
            pca9685_frequency_hz: 400.0,
            ..pca9685()
        };
        assert_eq!(next_update(&fast), 2_457_600);
    }

    #[test]
    fn bad_pca9685_settings_name_the_parameter_value_and_rule() {
        let refused = |frequency_hz: f64, oscillator_hz: f64| {
            let settings = ThrusterSettings {
                pca9685_frequency_hz: frequency_hz,
                pca9685_oscillator_hz: oscillator_hz,
                ..ThrusterSettings::default()
            };
            // Refused with either output: the figures are checked before they are used.
            let on = ThrusterSettings {
                pwm_output: PwmOutput::Pca9685,
                ..settings
            };
            assert_eq!(
                on.validate().unwrap_err().to_string(),
                settings.validate().unwrap_err().to_string()
            );
            settings.validate().unwrap_err().to_string()
        };
        for hz in [0.0, -50.0, 401.0, f64::NAN, f64::INFINITY] {
            let message = refused(hz, 25e6);
            assert!(
                message.starts_with(&format!("thrusters.pca9685_frequency_hz = {hz:?}: "))
                    && message.contains("at most 400 Hz"),
                "{message}"
            );
        }
        // 20 Hz from 25 MHz is prescale 304; 100 Hz from 1 MHz is prescale 1.
        for (hz, osc) in [(20.0, 25e6), (100.0, 1e6)] {
            let message = refused(hz, osc);
            assert!(
                message.starts_with(&format!("thrusters.pca9685_frequency_hz = {hz:?}: "))
                    && message.contains("prescale"),
                "{message}"
            );
        }
        for osc in [0.0, -1.0, 60e6, f64::NAN] {
            let message = refused(50.0, osc);
            assert!(
                message.starts_with(&format!("thrusters.pca9685_oscillator_hz = {osc:?}: "))
                    && message.contains("at most 50000000 Hz"),
                "{message}"
            );
        }
        // An external 27 MHz clock at 50 Hz: prescale 131.
        let external = ThrusterSettings {
            pca9685_oscillator_hz: 27e6,
            ..pca9685()
        };
        assert_eq!(external.pca9685().unwrap().prescale, 131);
    }
}
