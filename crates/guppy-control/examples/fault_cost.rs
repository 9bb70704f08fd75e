//! The thruster fault detector's cost per control tick (docs/performance.md): guppy's params,
//! 60 s at 1 kHz of a slowly varying thrust and twist, an odometry sample every 20th tick
//! (50 Hz), each call timed on its own with the monotonic clock after an untimed warm-up
//! pass, the clock's own cost (an empty pair of readings) subtracted. Prints the median and
//! p99 of the per-tick cost (`advance`) and of the per-sample cost (`sample`, the tests).
//!
//! `cargo run --profile ci -p guppy-control --example fault_cost`

use std::time::Instant;

use guppy_control::controller::Odometry;
use guppy_control::fault::FaultDetector;
use guppy_control::params::ChassisControllerParams;
use guppy_control::{MAX_MOTORS, geometry::MotorPose};
use nalgebra::{DVector, Quaternion, Vector6};

/// Guppy's motor rows (x, y, z m; phi, theta deg), as config/guppy.yaml.
const ROWS: [[f64; 5]; 8] = [
    [0.2789, 0.2461, -0.0191, 0.0, -45.0],
    [0.2789, -0.2461, -0.0191, 0.0, 45.0],
    [-0.2789, -0.2461, -0.0191, 0.0, 135.0],
    [-0.2789, 0.2461, -0.0191, 0.0, -135.0],
    [0.290, 0.0, -0.0243, -90.0, 0.0],
    [0.0, -0.2649, -0.0243, -90.0, 0.0],
    [-0.290, 0.0, -0.0243, -90.0, 0.0],
    [0.0, 0.2649, -0.0243, -90.0, 0.0],
];

fn params() -> ChassisControllerParams {
    let poses: Vec<MotorPose> = ROWS.iter().map(|r| MotorPose::from_row(*r)).collect();
    let mut p = ChassisControllerParams::from_motor_poses(
        poses,
        DVector::repeat(8, -49.382),
        DVector::repeat(8, 64.23356),
    );
    p.robot_mass = 35.0;
    p.robot_volume = 0.03963;
    p.total_mass_inertia = Vector6::new(53.8, 56.1, 90.2, 1.54, 1.41, 1.68);
    p
}

fn percentile(sorted: &[u64], q: f64) -> u64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    let params = params();
    let Ok(mut detector) = FaultDetector::from_params(&params) else {
        eprintln!("the detector could not be built");
        return;
    };
    let ticks = 60_000usize;
    let disabled = [false; 8];
    let saturated = [false; 8];
    let clock = {
        let mut costs: Vec<u64> = (0..10_000)
            .map(|_| {
                let t = Instant::now();
                t.elapsed().as_nanos() as u64
            })
            .collect();
        costs.sort_unstable();
        percentile(&costs, 0.5)
    };
    let mut advance = Vec::with_capacity(ticks);
    let mut sample = Vec::with_capacity(ticks / 20);
    for pass in 0..2 {
        advance.clear();
        sample.clear();
        detector.reset();
        for k in 0..ticks {
            let t = k as f64 * 1e-3;
            let thrust: [f64; MAX_MOTORS] = std::array::from_fn(|i| 5.0 * (t + i as f64).sin());
            let odometry = Odometry {
                orientation: Quaternion::identity(),
                twist: Vector6::new(0.2 * (0.3 * t).sin(), 0.05, 0.0, 0.0, 0.0, 0.02),
                ..Odometry::default()
            };
            let start = Instant::now();
            detector.advance(&thrust[..8], &odometry, 1e-3);
            advance.push(start.elapsed().as_nanos() as u64);
            if k % 20 == 0 {
                let start = Instant::now();
                let found = detector.sample(
                    k as u64 * 1_000_000,
                    &odometry,
                    false,
                    &saturated,
                    &disabled,
                );
                sample.push(start.elapsed().as_nanos() as u64);
                std::hint::black_box(found);
            }
        }
        if pass == 0 {
            continue;
        }
        for (name, costs) in [
            ("advance (every tick)", &mut advance),
            ("sample (every 20th)", &mut sample),
        ] {
            costs.iter_mut().for_each(|c| *c = c.saturating_sub(clock));
            costs.sort_unstable();
            println!(
                "{name}: median {} ns, p99 {} ns ({} calls)",
                percentile(costs, 0.5),
                percentile(costs, 0.99),
                costs.len()
            );
        }
    }
    println!("clock pair subtracted: {clock} ns");
}
