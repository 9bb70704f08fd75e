//! Reading wrenches, one per line: six numbers `Fx Fy Fz Tx Ty Tz` (N, N m, body FLU) separated
//! by commas and/or whitespace. Blank lines and lines starting with `#` are skipped.

use nalgebra::Vector6;
use std::fmt;

/// Why a line is not a wrench.
#[derive(Debug, Clone, PartialEq)]
pub struct LineError {
    /// 1-based line number in the input.
    pub line: usize,
    /// What is wrong with it.
    pub reason: String,
}

impl fmt::Display for LineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.reason)
    }
}

impl std::error::Error for LineError {}

/// Parses one line: `Ok(None)` for a blank or comment line.
pub fn parse_wrench_line(text: &str, line: usize) -> Result<Option<Vector6<f64>>, LineError> {
    let trimmed = text.trim();
    if trimmed.is_empty() || trimmed.starts_with('#') {
        return Ok(None);
    }
    let error = |reason: String| LineError { line, reason };
    let mut values = Vec::with_capacity(6);
    for (field_index, field) in trimmed.split(',').enumerate() {
        let mut tokens = field.split_whitespace().peekable();
        if tokens.peek().is_none() {
            return Err(error(format!(
                "empty field {} (two commas in a row or a trailing comma)",
                field_index + 1
            )));
        }
        for token in tokens {
            let value: f64 = token
                .parse()
                .map_err(|_| error(format!("'{token}' is not a number")))?;
            if !value.is_finite() {
                return Err(error(format!("'{token}' is not a finite number")));
            }
            values.push(value);
        }
    }
    if values.len() != 6 {
        return Err(error(format!(
            "expected 6 numbers (Fx Fy Fz Tx Ty Tz), found {}",
            values.len()
        )));
    }
    Ok(Some(Vector6::from_column_slice(&values)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_commas_whitespace_and_skips_comments() {
        let expected = Vector6::new(1.0, -2.5, 3e2, 0.0, 4.0, -0.5);
        for text in [
            "1 -2.5 3e2 0 4 -0.5",
            "1,-2.5,3e2,0,4,-0.5",
            " 1, -2.5 ,3e2\t0 , 4 -0.5 ",
        ] {
            assert_eq!(parse_wrench_line(text, 1), Ok(Some(expected)), "{text}");
        }
        assert_eq!(parse_wrench_line("   ", 1), Ok(None));
        assert_eq!(parse_wrench_line("# Fx Fy Fz", 1), Ok(None));
    }

    #[test]
    fn rejects_malformed_lines_with_reason() {
        let cases = [
            ("1 2 3 4 5", "found 5"),
            ("1 2 3 4 5 6 7", "found 7"),
            ("1 2 x 4 5 6", "'x' is not a number"),
            ("1 2 nan 4 5 6", "not a finite"),
            ("1,,2,3,4,5,6", "empty field 2"),
            ("1,2,3,4,5,6,", "empty field 7"),
        ];
        for (text, reason) in cases {
            let error = parse_wrench_line(text, 7).expect_err(text);
            assert_eq!(error.line, 7);
            assert!(error.to_string().contains(reason), "{text}: {error}");
        }
    }
}
