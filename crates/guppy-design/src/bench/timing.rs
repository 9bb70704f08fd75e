//! Timing of the allocator on the benchmark workloads (`guppy bench alloc`).
//!
//! Each solve is timed on its own with the monotonic clock; the clock's own cost (the median of
//! back-to-back readings, measured first) is subtracted. The workload is solved `passes` times
//! in order, warm starts carrying over as in a control loop.

use std::hint::black_box;
use std::time::Instant;

use nalgebra::Vector6;

use super::workload::{self, Workload};
use guppy_control::allocation::Allocator;

/// Timing of one allocator on one sequence of wrenches.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AllocTiming {
    /// Solves timed.
    pub solves: usize,
    /// Mean time per solve (ns).
    pub mean_ns: f64,
    /// Median time per solve (ns).
    pub median_ns: f64,
    /// 99th percentile (ns).
    pub p99_ns: f64,
    /// Slowest solve (ns).
    pub max_ns: f64,
    /// Cost of one clock reading pair, already subtracted (ns).
    pub timer_overhead_ns: f64,
    /// Fraction of solves with at least one motor on a bound.
    pub saturated_fraction: f64,
    /// Mean active-set subproblems per solve.
    pub mean_iterations: f64,
    /// Most subproblems in one solve.
    pub max_iterations: u32,
}

/// The cost of one back-to-back pair of monotonic clock readings (ns): their median over
/// 200 000 pairs.
pub(crate) fn clock_overhead_ns() -> f64 {
    let mut samples: Vec<u64> = (0..200_000)
        .map(|_| {
            let start = Instant::now();
            let end = Instant::now();
            (end - start).as_nanos() as u64
        })
        .collect();
    samples.sort_unstable();
    samples[samples.len() / 2] as f64
}

/// The value at `fraction` (0..=1) of `sorted` (ascending, not empty), nearest rank.
pub(crate) fn percentile(sorted: &[f64], fraction: f64) -> f64 {
    let index = ((sorted.len() as f64 - 1.0) * fraction).round() as usize;
    sorted[index.min(sorted.len() - 1)]
}

/// Times `allocator` on `wrenches`, solved in order `passes` times.
pub fn time_allocator(
    allocator: &Allocator,
    wrenches: &[Vector6<f64>],
    passes: usize,
) -> AllocTiming {
    let overhead = clock_overhead_ns();
    let mut allocator = allocator.clone();
    // One untimed pass first: caches, branch predictors and the CPU clock settle.
    for wrench in wrenches {
        black_box(allocator.solve(black_box(wrench)));
    }
    allocator.reset_warm_start();
    let passes = passes.max(1);
    let mut samples = Vec::with_capacity(wrenches.len() * passes);
    let (mut saturated, mut iterations, mut max_iterations) = (0usize, 0u64, 0u32);
    for _ in 0..passes {
        for wrench in wrenches {
            let start = Instant::now();
            let result = allocator.solve(black_box(wrench));
            let end = Instant::now();
            let result = black_box(result);
            samples.push(((end - start).as_nanos() as f64 - overhead).max(0.0));
            saturated += usize::from(result.any_saturated());
            iterations += u64::from(result.iterations);
            max_iterations = max_iterations.max(result.iterations);
        }
    }
    let solves = samples.len().max(1);
    let mean_ns = samples.iter().sum::<f64>() / solves as f64;
    samples.sort_by(f64::total_cmp);
    AllocTiming {
        solves: samples.len(),
        mean_ns,
        median_ns: percentile(&samples, 0.5),
        p99_ns: percentile(&samples, 0.99),
        max_ns: samples.last().copied().unwrap_or(0.0),
        timer_overhead_ns: overhead,
        saturated_fraction: saturated as f64 / solves as f64,
        mean_iterations: iterations as f64 / solves as f64,
        max_iterations,
    }
}

/// One row of the benchmark table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRow {
    /// Vehicle or params file.
    pub vehicle: String,
    /// Workload name or input file.
    pub workload: String,
    /// Its timing.
    #[serde(flatten)]
    pub timing: AllocTiming,
}

/// Runs the built-in workloads for one vehicle.
pub fn workload_rows(
    vehicle: &str,
    allocator: &Allocator,
    workloads: &[Workload],
    passes: usize,
) -> Vec<BenchRow> {
    workloads
        .iter()
        .map(|&w| {
            let wrenches = workload::generate(w, allocator);
            BenchRow {
                vehicle: vehicle.to_string(),
                workload: w.name().to_string(),
                timing: time_allocator(allocator, &wrenches, passes),
            }
        })
        .collect()
}

/// Writes the rows to `out` as a plain-text table.
pub fn print_table(out: &mut dyn std::io::Write, rows: &[BenchRow]) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<16} {:<12} {:>8} {:>10} {:>10} {:>10} {:>10} {:>7} {:>6}",
        "vehicle",
        "workload",
        "solves",
        "mean ns",
        "median ns",
        "p99 ns",
        "max ns",
        "sat %",
        "iters"
    )?;
    for row in rows {
        let t = &row.timing;
        writeln!(
            out,
            "{:<16} {:<12} {:>8} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>7.1} {:>6.2}",
            row.vehicle,
            row.workload,
            t.solves,
            t.mean_ns,
            t.median_ns,
            t.p99_ns,
            t.max_ns,
            t.saturated_fraction * 100.0,
            t.mean_iterations
        )?;
    }
    if let Some(row) = rows.first() {
        writeln!(
            out,
            "(clock overhead {:.0} ns per reading pair, subtracted)",
            row.timing.timer_overhead_ns
        )?;
    }
    out.flush()
}
