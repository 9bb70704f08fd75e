//! The control loops' stability margins on a simulated vehicle's nominal model: each axis's
//! linear plant ([`guppy_design::margins::AxisPlant`]) from the vehicle file (the diagonal
//! of the rigid-body plus added mass matrix about the body origin, the linear damping), the
//! thrusters' lag and PWM rate, the odometry's latency and rate, the control and CAN rates.
//! `guppy check` prints them.

use guppy_control::params::{ChassisControllerParams, PidGains};
use guppy_design::margins::{AxisPlant, LoopTiming, Margins, margins};

use guppy_sim::SimConfig;
use std::fmt::Write as _;

/// One axis's plant and the margins of its two loops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisMargins {
    /// The linear plant the margins are computed on.
    pub plant: AxisPlant,
    /// The velocity loop (the axis tracking a command).
    pub velocity: Margins,
    /// The hold loop (the pose PID around the velocity PID, the axis holding its pose).
    pub hold: Margins,
}

/// The loop's timing on `config` with the controller at `params.dt_us` and `can_rate_hz`
/// CAN rounds per second.
pub fn loop_timing(
    params: &ChassisControllerParams,
    config: &SimConfig,
    can_rate_hz: f64,
) -> LoopTiming {
    LoopTiming {
        odometry_latency_s: config.odometry.latency_s,
        odometry_rate_hz: config.odometry.rate_hz,
        control_rate_hz: params.loop_rate_hz(),
        can_rate_hz,
        pwm_rate_hz: config.thrusters.pwm_rate_hz,
    }
}

/// Per axis `[x, y, z, roll, pitch, yaw]`, the plant of `config` linearised at rest and the
/// margins of `params`' velocity and hold loops on it.
pub fn axis_margins(
    params: &ChassisControllerParams,
    config: &SimConfig,
    can_rate_hz: f64,
) -> [AxisMargins; 6] {
    let timing = loop_timing(params, config, can_rate_hz);
    let vehicle = &config.vehicle;
    let total = vehicle.rigid_body_mass_matrix() + vehicle.added_mass;
    std::array::from_fn(|k| {
        let plant = AxisPlant {
            inertia: total[(k, k)],
            damping: vehicle.linear_damping[(k, k)],
            thruster_lag_s: config.thrusters.time_constant_s,
            dead_time_s: timing.dead_time_s(),
        };
        let (velocity_gains, pose_gains) = if k < 3 {
            (&params.pid_gains_vel_linear, &params.pid_gains_pose_linear)
        } else {
            (
                &params.pid_gains_vel_angular,
                &params.pid_gains_pose_angular,
            )
        };
        let filter = params.derivative_filter_s;
        // A holding axis's velocity integral holds still (guppy_control::controller): only
        // its P and D act inside the hold loop.
        let damping_gains = PidGains {
            i: 0.0,
            ..*velocity_gains
        };
        AxisMargins {
            plant,
            velocity: margins(&plant, velocity_gains, None, filter),
            hold: margins(&plant, &damping_gains, Some(pose_gains), filter),
        }
    })
}

const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// The loops whose margins are under the design limits, named.
pub fn poor_loops(axes: &[AxisMargins; 6]) -> Vec<String> {
    let mut poor = Vec::new();
    for (axis, m) in AXES.iter().zip(axes) {
        for (what, loop_margins) in [("velocity", &m.velocity), ("hold", &m.hold)] {
            if loop_margins.is_poor() {
                poor.push(format!(
                    "{axis} {what} loop margins {:.1} deg / {:.1} dB",
                    loop_margins.phase_margin_deg, loop_margins.gain_margin_db
                ));
            }
        }
    }
    poor
}

/// Models of the robustness set `guppy check` computes the margins on (a linear analysis per
/// model: no simulation, so a hundred cost nothing).
pub const SET_MODELS: u64 = 100;

/// The smallest phase margin of any loop on any axis (deg).
pub fn least_phase_margin(axes: &[AxisMargins; 6]) -> f64 {
    axes.iter()
        .flat_map(|a| [a.velocity.phase_margin_deg, a.hold.phase_margin_deg])
        .fold(f64::INFINITY, f64::min)
}

/// Of `models` models of the set `spread` draws around `nominal` with `seed` (as `guppy sim
/// --robust` draws them), the one whose least phase margin is smallest: its index and margins.
/// `None` for no models.
pub fn worst_set_model(
    params: &ChassisControllerParams,
    nominal: &SimConfig,
    spread: &crate::robust::Spread,
    seed: u64,
    models: u64,
    can_rate_hz: f64,
) -> Option<(u64, [AxisMargins; 6])> {
    (0..models)
        .map(|index| {
            let config = spread.draw(seed, index).apply(nominal);
            (index, axis_margins(params, &config, can_rate_hz))
        })
        .min_by(|(_, a), (_, b)| least_phase_margin(a).total_cmp(&least_phase_margin(b)))
}

/// One line per axis: the plant, then each loop's phase margin (deg) at its gain crossover
/// (rad/s) and its gain margin (dB), marked when under the design limits.
pub fn margins_table(model: &str, axes: &[AxisMargins; 6]) -> String {
    margins_table_on(&format!("the nominal model ({model})"), axes)
}

/// [`margins_table`] headed "Loop margins on `what`".
pub fn margins_table_on(what: &str, axes: &[AxisMargins; 6]) -> String {
    let first = &axes[0].plant;
    let mut text = format!(
        "Loop margins on {what}, linearised at rest: thruster lag {:.3} s, \
         dead time {:.1} ms (odometry latency plus half of each hold: odometry, control, CAN, \
         PWM); hold = the pose PID around the velocity PID's P and D:",
        first.thruster_lag_s,
        first.dead_time_s * 1e3
    );
    let show = |m: &Margins| {
        let mark = if m.is_poor() { " (poor)" } else { "" };
        format!(
            "{:6.1} deg at {:5.2} rad/s, {:5.1} dB{mark}",
            m.phase_margin_deg, m.crossover_rad_s, m.gain_margin_db
        )
    };
    for (k, (axis, m)) in AXES.iter().zip(axes).enumerate() {
        let (mass, damping) = if k < 3 {
            ("kg", "N s/m")
        } else {
            ("kg m^2", "N m s/rad")
        };
        let _ = write!(
            text,
            "\n  {axis:<5} {:8.3} {mass:<6} {:7.2} {damping:<9}  velocity {}  hold {}",
            m.plant.inertia,
            m.plant.damping,
            show(&m.velocity),
            show(&m.hold)
        );
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_sim::{SimVehicle, load_builtin};

    /// The plant is the vehicle's: surge mass is the rigid mass plus the surge added mass,
    /// the dead time adds the latency and half of each hold period.
    #[test]
    fn the_plant_comes_from_the_vehicle_file() {
        let config = load_builtin(SimVehicle::Guppy).expect("built-in").config;
        let params = guppy_config::Vehicle::Guppy
            .params()
            .expect("params")
            .params;
        let axes = axis_margins(&params, &config, 100.0);
        let v = &config.vehicle;
        assert!((axes[0].plant.inertia - (v.mass_kg + v.added_mass[(0, 0)])).abs() < 1e-9);
        assert_eq!(axes[5].plant.damping, v.linear_damping[(5, 5)]);
        let dead = config.odometry.latency_s
            + 0.5 / config.odometry.rate_hz
            + 0.5 / params.loop_rate_hz()
            + 0.5 / 100.0
            + 0.5 / config.thrusters.pwm_rate_hz;
        assert!((axes[0].plant.dead_time_s - dead).abs() < 1e-12);
        assert!(axes.iter().all(|a| a.velocity.phase_margin_deg.is_finite()));
    }

    /// The worst model of the set has the least phase margin of all of them, no more than the
    /// nominal model's here (the set's thruster lags reach twice the file's).
    #[test]
    fn the_worst_set_model_has_the_least_margin() {
        let config = load_builtin(SimVehicle::Guppy).expect("built-in").config;
        let params = guppy_config::Vehicle::Guppy
            .params()
            .expect("params")
            .params;
        let spread = crate::robust::Spread::default();
        let (index, worst) =
            worst_set_model(&params, &config, &spread, 0, 20, 100.0).expect("a model");
        for other in 0..20 {
            let axes = axis_margins(&params, &spread.draw(0, other).apply(&config), 100.0);
            assert!(
                least_phase_margin(&worst) <= least_phase_margin(&axes),
                "{other}"
            );
        }
        assert!(index < 20);
        let nominal = axis_margins(&params, &config, 100.0);
        assert!(least_phase_margin(&worst) <= least_phase_margin(&nominal));
        assert!(worst_set_model(&params, &config, &spread, 0, 0, 100.0).is_none());
    }
}
