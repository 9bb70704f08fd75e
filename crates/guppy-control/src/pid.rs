//! A PID controller for one axis, written for a control loop with a measured dt.
//!
//! `u = Kp e + I - Kd dm/dt` where `e = setpoint - measurement`:
//! - the derivative acts on the measurement, not on the error, so a step in the setpoint gives
//!   no derivative kick, and it passes a first-order low-pass filter (time constant
//!   `derivative_filter_s`) because velocity measurements are noisy;
//! - the integral `I` accumulates `Ki e dt` (so retuning Ki does not make the output jump), is
//!   clamped to `+-integral_limit`, and does not move in a direction the caller says is
//!   saturated (conditional integration, the anti-windup the allocator drives);
//! - `reset` forgets the integral and the derivative history.

pub use crate::params::PidGains;

/// Settings of one PID besides its gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidLimits {
    /// Largest magnitude of the integral term (output units).
    pub integral_limit: f64,
    /// Time constant of the derivative's low-pass filter (s); 0 means unfiltered.
    pub derivative_filter_s: f64,
}

/// Which way the actuators are saturated for this axis, from the last allocation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Saturation {
    /// The last output was delivered (or nothing saturated).
    #[default]
    None,
    /// More positive output could not be delivered.
    Positive,
    /// More negative output could not be delivered.
    Negative,
    /// The integral holds still either way (the shaped reference is still moving: what the
    /// error is then, the acceleration feed-forward and P answer, not the integral).
    Both,
}

/// The terms of one PID update, for diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PidTerms {
    /// Proportional term.
    pub p: f64,
    /// Integral term (after clamping).
    pub i: f64,
    /// Derivative term (on the filtered measurement rate).
    pub d: f64,
}

impl PidTerms {
    /// The PID's output: the sum of its terms.
    pub fn output(&self) -> f64 {
        self.p + self.i + self.d
    }
}

/// State of one PID.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Pid {
    integral: f64,
    previous_measurement: Option<f64>,
    filtered_rate: f64,
}

impl Pid {
    /// Forgets the integral and the derivative history.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The integral term now.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Starts the integral at `value` (clamped to `+-limit`), e.g. handed over from another
    /// loop that has learned the same disturbance.
    pub fn set_integral(&mut self, value: f64, limit: f64) {
        self.integral = value.clamp(-limit, limit);
    }

    /// One update with the measured time step `dt_s` (> 0); the derivative is that of the
    /// measurement by finite difference. `saturation` says which way the actuators could not
    /// follow last tick; the integral does not grow that way.
    pub fn update(
        &mut self,
        gains: &PidGains,
        limits: &PidLimits,
        setpoint: f64,
        measurement: f64,
        dt_s: f64,
        saturation: Saturation,
    ) -> PidTerms {
        let rate = match self.previous_measurement {
            Some(previous) => (measurement - previous) / dt_s,
            None => 0.0,
        };
        self.previous_measurement = Some(measurement);
        self.update_with_rate(
            gains,
            limits,
            setpoint - measurement,
            rate,
            dt_s,
            saturation,
        )
    }

    /// One update from the error and the measured quantity's rate of change, for loops where
    /// the rate is measured directly (a pose loop gets it from the velocity estimate).
    pub fn update_with_rate(
        &mut self,
        gains: &PidGains,
        limits: &PidLimits,
        error: f64,
        measurement_rate: f64,
        dt_s: f64,
        saturation: Saturation,
    ) -> PidTerms {
        let increment = gains.i * error * dt_s;
        let blocked = match saturation {
            Saturation::None => false,
            Saturation::Positive => increment > 0.0,
            Saturation::Negative => increment < 0.0,
            Saturation::Both => true,
        };
        if !blocked {
            self.integral =
                (self.integral + increment).clamp(-limits.integral_limit, limits.integral_limit);
        }
        // Exact discretisation of the first-order filter for this dt.
        let alpha = if limits.derivative_filter_s > 0.0 {
            1.0 - (-dt_s / limits.derivative_filter_s).exp()
        } else {
            1.0
        };
        self.filtered_rate += alpha * (measurement_rate - self.filtered_rate);
        PidTerms {
            p: gains.p * error,
            i: self.integral,
            d: -gains.d * self.filtered_rate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: PidLimits = PidLimits {
        integral_limit: 10.0,
        derivative_filter_s: 0.0,
    };

    #[test]
    fn proportional_and_integral_by_hand() {
        let gains = PidGains {
            p: 2.0,
            i: 0.5,
            d: 0.0,
        };
        let mut pid = Pid::default();
        // e = 1 for 4 ticks of 0.25 s: I = 0.5 * 1 * 0.25 * 4 = 0.5.
        let mut terms = PidTerms::default();
        for _ in 0..4 {
            terms = pid.update(&gains, &LIMITS, 1.0, 0.0, 0.25, Saturation::None);
        }
        assert_eq!(terms.p, 2.0);
        assert!((terms.i - 0.5).abs() < 1e-15);
        assert!((terms.output() - 2.5).abs() < 1e-15);
    }

    #[test]
    fn derivative_acts_on_the_measurement_only() {
        let gains = PidGains {
            p: 0.0,
            i: 0.0,
            d: 3.0,
        };
        let mut pid = Pid::default();
        pid.update(&gains, &LIMITS, 0.0, 1.0, 0.1, Saturation::None);
        // A setpoint step gives no kick.
        let kick = pid.update(&gains, &LIMITS, 5.0, 1.0, 0.1, Saturation::None);
        assert_eq!(kick.d, 0.0);
        // Measurement rising at 2 /s: D = -3 * 2.
        let rising = pid.update(&gains, &LIMITS, 5.0, 1.2, 0.1, Saturation::None);
        assert!((rising.d + 6.0).abs() < 1e-12);
    }

    #[test]
    fn derivative_filter_is_first_order() {
        let gains = PidGains {
            p: 0.0,
            i: 0.0,
            d: 1.0,
        };
        let limits = PidLimits {
            integral_limit: 1.0,
            derivative_filter_s: 0.1,
        };
        let mut pid = Pid::default();
        pid.update(&gains, &limits, 0.0, 0.0, 0.01, Saturation::None);
        // A ramp at 1 /s: after one time constant the filtered rate is 1 - 1/e of it.
        let mut terms = PidTerms::default();
        for k in 1..=10 {
            terms = pid.update(
                &gains,
                &limits,
                0.0,
                0.01 * k as f64,
                0.01,
                Saturation::None,
            );
        }
        assert!(
            (-terms.d - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
            "{}",
            terms.d
        );
    }

    #[test]
    fn integral_is_clamped_and_frozen_toward_saturation() {
        let gains = PidGains {
            p: 0.0,
            i: 100.0,
            d: 0.0,
        };
        let mut pid = Pid::default();
        for _ in 0..100 {
            pid.update(&gains, &LIMITS, 1.0, 0.0, 0.01, Saturation::None);
        }
        assert_eq!(pid.integral(), 10.0);

        pid.reset();
        pid.update(&gains, &LIMITS, 1.0, 0.0, 0.01, Saturation::None);
        let before = pid.integral();
        pid.update(&gains, &LIMITS, 1.0, 0.0, 0.01, Saturation::Positive);
        assert_eq!(pid.integral(), before, "no growth into positive saturation");
        pid.update(&gains, &LIMITS, -1.0, 0.0, 0.01, Saturation::Positive);
        assert!(pid.integral() < before, "unwinding away from it is allowed");
    }
}
