//! Stability margins of the control loops, per axis, on a linear model of the vehicle at rest.
//!
//! The plant of one axis, from thrust (N or N m) to body velocity, linearised at rest (the
//! quadratic damping vanishes there):
//!
//! `P(s) = e^(-s tau) / ((M s + D) (T s + 1))`
//!
//! with `M` the total mass or inertia (rigid body plus added mass), `D` the linear damping, `T`
//! the thrusters' first-order lag and `tau` the loop's dead time: the odometry's latency plus half
//! the period of each sample-and-hold in the loop (odometry, control tick, CAN rounds, the
//! board's PWM updates), the usual first-order account of a zero-order hold.
//!
//! Two loops are judged:
//! - **velocity** (an axis tracking a command): `L(s) = C_v(s) P(s)`, `C_v` the velocity PID;
//! - **hold** (an axis holding its pose): the pose PID acts on the position and the velocity PID
//!   on the velocity (setpoint zero), so from position `L(s) = (C_p(s) + s C_v(s)) P(s) / s`.
//!
//! PID: `C(s) = Kp + Ki / s + Kd s / (tf s + 1)` (the derivative filtered with `tf`). The phase
//! margin is `180 deg + arg L` where `|L| = 1` (the last such crossing), the gain margin
//! `-20 log10 |L|` where the phase first reaches -180 deg.

use guppy_control::params::PidGains;

/// The linear model of one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisPlant {
    /// Total mass (kg) or moment of inertia (kg m^2), rigid body plus added, > 0.
    pub inertia: f64,
    /// Linear damping (N s/m or N m s/rad), >= 0.
    pub damping: f64,
    /// Thruster time constant (s), >= 0.
    pub thruster_lag_s: f64,
    /// Dead time around the loop (s), >= 0.
    pub dead_time_s: f64,
}

/// The sample-and-holds and the sensor latency that make up a loop's dead time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopTiming {
    /// Odometry latency (s).
    pub odometry_latency_s: f64,
    /// Odometry rate (Hz).
    pub odometry_rate_hz: f64,
    /// Control rate (Hz).
    pub control_rate_hz: f64,
    /// CAN rounds per second (Hz).
    pub can_rate_hz: f64,
    /// The thruster board's PWM update rate (Hz).
    pub pwm_rate_hz: f64,
}

impl LoopTiming {
    /// Latency plus half of each hold period (s).
    pub fn dead_time_s(&self) -> f64 {
        let half = |hz: f64| if hz > 0.0 { 0.5 / hz } else { 0.0 };
        self.odometry_latency_s
            + half(self.odometry_rate_hz)
            + half(self.control_rate_hz)
            + half(self.can_rate_hz)
            + half(self.pwm_rate_hz)
    }
}

/// Gain and phase margins of one loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margins {
    /// Phase margin (deg); infinite if `|L|` never crosses 1.
    pub phase_margin_deg: f64,
    /// Frequency of that crossing (rad/s).
    pub crossover_rad_s: f64,
    /// Gain margin (dB); infinite if the phase never reaches -180 deg.
    pub gain_margin_db: f64,
}

/// Under this phase margin a loop is poorly damped (the usual design limit), deg.
pub const MIN_PHASE_MARGIN_DEG: f64 = 45.0;
/// Under this gain margin a loop is close to instability (the usual design limit), dB.
pub const MIN_GAIN_MARGIN_DB: f64 = 6.0;

impl Margins {
    /// Below the usual design limits ([`MIN_PHASE_MARGIN_DEG`], [`MIN_GAIN_MARGIN_DB`]).
    pub fn is_poor(&self) -> bool {
        self.phase_margin_deg < MIN_PHASE_MARGIN_DEG || self.gain_margin_db < MIN_GAIN_MARGIN_DB
    }
}

/// A complex number as (re, im), enough for evaluating transfer functions.
#[derive(Clone, Copy, Debug)]
struct C64(f64, f64);

impl C64 {
    fn mul(self, o: C64) -> C64 {
        C64(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }

    fn div(self, o: C64) -> C64 {
        let d = o.0 * o.0 + o.1 * o.1;
        C64(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }

    fn add(self, o: C64) -> C64 {
        C64(self.0 + o.0, self.1 + o.1)
    }

    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
}

fn pid(gains: &PidGains, filter_s: f64, w: f64) -> C64 {
    let jw = C64(0.0, w);
    let derivative = C64(gains.d, 0.0).mul(jw).div(C64(1.0, filter_s * w));
    C64(gains.p + derivative.0, -gains.i / w + derivative.1)
}

/// `|L(jw)|` and its continuous phase (rad) for the velocity or the hold loop.
fn open_loop(
    plant: &AxisPlant,
    velocity: &PidGains,
    pose: Option<&PidGains>,
    filter_s: f64,
    w: f64,
) -> (f64, f64) {
    let cv = pid(velocity, filter_s, w);
    let controller = match pose {
        // (C_p + jw C_v) / jw
        Some(pose) => pid(pose, filter_s, w).div(C64(0.0, w)).add(cv),
        None => cv,
    };
    let plant_gain =
        1.0 / ((plant.inertia * w).hypot(plant.damping) * (plant.thruster_lag_s * w).hypot(1.0));
    let plant_phase = -w * plant.dead_time_s
        - (plant.inertia * w).atan2(plant.damping)
        - (plant.thruster_lag_s * w).atan();
    (
        controller.abs() * plant_gain,
        controller.1.atan2(controller.0) + plant_phase,
    )
}

/// Margins of the velocity loop (`pose = None`) or of the hold loop (`Some(pose gains)`).
/// The gain margin is taken at the downward crossing of -180 deg nearest the gain crossover
/// (in log frequency): above it for a stable loop, below it (a negative margin) for an
/// unstable one. A hold loop with integral action starts near -180 deg at low frequency,
/// where its gain is far above 1: that crossing says nothing about stability.
pub fn margins(
    plant: &AxisPlant,
    velocity: &PidGains,
    pose: Option<&PidGains>,
    derivative_filter_s: f64,
) -> Margins {
    let curve = frequency_response(plant, velocity, pose, derivative_filter_s);
    let mut result = Margins {
        phase_margin_deg: f64::INFINITY,
        crossover_rad_s: f64::NAN,
        gain_margin_db: f64::INFINITY,
    };
    for pair in curve.windows(2) {
        let ((w0, g0, p0), (w1, g1, p1)) = (pair[0], pair[1]);
        if (g0 - 1.0) * (g1 - 1.0) <= 0.0 && g0 != g1 {
            let f = (1.0 - g0) / (g1 - g0);
            result.crossover_rad_s = w0 * (w1 / w0).powf(f);
            result.phase_margin_deg = 180.0 + (p0 + f * (p1 - p0)).to_degrees();
        }
    }
    let minus_pi = -std::f64::consts::PI;
    let mut nearest = f64::INFINITY;
    for pair in curve.windows(2) {
        let ((w0, g0, p0), (w1, g1, p1)) = (pair[0], pair[1]);
        if p0 > minus_pi && p1 <= minus_pi {
            let f = (minus_pi - p0) / (p1 - p0);
            let w = w0 * (w1 / w0).powf(f);
            // No gain crossover at all: the first crossing.
            let distance = match result.crossover_rad_s {
                wc if wc.is_nan() => 0.0,
                wc => (w / wc).ln().abs(),
            };
            if distance < nearest {
                nearest = distance;
                let g = (g0.ln() + f * (g1.ln() - g0.ln())).exp();
                result.gain_margin_db = -20.0 * g.log10();
            }
        }
    }
    result
}

/// `(w, |L|, arg L)` on a log grid from 1e-3 to 1e4 rad/s, the phase unwrapped.
fn frequency_response(
    plant: &AxisPlant,
    velocity: &PidGains,
    pose: Option<&PidGains>,
    filter_s: f64,
) -> Vec<(f64, f64, f64)> {
    const POINTS: usize = 20_000;
    let (w_low, w_high) = (1e-3_f64, 1e4_f64);
    let ratio = (w_high / w_low).powf(1.0 / (POINTS - 1) as f64);
    let mut curve: Vec<(f64, f64, f64)> = Vec::with_capacity(POINTS);
    let mut w = w_low;
    for _ in 0..POINTS {
        let (gain, mut phase) = open_loop(plant, velocity, pose, filter_s, w);
        if let Some(&(_, _, last)) = curve.last() {
            let turns = ((last - phase) / std::f64::consts::TAU).round();
            phase += turns * std::f64::consts::TAU;
        } else if phase > 0.0 && pose.is_some() {
            // A pose integral starts the hold loop at -180 deg, which atan2 may call +180.
            phase -= std::f64::consts::TAU;
        }
        curve.push((w, gain, phase));
        w *= ratio;
    }
    curve
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains(p: f64, i: f64, d: f64) -> PidGains {
        PidGains { p, i, d }
    }

    /// A pure integrator-like plant with P control: L = Kp / (M s), crossover at Kp / M with
    /// 90 deg of phase margin, minus the dead time's w tau.
    #[test]
    fn proportional_control_of_a_mass_with_dead_time() {
        let plant = AxisPlant {
            inertia: 50.0,
            damping: 0.0,
            thruster_lag_s: 0.0,
            dead_time_s: 0.02,
        };
        let m = margins(&plant, &gains(500.0, 0.0, 0.0), None, 0.0);
        assert!((m.crossover_rad_s - 10.0).abs() < 1e-3, "{m:?}");
        let expected = 90.0 - (10.0f64 * 0.02).to_degrees();
        assert!((m.phase_margin_deg - expected).abs() < 0.01, "{m:?}");
        // Phase -180 deg where w tau = 90 deg: w = pi / (2 tau), |L| = Kp / (M w).
        let w180 = std::f64::consts::PI / (2.0 * 0.02);
        let gm = -20.0 * (500.0 / (50.0 * w180)).log10();
        assert!((m.gain_margin_db - gm).abs() < 0.01, "{m:?} vs {gm}");
    }

    /// Past the stability limit both margins are negative: P on a mass with dead time,
    /// crossover at Kp / M = 100 rad/s beyond where the phase reaches -180 deg (w tau = 90 deg
    /// at 78.5 rad/s).
    #[test]
    fn an_unstable_loop_has_negative_margins() {
        let plant = AxisPlant {
            inertia: 50.0,
            damping: 0.0,
            thruster_lag_s: 0.0,
            dead_time_s: 0.02,
        };
        let m = margins(&plant, &gains(5000.0, 0.0, 0.0), None, 0.0);
        let expected = 90.0 - (100.0f64 * 0.02).to_degrees();
        assert!((m.phase_margin_deg - expected).abs() < 0.01, "{m:?}");
        let w180 = std::f64::consts::PI / (2.0 * 0.02);
        let gm = -20.0 * (5000.0 / (50.0 * w180)).log10();
        assert!(
            gm < 0.0 && (m.gain_margin_db - gm).abs() < 0.01,
            "{m:?} vs {gm}"
        );
    }

    #[test]
    fn more_dead_time_means_less_margin() {
        let plant = |tau| AxisPlant {
            inertia: 54.0,
            damping: 20.0,
            thruster_lag_s: 0.1,
            dead_time_s: tau,
        };
        let g = gains(300.0, 150.0, 0.0);
        let short = margins(&plant(0.01), &g, None, 0.02);
        let long = margins(&plant(0.08), &g, None, 0.02);
        assert!(long.phase_margin_deg < short.phase_margin_deg);
        assert!(long.gain_margin_db < short.gain_margin_db);
        assert!(!short.is_poor() || short.phase_margin_deg < 45.0);
    }

    /// The hold loop of a damped mass under PD pose control and P velocity control is a
    /// second-order loop: L = (Kp + Kv s) / (s (M s + D)), plenty of margin without delay.
    #[test]
    fn hold_loop_of_a_damped_mass() {
        let plant = AxisPlant {
            inertia: 54.0,
            damping: 10.0,
            thruster_lag_s: 0.0,
            dead_time_s: 0.0,
        };
        let m = margins(
            &plant,
            &gains(300.0, 0.0, 0.0),
            Some(&gains(300.0, 0.0, 0.0)),
            0.0,
        );
        // |L| = 1 where |300 + 300 jw| = w |54 jw + 10|: about w = 5.8 rad/s.
        let w = m.crossover_rad_s;
        let gain = (300.0f64.hypot(300.0 * w)) / (w * (54.0 * w).hypot(10.0));
        assert!((gain - 1.0).abs() < 1e-3, "{m:?}");
        let phase = (w).atan() - std::f64::consts::FRAC_PI_2 - (54.0 * w).atan2(10.0);
        assert!(
            (m.phase_margin_deg - (180.0 + phase.to_degrees())).abs() < 0.05,
            "{m:?}"
        );
        assert!(m.gain_margin_db.is_infinite(), "never reaches -180 deg");
    }

    #[test]
    fn dead_time_adds_up_the_holds() {
        let timing = LoopTiming {
            odometry_latency_s: 0.02,
            odometry_rate_hz: 50.0,
            control_rate_hz: 1000.0,
            can_rate_hz: 100.0,
            pwm_rate_hz: 50.0,
        };
        assert!((timing.dead_time_s() - (0.02 + 0.01 + 0.0005 + 0.005 + 0.01)).abs() < 1e-12);
    }
}
