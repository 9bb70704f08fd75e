//! How many times faster than real time the full simulator runs (`guppy bench sim`): the
//! simulator stepped as a closed-loop run steps it, timed on the wall clock.

use std::io::{self, Write};
use std::time::Instant;

use nalgebra::Vector3;

use crate::{SimConfig, SimError, Simulator};

/// One vehicle's simulator benchmark.
#[derive(Clone, Copy, Debug)]
pub struct SimBench {
    /// Simulated time covered (s).
    pub simulated_s: f64,
    /// Wall-clock time it took (s).
    pub wall_s: f64,
    /// Physics steps run.
    pub steps: u64,
}

impl SimBench {
    /// Simulated seconds per wall-clock second.
    pub fn times_real_time(&self) -> f64 {
        self.simulated_s / self.wall_s
    }

    /// Wall-clock cost of one physics step (us).
    pub fn us_per_step(&self) -> f64 {
        self.wall_s * 1e6 / self.steps as f64
    }
}

/// The full simulator as a closed-loop run uses it, for `seconds` (s) of simulated time:
/// throttle frames every 1 ms tick (varying, so the T200 lookups and lag work), a varying
/// cross current (world ENU), noisy odometry read each tick.
pub fn bench_simulator(config: &SimConfig, seconds: f64) -> Result<SimBench, SimError> {
    let mut config = config.clone();
    config.current.velocity_world_m_s = Vector3::new(0.0, 0.1, 0.0);
    config.current.variation_sigma_m_s = Vector3::new(0.02, 0.02, 0.005);
    let mut sim = Simulator::new(&config)?;
    let motors = sim.motor_count();
    let steps = (seconds / sim.dt_s()).round() as u64;
    let mut throttles = vec![0.0; motors];
    let mut odometry_count = 0u64;
    let start = Instant::now();
    for step in 0..steps {
        let t = step as f64 * 1e-3;
        for (motor, throttle) in throttles.iter_mut().enumerate() {
            *throttle = 0.4 * (0.5 * t + motor as f64).sin();
        }
        sim.send_throttles(&throttles)?;
        sim.step()?;
        while sim.pop_odometry().is_some() {
            odometry_count += 1;
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    // Keeps the optimiser from dropping the work whose results nothing else reads.
    std::hint::black_box((sim.body(), odometry_count));
    Ok(SimBench {
        simulated_s: sim.time_s(),
        wall_s,
        steps,
    })
}

/// The benchmark table's header line.
pub fn write_bench_header(out: &mut impl Write) -> io::Result<()> {
    writeln!(
        out,
        "{:<16} {:>12} {:>10} {:>14} {:>12}",
        "vehicle", "simulated_s", "wall_s", "x_real_time", "us_per_step"
    )
}

/// One vehicle's row of the benchmark table.
pub fn write_bench_row(out: &mut impl Write, name: &str, result: &SimBench) -> io::Result<()> {
    writeln!(
        out,
        "{:<16} {:>12.1} {:>10.3} {:>14.0} {:>12.3}",
        name,
        result.simulated_s,
        result.wall_s,
        result.times_real_time(),
        result.us_per_step(),
    )
}
