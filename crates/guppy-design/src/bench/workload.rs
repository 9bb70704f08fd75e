//! The allocation benchmark's workloads, generated deterministically for any vehicle.
//!
//! - `trajectory`: 10,000 ticks at 100 Hz of a smooth sum of sinusoids on all six axes, scaled so
//!   that 30 % of the ticks saturate at least one thruster.
//! - `random`: 10,000 independent uniform random wrenches, scaled so that 98 % saturate.
//!
//! Each axis is first scaled by its own reach (the largest wrench along it that the
//! unconstrained allocation keeps inside the bounds), so forces and torques weigh alike; one
//! global factor is then found by bisection to hit the saturated fraction.

use guppy_control::allocation::Allocator;
use guppy_control::rng::SplitMix64;
use nalgebra::Vector6;

/// Ticks in each workload.
pub const TICKS: usize = 10_000;
/// Tick rate of the trajectory workload (Hz).
pub const TRAJECTORY_RATE_HZ: f64 = 100.0;

/// Which workload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workload {
    /// Smooth sum of sinusoids, 30 % of ticks saturated.
    Trajectory,
    /// Uniform random wrenches, 98 % saturated.
    Random,
}

impl Workload {
    /// Every workload, in table order.
    pub const ALL: [Workload; 2] = [Workload::Trajectory, Workload::Random];

    /// Its name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Workload::Trajectory => "trajectory",
            Workload::Random => "random",
        }
    }

    /// The workload called `name` ([`Self::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|w| w.name() == name)
    }

    /// Fraction of its ticks that saturate at least one thruster.
    pub fn saturated_fraction(self) -> f64 {
        match self {
            Workload::Trajectory => 0.30,
            Workload::Random => 0.98,
        }
    }

    fn seed(self) -> u64 {
        match self {
            Workload::Trajectory => 0x7261_6a65_6374_6f72,
            Workload::Random => 0x7261_6e64_6f6d_0001,
        }
    }
}

/// Generates `workload` for the vehicle whose allocator is `allocator`.
pub fn generate(workload: Workload, allocator: &Allocator) -> Vec<Vector6<f64>> {
    let mut rng = SplitMix64::new(workload.seed());
    let shape: Vec<Vector6<f64>> = match workload {
        Workload::Trajectory => sum_of_sinusoids(&mut rng),
        Workload::Random => (0..TICKS)
            .map(|_| Vector6::from_fn(|_, _| rng.uniform(-1.0, 1.0)))
            .collect(),
    };
    let reach = axis_reach(allocator);
    let shaped: Vec<Vector6<f64>> = shape.iter().map(|w| w.component_mul(&reach)).collect();
    let scale = scale_for_saturation(&shaped, allocator, workload.saturated_fraction());
    shaped.iter().map(|w| w * scale).collect()
}

/// Three sinusoids per axis, 0.02 to 0.5 Hz, random amplitudes and phases; peak about 1.
fn sum_of_sinusoids(rng: &mut SplitMix64) -> Vec<Vector6<f64>> {
    let mut components = [[(0.0, 0.0, 0.0); 3]; 6];
    for axis in components.iter_mut() {
        for term in axis.iter_mut() {
            let frequency_hz = rng.uniform(0.02, 0.5);
            let amplitude = rng.uniform(0.2, 1.0) / 3.0;
            let phase = rng.uniform(0.0, std::f64::consts::TAU);
            *term = (frequency_hz, amplitude, phase);
        }
    }
    (0..TICKS)
        .map(|tick| {
            let t = tick as f64 / TRAJECTORY_RATE_HZ;
            Vector6::from_fn(|axis, _| {
                components[axis]
                    .iter()
                    .map(|(f, a, p)| a * (std::f64::consts::TAU * f * t + p).sin())
                    .sum()
            })
        })
        .collect()
}

/// Per axis, the largest magnitude of a wrench along it whose unconstrained allocation stays
/// inside the bounds (at least a tiny positive number, so an uncontrollable axis stays zero-ish).
fn axis_reach(allocator: &Allocator) -> Vector6<f64> {
    let lower = allocator.lower_bounds();
    let upper = allocator.upper_bounds();
    Vector6::from_fn(|axis, _| {
        let unit = Vector6::from_fn(|k, _| if k == axis { 1.0 } else { 0.0 });
        let x = allocator.unconstrained(&unit);
        let mut reach = f64::INFINITY;
        for i in 0..allocator.motor_count() {
            // Both signs of the wrench: the tighter of the two sides.
            let room = upper[i].abs().min(lower[i].abs());
            if x[i].abs() > 1e-12 {
                reach = reach.min(room / x[i].abs());
            }
        }
        if reach.is_finite() { reach } else { 1e-6 }
    })
}

/// Fraction of `wrenches` that saturate at least one motor when solved in order.
pub fn saturated_fraction(wrenches: &[Vector6<f64>], allocator: &Allocator) -> f64 {
    let mut allocator = allocator.clone();
    allocator.reset_warm_start();
    let saturated = wrenches
        .iter()
        .filter(|w| allocator.solve(w).any_saturated())
        .count();
    saturated as f64 / wrenches.len().max(1) as f64
}

/// The global factor that makes `target` of the scaled wrenches saturate, by bisection.
fn scale_for_saturation(shape: &[Vector6<f64>], allocator: &Allocator, target: f64) -> f64 {
    let fraction_at = |scale: f64| {
        let scaled: Vec<Vector6<f64>> = shape.iter().map(|w| w * scale).collect();
        saturated_fraction(&scaled, allocator)
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    while fraction_at(hi) < target && hi < 1e9 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if fraction_at(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// Writes `wrenches` of `workload` to `out` as CSV: a `#` header line naming the columns, then
/// one `Fx,Fy,Fz,Tx,Ty,Tz` line per wrench (N, N m, body FLU) with 17 significant digits, so
/// that `guppy bench alloc --input` reads back the same values.
pub fn write_csv(
    out: &mut dyn std::io::Write,
    workload: Workload,
    wrenches: &[Vector6<f64>],
) -> std::io::Result<()> {
    writeln!(
        out,
        "# {} workload: Fx,Fy,Fz,Tx,Ty,Tz (N, N m, body FLU)",
        workload.name()
    )?;
    for w in wrenches {
        writeln!(
            out,
            "{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e}",
            w[0], w[1], w[2], w[3], w[4], w[5]
        )?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, Matrix6xX};

    fn six_axis_vehicle() -> Allocator {
        let a = Matrix6xX::from_fn(8, |r, c| ((r * 8 + c) as f64 * 0.7).sin());
        Allocator::new(&a, &Matrix6::identity(), 0.1, &[-40.0; 8], &[50.0; 8]).expect("valid")
    }

    #[test]
    fn workloads_hit_their_saturated_fraction_and_are_deterministic() {
        let allocator = six_axis_vehicle();
        for workload in Workload::ALL {
            let first = generate(workload, &allocator);
            assert_eq!(first.len(), TICKS);
            assert_eq!(first, generate(workload, &allocator));
            let fraction = saturated_fraction(&first, &allocator);
            assert!(
                (fraction - workload.saturated_fraction()).abs() < 0.01,
                "{} saturates {fraction}",
                workload.name()
            );
        }
    }
}
