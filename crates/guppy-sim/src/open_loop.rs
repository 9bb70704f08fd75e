//! Open-loop runs, for validating the model against other implementations: per-motor forces
//! from a CSV table in, the true state at each row's time out.
//!
//! Input: a header `t,f0,...,f{N-1}` (N the vehicle's motors), then one row per time: t (s,
//! strictly increasing, >= 0) and the force of each motor (N, along its thrust direction).
//! Row i's forces are held from its t to the next row's t; before the first row the forces are
//! zero; the last row's forces are never applied (nothing follows it). t is at most
//! [`MAX_OPEN_LOOP_S`]. Lines follow [`guppy_config::lines`]: blank lines and lines starting
//! with `#` are skipped, lines are capped at 1 MiB, and fields may be separated by commas
//! and/or whitespace.
//!
//! The run starts at rest at the world origin, upright, with no current, no sensor noise and no
//! thruster dynamics: each force acts at its motor's pose at once. Between two rows the RK4
//! integrator takes equal steps no longer than the vehicle's physics step, so the rows' times
//! need not be multiples of it.
//!
//! Output: a header `t,x,y,z,qx,qy,qz,qw,u,v,w,p,q,r` ([`OUTPUT_HEADER`]) and one row per input
//! row: the row's t, the body origin's world position (ENU, m), the attitude world <- body as a
//! quaternion in ROS order x, y, z, w, and the body twist (FLU, m/s and rad/s).

use std::io::{self, BufRead, Write};

use nalgebra::{Vector3, Vector6};

use guppy_config::lines::{LineError, Lines, parse_numbers, quote};

use crate::SimError;
use crate::dynamics::{Dynamics, RigidBodyState};
use crate::model::VehicleModel;

/// The longest run accepted, s (the last row's t): an hour, 3.6 million steps at 1 kHz. A
/// row at t = 1e12 would otherwise run for days.
pub const MAX_OPEN_LOOP_S: f64 = 3600.0;

/// Header of the output CSV.
pub const OUTPUT_HEADER: &str = "t,x,y,z,qx,qy,qz,qw,u,v,w,p,q,r";

/// Forces per motor against time, parsed from the input CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceSchedule {
    /// Row times (s), strictly increasing, >= 0.
    pub times_s: Vec<f64>,
    /// Forces per row, one per motor in motor order (N).
    pub forces_n: Vec<Vec<f64>>,
}

/// The true state at one output time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpenLoopSample {
    /// Time (s).
    pub time_s: f64,
    /// True state at that time.
    pub state: RigidBodyState,
}

/// An open-loop run of `config`'s vehicle at its physics rate: the force CSV read from `input`
/// ([`read_force_csv`]), simulated ([`simulate_open_loop`]); the samples for
/// [`write_open_loop_csv`].
pub fn run_open_loop(
    config: &crate::SimConfig,
    input: impl BufRead,
) -> Result<Vec<OpenLoopSample>, SimError> {
    let schedule = read_force_csv(input, config.vehicle.motor_count())?;
    simulate_open_loop(
        &config.vehicle,
        &schedule,
        1.0 / f64::from(config.physics_rate_hz),
    )
}

/// Parses an input CSV for a vehicle with `motor_count` motors. Errors carry the 1-based line
/// number and the reason ([`SimError::OpenLoopInput`]).
pub fn parse_force_csv(text: &str, motor_count: usize) -> Result<ForceSchedule, SimError> {
    read_force_csv(text.as_bytes(), motor_count)
}

/// [`parse_force_csv`] from a reader (a file or stdin), line by line: invalid UTF-8 and
/// overlong lines are [`SimError::OpenLoopInput`] errors with their line number.
pub fn read_force_csv(input: impl BufRead, motor_count: usize) -> Result<ForceSchedule, SimError> {
    let bad = |line: usize, reason: String| SimError::OpenLoopInput { line, reason };
    let from_line = |error: LineError| bad(error.line(), error.reason());
    let expected_header: Vec<String> = std::iter::once("t".to_owned())
        .chain((0..motor_count).map(|m| format!("f{m}")))
        .collect();
    let mut lines = Lines::new(input);
    let Some(first) = lines.next() else {
        return Err(bad(
            1,
            format!(
                "the file is empty: expected the header {}",
                expected_header.join(",")
            ),
        ));
    };
    let (header_line, header) = first.map_err(from_line)?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    if names != expected_header {
        return Err(bad(
            header_line,
            format!(
                "the header is {}: expected {} (t and one force per motor; the vehicle has \
                 {motor_count} motors)",
                quote(header.trim()),
                expected_header.join(",")
            ),
        ));
    }
    let mut schedule = ForceSchedule {
        times_s: Vec::new(),
        forces_n: Vec::new(),
    };
    for item in lines {
        let (line, text) = item.map_err(from_line)?;
        let values = parse_numbers(&text, line).map_err(from_line)?;
        if values.len() != motor_count + 1 {
            return Err(bad(
                line,
                format!(
                    "{} fields, expected {} (t and {motor_count} forces)",
                    values.len(),
                    motor_count + 1
                ),
            ));
        }
        check_time(values[0], schedule.times_s.last().copied()).map_err(|r| bad(line, r))?;
        schedule.times_s.push(values[0]);
        schedule.forces_n.push(values[1..].to_vec());
    }
    if schedule.times_s.is_empty() {
        return Err(bad(header_line, "no data rows after the header".to_owned()));
    }
    Ok(schedule)
}

/// A row's time: within [0, [`MAX_OPEN_LOOP_S`]] and after the previous row's.
fn check_time(t: f64, previous: Option<f64>) -> Result<(), String> {
    if t < 0.0 {
        return Err(format!("t = {t} is negative: the run starts at t = 0"));
    }
    if t > MAX_OPEN_LOOP_S {
        return Err(format!(
            "t = {t} s is beyond the longest open-loop run, {MAX_OPEN_LOOP_S} s"
        ));
    }
    if let Some(previous) = previous
        && t <= previous
    {
        return Err(format!(
            "t = {t} is not after the previous row's t = {previous}: times must increase"
        ));
    }
    Ok(())
}

/// Runs `schedule` on `vehicle` (see the module docs) with RK4 steps of at most `max_step_s`.
/// A non-finite state stops the run with [`SimError::NonFiniteState`].
pub fn simulate_open_loop(
    vehicle: &VehicleModel,
    schedule: &ForceSchedule,
    max_step_s: f64,
) -> Result<Vec<OpenLoopSample>, SimError> {
    if !(max_step_s.is_finite() && max_step_s > 0.0) {
        return Err(SimError::InvalidParameter {
            name: "max_step_s".to_owned(),
            value: max_step_s.to_string(),
            rule: "must be finite and > 0".to_owned(),
        });
    }
    let dynamics = Dynamics::new(vehicle)?;
    let units: Vec<Vector6<f64>> = vehicle
        .motor_poses
        .iter()
        .map(|pose| pose.wrench_per_newton())
        .collect();
    for forces in &schedule.forces_n {
        if forces.len() != units.len() {
            return Err(SimError::MotorCount {
                what: "open-loop forces",
                expected: units.len(),
                found: forces.len(),
            });
        }
    }
    let no_current = Vector3::zeros();
    let mut state = RigidBodyState::default();
    let mut samples = Vec::with_capacity(schedule.times_s.len());
    let mut time = 0.0;
    let mut wrench = Vector6::zeros();
    for (row, &t) in schedule.times_s.iter().enumerate() {
        integrate(
            &dynamics,
            &mut state,
            &wrench,
            &no_current,
            time,
            t,
            max_step_s,
        )?;
        time = t;
        samples.push(OpenLoopSample { time_s: t, state });
        wrench = units
            .iter()
            .zip(&schedule.forces_n[row])
            .fold(Vector6::zeros(), |sum, (unit, force)| sum + unit * *force);
    }
    Ok(samples)
}

fn integrate(
    dynamics: &Dynamics,
    state: &mut RigidBodyState,
    wrench: &Vector6<f64>,
    current: &Vector3<f64>,
    from_s: f64,
    to_s: f64,
    max_step_s: f64,
) -> Result<(), SimError> {
    let span = to_s - from_s;
    if span <= 0.0 {
        return Ok(());
    }
    // A hair of slack so that a span of exactly k steps is not split into k + 1.
    let steps = ((span / max_step_s) * (1.0 - 1e-12)).ceil().max(1.0) as u64;
    let h = span / steps as f64;
    for step in 0..steps {
        dynamics
            .rk4_step(state, wrench, current, h)
            .map_err(|error| match error {
                SimError::NonFiniteState { what, .. } => SimError::NonFiniteState {
                    time_s: from_s + step as f64 * h,
                    what,
                },
                other => other,
            })?;
    }
    Ok(())
}

/// Writes the output CSV: [`OUTPUT_HEADER`] and one row per sample, every number in the
/// shortest form that reads back to the same f64.
pub fn write_open_loop_csv(samples: &[OpenLoopSample], out: &mut impl Write) -> io::Result<()> {
    writeln!(out, "{OUTPUT_HEADER}")?;
    for sample in samples {
        let s = &sample.state;
        let q = s.orientation_xyzw();
        let values = [
            sample.time_s,
            s.position_world_m.x,
            s.position_world_m.y,
            s.position_world_m.z,
            q[0],
            q[1],
            q[2],
            q[3],
            s.twist_body[0],
            s.twist_body[1],
            s.twist_body[2],
            s.twist_body[3],
            s.twist_body[4],
            s.twist_body[5],
        ];
        for (index, value) in values.iter().enumerate() {
            if index > 0 {
                out.write_all(b",")?;
            }
            write!(out, "{}", ShortestNumber(*value))?;
        }
        out.write_all(b"\n")?;
    }
    Ok(())
}

/// An f64 printed in the shortest form that reads back exactly: plain decimals for ordinary
/// magnitudes, scientific notation for very small or large ones.
pub struct ShortestNumber(pub f64);

impl std::fmt::Display for ShortestNumber {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let value = self.0;
        let magnitude = value.abs();
        if value == 0.0 {
            f.write_str("0")
        } else if (1e-4..1e15).contains(&magnitude) {
            write!(f, "{value}")
        } else {
            write!(f, "{value:e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn numbers_print_short_and_read_back_exactly() {
        assert_eq!(ShortestNumber(0.0).to_string(), "0");
        assert_eq!(ShortestNumber(-0.0).to_string(), "0");
        assert_eq!(ShortestNumber(0.25).to_string(), "0.25");
        assert_eq!(ShortestNumber(1e-20).to_string(), "1e-20");
        let mut rng = SplitMix64::new(9);
        for _ in 0..10_000 {
            let exponent = (rng.next_symmetric() * 30.0).round() as i32;
            let value = rng.next_symmetric() * 10f64.powi(exponent);
            let text = ShortestNumber(value).to_string();
            let back: f64 = text.parse().expect("parses");
            assert_eq!(back.to_bits(), value.to_bits(), "{value} printed as {text}");
        }
    }
}
