//! Command shaping: the velocity reference the controller follows moves towards the commanded
//! velocity no faster than the vehicle can: its rate of change (an acceleration, m/s^2 or
//! rad/s^2) and that rate's own rate of change (a jerk) are bounded per axis. A step in
//! `/cmd_vel` becomes an S-curve that ends exactly on the command, without overshoot, so the
//! velocity PID sees an error it can follow instead of a step it winds up on.
//!
//! The reference accelerates at the jerk limit, cruises at the acceleration limit, and starts
//! braking when the remaining velocity change is what braking at the jerk limit takes
//! (`a^2 / 2j`), landing on the command with zero acceleration.

use crate::capability::{Direction, pure_axis_extreme};
use crate::params::ChassisControllerParams;

/// Fraction of the largest pure wrench along an axis that a derived acceleration limit asks
/// for at the total mass: the rest stays for the drag, the restoring moments and the loop's
/// corrections, so the shaped reference does not drive the thrusters into saturation.
pub const DERIVED_WRENCH_FRACTION: f64 = 0.25;
/// A derived jerk limit reaches the acceleration limit in this time (s): about twice the
/// slowest thruster lag the robustness set draws (0.2 s would be the lag alone).
pub const DERIVED_RAMP_S: f64 = 0.2;

/// Each axis's limits as the parameters give or imply them: `velocity_acceleration_limit`
/// where > 0, else [`DERIVED_WRENCH_FRACTION`] of the smaller of the largest positive and
/// negative pure wrench along the axis (N, N m, [`pure_axis_extreme`]) over
/// `total_mass_inertia` where that is > 0, else none; `velocity_jerk_limit` where > 0, else
/// the acceleration limit over [`DERIVED_RAMP_S`]. Solves a small linear program per axis
/// (allocates): call it when the parameters change, not every tick.
pub fn axis_limits(params: &ChassisControllerParams) -> [ShapingLimits; 6] {
    std::array::from_fn(|axis| {
        let given = params.velocity_acceleration_limit[axis];
        let total = params.total_mass_inertia[axis];
        let acceleration = if given > 0.0 {
            given
        } else if total > 0.0 {
            DERIVED_WRENCH_FRACTION * largest_wrench(params, axis) / total
        } else {
            f64::INFINITY
        };
        let acceleration = if acceleration > 0.0 {
            acceleration
        } else {
            // No wrench along the axis at all: nothing to shape for.
            f64::INFINITY
        };
        let jerk = match params.velocity_jerk_limit[axis] {
            j if j > 0.0 => j,
            _ => acceleration / DERIVED_RAMP_S,
        };
        ShapingLimits { acceleration, jerk }
    })
}

/// Per axis the whole of the largest pure wrench over `total_mass_inertia` (m/s^2, rad/s^2):
/// the most the thrusters can accelerate the vehicle along the axis, nothing left for drag,
/// 1 / [`DERIVED_WRENCH_FRACTION`] times the derived default; 0 where no total mass is given
/// or no pure wrench exists. Allocates (a small linear program per axis).
pub fn derived_maximum(params: &ChassisControllerParams) -> [f64; 6] {
    std::array::from_fn(|axis| {
        let total = params.total_mass_inertia[axis];
        if total > 0.0 {
            largest_wrench(params, axis) / total
        } else {
            0.0
        }
    })
}

/// The smaller magnitude of the largest positive and negative pure wrench along `axis` (N or
/// N m; 0 when the motors cannot produce one).
fn largest_wrench(params: &ChassisControllerParams, axis: usize) -> f64 {
    let a = &params.motor_coefficients;
    let (lower, upper) = (
        params.motor_lower_bounds.as_slice(),
        params.motor_upper_bounds.as_slice(),
    );
    let extreme = |direction| pure_axis_extreme(a, lower, upper, axis, direction).unwrap_or(0.0);
    extreme(Direction::Positive)
        .abs()
        .min(extreme(Direction::Negative).abs())
}

/// Limits of one axis; a limit of infinity (or 0 meaning "none") turns that bound off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapingLimits {
    /// Largest rate of change of the reference (m/s^2 or rad/s^2), > 0.
    pub acceleration: f64,
    /// Largest rate of change of that rate (m/s^3 or rad/s^3), > 0.
    pub jerk: f64,
}

impl ShapingLimits {
    /// No shaping: the reference is the command.
    pub const NONE: ShapingLimits = ShapingLimits {
        acceleration: f64::INFINITY,
        jerk: f64::INFINITY,
    };

    /// Whether this passes the command through unchanged.
    pub fn is_none(&self) -> bool {
        self.acceleration.is_infinite() && self.jerk.is_infinite()
    }
}

/// The shaped reference of one axis.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Shaper {
    reference: f64,
    rate: f64,
}

impl Shaper {
    /// The reference now (m/s or rad/s).
    pub fn reference(&self) -> f64 {
        self.reference
    }

    /// Its rate of change now (m/s^2 or rad/s^2).
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// Starts over at `value`, at rest.
    pub fn reset_to(&mut self, value: f64) {
        *self = Self {
            reference: value,
            rate: 0.0,
        };
    }

    /// Moves the reference towards `command` over `dt_s` (> 0) within `limits`.
    pub fn update(&mut self, limits: &ShapingLimits, command: f64, dt_s: f64) -> f64 {
        if limits.is_none() || dt_s.is_nan() || dt_s <= 0.0 {
            self.reset_to(command);
            return command;
        }
        let error = command - self.reference;
        let toward = error.signum();
        let remaining = error.abs();
        // Rate towards the command (negative while still moving away from it).
        let mut v = self.rate * toward;
        let step = limits.jerk * dt_s;
        // Brake when stopping from here at the jerk limit takes what is left.
        let braking = v > 0.0 && v * v / (2.0 * limits.jerk) >= remaining - v * dt_s;
        let target = if braking { 0.0 } else { limits.acceleration };
        v += (target - v).clamp(-step, step);
        // Never past the command within one step.
        v = v.min(remaining / dt_s);
        self.rate = v * toward;
        let next = self.reference + self.rate * dt_s;
        // Landing (or a crossing): end exactly on the command, at rest.
        if (command - next) * error <= 0.0 {
            self.reset_to(command);
        } else {
            self.reference = next;
        }
        self.reference
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    fn run(limits: ShapingLimits, command: f64, seconds: f64) -> Vec<(f64, f64)> {
        let mut shaper = Shaper::default();
        (0..(seconds / DT) as usize)
            .map(|_| {
                let r = shaper.update(&limits, command, DT);
                (r, shaper.rate())
            })
            .collect()
    }

    #[test]
    fn a_step_becomes_an_s_curve_within_the_limits_and_ends_on_the_command() {
        let limits = ShapingLimits {
            acceleration: 0.5,
            jerk: 2.0,
        };
        let path = run(limits, 0.3, 3.0);
        let mut previous_rate = 0.0;
        for &(r, rate) in &path {
            assert!(r <= 0.3 + 1e-12, "no overshoot: {r}");
            assert!((-1e-12..=0.5 + 1e-12).contains(&rate), "rate {rate}");
            // The landing sets the rate to zero from what braking left: under 10 % of the
            // acceleration limit (1.75 N on a 35 kg vehicle at 0.5 m/s^2).
            let limit = if rate == 0.0 { 0.05 } else { 2.0 * DT + 1e-12 };
            assert!(
                (rate - previous_rate).abs() <= limit,
                "jerk {previous_rate} -> {rate}"
            );
            previous_rate = rate;
        }
        let arrived = path.iter().position(|&(r, _)| r == 0.3).expect("arrives");
        // Hand-derived: ramp up 0.25 s to 0.5 m/s^2 (0.0625 m/s), cruise, ramp down 0.25 s
        // (0.0625 m/s): 0.3 = 0.125 + 0.5 x cruise gives cruise 0.35 s, 0.85 s in all.
        let t = (arrived + 1) as f64 * DT;
        assert!((t - 0.85).abs() < 0.02, "arrived at {t} s");
        assert!(
            path[arrived..]
                .iter()
                .all(|&(r, rate)| r == 0.3 && rate == 0.0)
        );
    }

    #[test]
    fn acceleration_limit_alone_is_a_ramp() {
        let limits = ShapingLimits {
            acceleration: 1.0,
            jerk: f64::INFINITY,
        };
        let path = run(limits, -0.2, 1.0);
        assert!(
            (path[99].0 + 0.1).abs() < 1e-9,
            "-0.1 m/s after 0.1 s: {}",
            path[99].0
        );
        assert_eq!(path[250].0, -0.2);
    }

    /// Two motors pushing along +x, each -10 to 20 N: 40 N forward, 20 N back. The derived
    /// limit takes the smaller, 25 % of 20 N over 40 kg = 0.125 m/s^2, reached in 0.2 s
    /// (0.625 m/s^3); no pure wrench on the other axes, so none there.
    #[test]
    fn derived_limits_by_hand() {
        use nalgebra::{DVector, Matrix6xX};
        let mut a = Matrix6xX::zeros(2);
        a[(0, 0)] = 1.0;
        a[(0, 1)] = 1.0;
        let mut p = ChassisControllerParams::new(
            a,
            DVector::from_element(2, -10.0),
            DVector::from_element(2, 20.0),
        );
        p.total_mass_inertia = nalgebra::Vector6::repeat(40.0);
        let limits = axis_limits(&p);
        assert!(
            (limits[0].acceleration - 0.125).abs() < 1e-12,
            "{:?}",
            limits[0]
        );
        assert!((limits[0].jerk - 0.625).abs() < 1e-12, "{:?}", limits[0]);
        assert!(limits[1..].iter().all(ShapingLimits::is_none), "{limits:?}");
        p.velocity_acceleration_limit[0] = 0.3;
        p.velocity_jerk_limit[0] = 3.0;
        let given = axis_limits(&p)[0];
        assert_eq!((given.acceleration, given.jerk), (0.3, 3.0));
    }

    #[test]
    fn no_limits_pass_the_command_through() {
        let mut shaper = Shaper::default();
        assert_eq!(shaper.update(&ShapingLimits::NONE, 0.7, DT), 0.7);
        assert_eq!(shaper.rate(), 0.0);
    }

    #[test]
    fn a_reversal_brakes_then_turns_without_overshooting_the_new_command() {
        let limits = ShapingLimits {
            acceleration: 0.5,
            jerk: 5.0,
        };
        let mut shaper = Shaper::default();
        for _ in 0..300 {
            shaper.update(&limits, 0.3, DT);
        }
        let mut lowest = f64::INFINITY;
        for _ in 0..3000 {
            lowest = lowest.min(shaper.update(&limits, -0.2, DT));
        }
        assert!(lowest >= -0.2 - 1e-12, "{lowest}");
        assert_eq!(shaper.reference(), -0.2);
    }
}
