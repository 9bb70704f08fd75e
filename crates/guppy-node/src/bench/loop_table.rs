//! The loop benchmark's table (`guppy bench loop`): a header naming the run, one row per
//! rate, a footer saying what the columns measure. Times in microseconds.

use std::io::{self, Write};

use super::LoopBenchResult;

fn us(ns: u64) -> String {
    format!("{:.1}", ns as f64 / 1000.0)
}

/// The comment line naming the run (`seconds` per rate, whether real-time was asked for, the
/// spin before each deadline in us) and the column names.
pub fn write_loop_header(
    out: &mut dyn Write,
    seconds: f64,
    realtime_asked: bool,
    spin_us: u64,
) -> io::Result<()> {
    writeln!(
        out,
        "# control loop benchmark: {seconds} s per rate, realtime {}, spin {spin_us} us",
        if realtime_asked { "asked" } else { "off" },
    )?;
    writeln!(
        out,
        "{:>8} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}",
        "rate_hz",
        "ticks",
        "late_p50",
        "late_p99",
        "late_max",
        "tick_p50",
        "tick_p99",
        "overruns",
        "realtime"
    )
}

/// One rate's row: lateness and tick cost percentiles (us), overruns, and whether real-time
/// was off, granted or refused.
pub fn write_loop_row(out: &mut dyn Write, r: &LoopBenchResult) -> io::Result<()> {
    writeln!(
        out,
        "{:>8} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}",
        r.rate_hz,
        r.ticks,
        us(r.lateness.p50),
        us(r.lateness.p99),
        us(r.lateness.max),
        us(r.tick_cost.p50),
        us(r.tick_cost.p99),
        r.overruns,
        match r.realtime {
            None => "off",
            Some(true) => "granted",
            Some(false) => "REFUSED",
        }
    )
}

/// The comment line saying what the columns measure.
pub fn write_loop_footer(out: &mut dyn Write) -> io::Result<()> {
    writeln!(
        out,
        "# lateness = wake-up minus deadline, tick = wake-up to end of tick; in us"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostics::Percentiles;

    #[test]
    fn a_row_lines_up_under_the_header_in_microseconds() {
        let mut out = Vec::new();
        write_loop_header(&mut out, 2.0, true, 50).expect("header");
        let row = LoopBenchResult {
            rate_hz: 1000,
            seconds: 2.0,
            realtime: Some(false),
            spin_ns: 50_000,
            ticks: 2000,
            active_ticks: 1990,
            lateness: Percentiles::of(&mut [1500]),
            tick_cost: Percentiles::of(&mut [12_340]),
            overruns: 3,
        };
        write_loop_row(&mut out, &row).expect("row");
        let text = String::from_utf8(out).expect("UTF-8");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "# control loop benchmark: 2 s per rate, realtime asked, spin 50 us"
        );
        assert_eq!(lines[1].len(), lines[2].len(), "{text}");
        let fields: Vec<&str> = lines[2].split_whitespace().collect();
        assert_eq!(
            fields,
            [
                "1000", "2000", "1.5", "1.5", "1.5", "12.3", "12.3", "3", "REFUSED"
            ]
        );
    }
}
