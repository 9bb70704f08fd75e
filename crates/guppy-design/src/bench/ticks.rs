//! Timing of whole controller ticks (`guppy bench tick`) on a deterministic 1 kHz input
//! sequence, with the clock's own cost subtracted as in [`super::timing`].

use std::hint::black_box;
use std::time::Instant;

use nalgebra::{UnitQuaternion, Vector3, Vector6};

use super::timing::{clock_overhead_ns, percentile};
use guppy_control::controller::{ChassisController, Inputs, Odometry};
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};

/// Timing of whole controller ticks.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TickTiming {
    /// Vehicle.
    pub vehicle: String,
    /// Ticks timed.
    pub ticks: usize,
    /// Mean (ns).
    pub mean_ns: f64,
    /// Median (ns).
    pub median_ns: f64,
    /// 99th percentile (ns).
    pub p99_ns: f64,
    /// Slowest tick (ns).
    pub max_ns: f64,
    /// Fraction of ticks whose allocation saturated.
    pub saturated_fraction: f64,
}

/// A deterministic 1 kHz input sequence of `seconds`: surge, heave and yaw commands switching
/// on and off (so axes track, settle and hold), a wandering pose and twist, and hold commands
/// every 5 s.
pub fn tick_inputs(seconds: f64) -> Vec<Inputs> {
    let ticks = (seconds * 1000.0) as usize;
    (0..ticks)
        .map(|k| {
            let t = k as f64 * 0.001;
            let on = |period: f64| if (t / period).fract() < 0.5 { 1.0 } else { 0.0 };
            let command = Vector6::new(0.4 * on(6.0), 0.0, -0.2 * on(9.0), 0.0, 0.0, 0.3 * on(4.0));
            let wobble = (t * 1.3).sin();
            let hold_command = (k % 5000 == 2500).then(|| HoldCommand {
                kind: HoldType::Relative,
                pose: Pose {
                    position: Vector3::new(0.5, 0.0, 0.0),
                    orientation: UnitQuaternion::identity(),
                },
            });
            Inputs {
                command,
                odometry: Odometry {
                    position: Vector3::new(0.2 * t.sin(), 0.05 * wobble, -1.0 + 0.02 * wobble),
                    orientation: *UnitQuaternion::from_euler_angles(0.05 * wobble, 0.02, 0.3 * t)
                        .quaternion(),
                    twist: command * 0.8 + Vector6::repeat(0.01 * wobble),
                },
                enabled: true,
                hold_command,
            }
        })
        .collect()
}

/// Times `controller.tick` over `inputs` at dt 1 ms.
pub fn time_ticks(
    vehicle: &str,
    controller: &mut ChassisController,
    inputs: &[Inputs],
) -> TickTiming {
    let overhead = clock_overhead_ns();
    // One untimed pass on a copy first: caches, branch predictors and the CPU clock settle.
    let mut warm_up = controller.clone();
    for inputs in inputs {
        black_box(warm_up.tick(black_box(inputs), 0.001));
    }
    let mut samples = Vec::with_capacity(inputs.len());
    let mut saturated = 0usize;
    for inputs in inputs {
        let start = Instant::now();
        let out = controller.tick(black_box(inputs), 0.001);
        let end = Instant::now();
        let out = black_box(out);
        saturated += usize::from(out.allocation.any_saturated());
        samples.push(((end - start).as_nanos() as f64 - overhead).max(0.0));
    }
    let ticks = samples.len().max(1);
    let mean_ns = samples.iter().sum::<f64>() / ticks as f64;
    samples.sort_by(f64::total_cmp);
    TickTiming {
        vehicle: vehicle.to_string(),
        ticks: samples.len(),
        mean_ns,
        median_ns: percentile(&samples, 0.5),
        p99_ns: percentile(&samples, 0.99),
        max_ns: samples.last().copied().unwrap_or(0.0),
        saturated_fraction: saturated as f64 / ticks as f64,
    }
}

/// Writes `rows` to `out` as a plain-text table (times in ns, saturation in %).
pub fn print_tick_table(out: &mut dyn std::io::Write, rows: &[TickTiming]) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<16} {:>8} {:>10} {:>10} {:>10} {:>10} {:>7}",
        "vehicle", "ticks", "mean ns", "median ns", "p99 ns", "max ns", "sat %"
    )?;
    for r in rows {
        writeln!(
            out,
            "{:<16} {:>8} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>7.1}",
            r.vehicle,
            r.ticks,
            r.mean_ns,
            r.median_ns,
            r.p99_ns,
            r.max_ns,
            r.saturated_fraction * 100.0
        )?;
    }
    out.flush()
}
