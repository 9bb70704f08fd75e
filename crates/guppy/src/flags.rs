//! Command-line values checked before use: durations given in seconds.

use std::time::Duration;

use crate::InputError;

/// The longest duration any flag accepts, s (about three years): longer is certainly a typo,
/// and `Instant + Duration` must not overflow (1e20 s does, as does 1e300 s in `Duration`).
pub const MAX_FLAG_SECONDS: f64 = 1e8;

/// `value` seconds of flag `flag` as a [`Duration`]: finite, > 0 (>= 0 when `zero_ok`) and at
/// most [`MAX_FLAG_SECONDS`]; otherwise an input error (exit 2) naming the flag.
pub fn seconds(value: f64, flag: &str, zero_ok: bool) -> Result<Duration, InputError> {
    let low_ok = value > 0.0 || (zero_ok && value == 0.0);
    if !(value.is_finite() && low_ok && value <= MAX_FLAG_SECONDS) {
        let low = if zero_ok { ">= 0" } else { "> 0" };
        // 1e300 in full is 301 digits: large values in exponent form.
        let shown = if value.abs() < 1e9 {
            value.to_string()
        } else {
            format!("{value:e}")
        };
        return Err(InputError(format!(
            "{flag} {shown}: must be a number of seconds {low} and at most {MAX_FLAG_SECONDS:e}"
        )));
    }
    Duration::try_from_secs_f64(value).map_err(|e| InputError(format!("{flag} {value}: {e}")))
}

/// The rates a rate flag accepts (Hz): the project's one range, as the node's parameters.
use guppy_control::{MAX_RATE_HZ as MAX_FLAG_HZ, MIN_RATE_HZ as MIN_FLAG_HZ};

/// Checks rate `value` (Hz) of flag `flag`: within [[`MIN_FLAG_HZ`], [`MAX_FLAG_HZ`]], so that
/// its period fits a `Duration` (1e-300 Hz does not); otherwise an input error naming the flag.
pub fn rate_hz(value: f64, flag: &str) -> Result<f64, InputError> {
    if (MIN_FLAG_HZ..=MAX_FLAG_HZ).contains(&value) {
        return Ok(value);
    }
    Err(InputError(format!(
        "{flag} {value:e}: must be a rate in Hz in [{MIN_FLAG_HZ}, {MAX_FLAG_HZ}]"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overflowing_and_invalid_durations_name_the_flag() {
        for value in [1e20, 1e300, f64::INFINITY, f64::NAN, -1.0, 0.0] {
            let error = seconds(value, "--run-for", false).expect_err("refused");
            assert!(error.0.starts_with("--run-for "), "{value}: {}", error.0);
        }
        assert_eq!(
            seconds(0.0, "--duration", true).expect("zero ok"),
            Duration::ZERO
        );
        assert_eq!(
            seconds(2.5, "--run-for", false).expect("fine"),
            Duration::from_millis(2500)
        );
        assert!(seconds(MAX_FLAG_SECONDS, "--run-for", false).is_ok());
    }

    #[test]
    fn rates_are_bounded_at_both_ends() {
        for value in [1e-300, 0.0, -1.0, 1e300, f64::NAN] {
            let error = rate_hz(value, "--tx-hz").expect_err("refused");
            assert!(error.0.starts_with("--tx-hz "), "{}", error.0);
        }
        assert_eq!(rate_hz(100.0, "--tx-hz").expect("fine"), 100.0);
    }
}
