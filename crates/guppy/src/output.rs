//! Writing to stdout: the binary's policy, as ripgrep's.
//!
//! - A closed pipe (`guppy check ... | head -1`) ends the command quietly with exit status 0:
//!   the reader has what it wanted. Rust ignores SIGPIPE, so the write returns `BrokenPipe`,
//!   which `main` recognises anywhere in the error chain.
//! - Any other write error (a full disk, `/dev/full`, an I/O error) is an error message with
//!   exit status 1, never a panic: output goes through `write!` and `?`, not `println!`.

use std::io::{self, Write};

/// `error` from writing stdout, with what was being done; the `io::Error` stays in the chain
/// so that a broken pipe is still recognised.
pub fn write_error(error: io::Error) -> anyhow::Error {
    anyhow::Error::new(error).context("writing stdout")
}

/// The most warnings about one input written one per line; the rest are counted.
pub const MAX_WARNING_LINES: usize = 20;

/// Logs `warnings` about `source` (a file, `params`, `vehicle`) at warn level: the first
/// [`MAX_WARNING_LINES`] one per line, then one line counting the rest, so that a file of
/// thousands of unknown names does not flood stderr; control characters in them (a topic name
/// from a recording, a file name) are escaped, so none acts on the terminal or forges a log
/// line. Returns how many there were.
pub fn warn_each<T: std::fmt::Display>(
    source: &str,
    warnings: impl IntoIterator<Item = T>,
) -> usize {
    let mut count = 0;
    for warning in warnings {
        if count < MAX_WARNING_LINES {
            let line = format!("{source}: {warning}");
            tracing::warn!("{}", guppy_msgs::printable::printable(&line));
        }
        count += 1;
    }
    if count > MAX_WARNING_LINES {
        tracing::warn!(
            "{source}: {} more warning(s) not shown ({count} in all)",
            count - MAX_WARNING_LINES
        );
    }
    count
}

/// `rows` as JSON lines (one object per line).
pub fn json_lines<T: serde::Serialize>(out: &mut impl Write, rows: &[T]) -> anyhow::Result<()> {
    for row in rows {
        serde_json::to_writer(&mut *out, row)?;
        writeln!(out)?;
    }
    Ok(())
}

/// A bench loop's summary on stderr (`guppy t200`, `guppy pwm`), and with `--stats-json` the
/// same as one JSON line after it.
pub fn summary_to_stderr<T: std::fmt::Display + serde::Serialize>(
    summary: &T,
    json: bool,
) -> anyhow::Result<()> {
    eprintln!("{summary}");
    if json {
        eprintln!("{}", serde_json::to_string(summary)?);
    }
    Ok(())
}
