//! `guppy alloc`: allocate wrenches read from stdin, in order, as a control loop would.

use guppy_config::lines::{Lines, parse_wrench};
use guppy_control::allocation::{Allocation, AllocationStatus, Allocator};
use serde::Serialize;
use std::io::{BufRead, Write};

/// Output format of `guppy alloc`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The N thrusts (N), comma-separated, 17 significant digits.
    Csv,
    /// One JSON object per line: thrust, achieved, residual, saturated, iterations, status.
    Json,
}

#[derive(Serialize)]
struct JsonLine<'a> {
    thrust: &'a [f64],
    achieved: [f64; 6],
    residual: [f64; 6],
    saturated: Vec<usize>,
    iterations: u32,
    status: &'static str,
}

/// Name of a status in the JSON output.
pub fn status_name(status: AllocationStatus) -> &'static str {
    match status {
        AllocationStatus::Optimal => "optimal",
        AllocationStatus::MaxIterations => "max_iterations",
        AllocationStatus::NumericalError => "numerical_error",
        AllocationStatus::InvalidInput => "invalid_input",
        AllocationStatus::Idle => "idle",
    }
}

fn write_line(out: &mut impl Write, result: &Allocation, format: Format) -> std::io::Result<()> {
    match format {
        Format::Csv => {
            for (i, thrust) in result.thrust().iter().enumerate() {
                if i > 0 {
                    out.write_all(b",")?;
                }
                write!(out, "{thrust:.16e}")?;
            }
            out.write_all(b"\n")
        }
        Format::Json => {
            let line = JsonLine {
                thrust: result.thrust(),
                achieved: result.achieved.into(),
                residual: result.residual.into(),
                saturated: result.saturated().collect(),
                iterations: result.iterations,
                status: status_name(result.status),
            };
            serde_json::to_writer(&mut *out, &line)?;
            out.write_all(b"\n")
        }
    }
}

/// Runs the allocation loop: every earlier line's answer is written (and flushed) before a
/// malformed line's error is returned.
pub fn run(
    allocator: &mut Allocator,
    input: impl BufRead,
    out: &mut impl Write,
    format: Format,
) -> anyhow::Result<()> {
    for item in Lines::new(input) {
        let wrench = match item.and_then(|(line, text)| parse_wrench(&text, line)) {
            Ok(wrench) => wrench,
            Err(error) => {
                out.flush()?;
                // The LineError's kind decides the exit status (a read failure is not the
                // input's fault).
                return Err(anyhow::Error::new(error).context("stdin"));
            }
        };
        let result = allocator.solve(&wrench);
        write_line(out, &result, format)?;
    }
    out.flush()?;
    Ok(())
}
