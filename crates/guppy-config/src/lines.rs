//! Line-oriented inputs (`guppy alloc` wrenches, `guppy replay` JSON lines, `guppy sim
//! --open-loop` force rows): one reader with one rule for every one of them.
//!
//! ## The rule
//! - Lines end at `\n`; a `\r` before it is dropped.
//! - A line holding only whitespace, or whose first non-whitespace character is `#`, is
//!   skipped (a comment). There are no trailing comments: `#` later in a line is part of it.
//! - A line longer than [`MAX_LINE_BYTES`] is an error naming its number, found after reading
//!   at most that many bytes of it (a 2 GB line without a newline is refused, not buffered).
//! - A line that is not UTF-8 is an error naming its number.
//! - Line numbers count every line, skipped ones included, from 1.
//!
//! Error messages quote at most [`MAX_QUOTE_CHARS`] characters of a bad token ([`quote`]).

use std::io::{self, BufRead, Read};

/// The longest line accepted, bytes (1 MiB; a wrench line is under 200 bytes).
pub const MAX_LINE_BYTES: usize = 1 << 20;
/// The most characters of a bad token an error message repeats.
pub const MAX_QUOTE_CHARS: usize = 100;

/// Why a line could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LineError {
    /// The line is longer than [`MAX_LINE_BYTES`].
    #[error("line {line}: longer than {limit} bytes")]
    TooLong {
        /// Line number, 1-based.
        line: usize,
        /// The cap, bytes.
        limit: usize,
    },
    /// The line is not UTF-8.
    #[error("line {line}: not valid UTF-8")]
    InvalidUtf8 {
        /// Line number, 1-based.
        line: usize,
    },
    /// Reading failed.
    #[error("line {line}: cannot read: {error}")]
    Read {
        /// Line number, 1-based.
        line: usize,
        /// The operating system's error.
        error: io::Error,
    },
    /// The line was read but its content is wrong.
    #[error("line {line}: {reason}")]
    Invalid {
        /// Line number, 1-based.
        line: usize,
        /// What is wrong (bad tokens quoted with [`quote`]).
        reason: String,
    },
}

impl LineError {
    /// The 1-based number of the line at fault.
    pub fn line(&self) -> usize {
        match self {
            Self::TooLong { line, .. }
            | Self::InvalidUtf8 { line }
            | Self::Read { line, .. }
            | Self::Invalid { line, .. } => *line,
        }
    }
}

/// What kind of [`LineError`]: what callers branch on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineErrorKind {
    /// Longer than [`MAX_LINE_BYTES`].
    TooLong,
    /// Not UTF-8.
    InvalidUtf8,
    /// Reading failed (the operating system's error, not the input's content).
    Read,
    /// The content is wrong.
    Invalid,
}

impl LineErrorKind {
    /// Whether the input itself is at fault: every kind but [`LineErrorKind::Read`].
    pub fn is_input(self) -> bool {
        self != Self::Read
    }
}

impl LineError {
    /// Its kind.
    pub fn kind(&self) -> LineErrorKind {
        match self {
            Self::TooLong { .. } => LineErrorKind::TooLong,
            Self::InvalidUtf8 { .. } => LineErrorKind::InvalidUtf8,
            Self::Read { .. } => LineErrorKind::Read,
            Self::Invalid { .. } => LineErrorKind::Invalid,
        }
    }

    /// What is wrong, without the line number (for errors that carry the line separately).
    pub fn reason(&self) -> String {
        match self {
            Self::TooLong { limit, .. } => format!("longer than {limit} bytes"),
            Self::InvalidUtf8 { .. } => "not valid UTF-8".to_owned(),
            Self::Read { error, .. } => format!("cannot read: {error}"),
            Self::Invalid { reason, .. } => reason.clone(),
        }
    }
}

/// The content lines (not blank, not comments) of a reader, each with its 1-based number.
/// Iteration stops after the first error.
pub struct Lines<R> {
    reader: R,
    number: usize,
    buffer: Vec<u8>,
    done: bool,
}

impl<R: BufRead> Lines<R> {
    /// Lines of `reader` (a `&[u8]` reads a string already in memory).
    pub fn new(reader: R) -> Self {
        Self {
            reader,
            number: 0,
            buffer: Vec::new(),
            done: false,
        }
    }

    /// The next line, skipped or not: `None` at the end.
    fn next_raw(&mut self) -> Option<Result<String, LineError>> {
        self.buffer.clear();
        self.number += 1;
        let line = self.number;
        // One byte more than the cap (for the newline) bounds what one line can make us hold.
        let limit = MAX_LINE_BYTES as u64 + 1;
        match (&mut self.reader)
            .take(limit)
            .read_until(b'\n', &mut self.buffer)
        {
            Ok(0) => return None,
            Ok(_) => {}
            Err(error) => return Some(Err(LineError::Read { line, error })),
        }
        if self.buffer.last() == Some(&b'\n') {
            self.buffer.pop();
        } else if self.buffer.len() > MAX_LINE_BYTES {
            return Some(Err(LineError::TooLong {
                line,
                limit: MAX_LINE_BYTES,
            }));
        }
        if self.buffer.last() == Some(&b'\r') {
            self.buffer.pop();
        }
        let bytes = std::mem::take(&mut self.buffer);
        Some(String::from_utf8(bytes).map_err(|_| LineError::InvalidUtf8 { line }))
    }
}

impl<R: BufRead> Iterator for Lines<R> {
    type Item = Result<(usize, String), LineError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            let text = match self.next_raw()? {
                Ok(text) => text,
                Err(error) => {
                    self.done = true;
                    return Some(Err(error));
                }
            };
            if !is_skipped(&text) {
                return Some(Ok((self.number, text)));
            }
        }
        None
    }
}

/// Whether a line is skipped: blank, or a comment (first non-whitespace character `#`).
pub fn is_skipped(text: &str) -> bool {
    let trimmed = text.trim_start();
    trimmed.is_empty() || trimmed.starts_with('#')
}

/// `token` in single quotes, cut to [`MAX_QUOTE_CHARS`] characters (with the full length said)
/// so that an error message never repeats a huge token.
pub fn quote(token: &str) -> String {
    let count = token.chars().count();
    if count <= MAX_QUOTE_CHARS {
        return format!("'{token}'");
    }
    let head: String = token.chars().take(MAX_QUOTE_CHARS).collect();
    format!("'{head}...' ({count} characters)")
}

/// `message` cut to `2 * MAX_QUOTE_CHARS` characters, for messages from other parsers (JSON)
/// that may quote a whole bad token.
pub fn shorten(message: &str) -> String {
    let limit = 2 * MAX_QUOTE_CHARS;
    if message.chars().count() <= limit {
        return message.to_owned();
    }
    let head: String = message.chars().take(limit).collect();
    format!("{head}... (message cut)")
}

/// The numbers of a line, separated by commas and/or whitespace. An empty field (two commas in
/// a row, a leading or trailing comma) is an error, as are a token that is not a number and a
/// number that is not finite. `line` numbers the errors.
pub fn parse_numbers(text: &str, line: usize) -> Result<Vec<f64>, LineError> {
    let invalid = |reason: String| LineError::Invalid { line, reason };
    let mut values = Vec::new();
    for (field_index, field) in text.split(',').enumerate() {
        let mut tokens = field.split_whitespace().peekable();
        if tokens.peek().is_none() {
            return Err(invalid(format!(
                "empty field {} (two commas in a row, or a comma at an end)",
                field_index + 1
            )));
        }
        for token in tokens {
            let value: f64 = token
                .parse()
                .map_err(|_| invalid(format!("{} is not a number", quote(token))))?;
            if !value.is_finite() {
                return Err(invalid(format!("{} is not a finite number", quote(token))));
            }
            values.push(value);
        }
    }
    Ok(values)
}

/// [`parse_numbers`], requiring exactly `count` of them; `what` names them in the error
/// (e.g. `Fx Fy Fz Tx Ty Tz`).
pub fn parse_exact(
    text: &str,
    line: usize,
    count: usize,
    what: &str,
) -> Result<Vec<f64>, LineError> {
    let values = parse_numbers(text, line)?;
    if values.len() != count {
        return Err(LineError::Invalid {
            line,
            reason: format!("expected {count} numbers ({what}), found {}", values.len()),
        });
    }
    Ok(values)
}

/// One wrench line: six numbers `Fx Fy Fz Tx Ty Tz` (N, N m, body FLU) separated by commas
/// and/or whitespace (`guppy alloc`'s stdin, `guppy bench alloc --input`).
pub fn parse_wrench(text: &str, line: usize) -> Result<nalgebra::Vector6<f64>, LineError> {
    parse_exact(text, line, 6, "Fx Fy Fz Tx Ty Tz")
        .map(|v| nalgebra::Vector6::from_column_slice(&v))
}

/// Every wrench line of `reader` ([`parse_wrench`]), in order; the first bad line's error.
pub fn read_wrenches(reader: impl BufRead) -> Result<Vec<nalgebra::Vector6<f64>>, LineError> {
    Lines::new(reader)
        .map(|item| item.and_then(|(line, text)| parse_wrench(&text, line)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(text: &[u8]) -> Vec<Result<(usize, String), LineError>> {
        Lines::new(text).collect()
    }

    #[test]
    fn skips_blank_and_comment_lines_and_numbers_every_line() {
        let lines: Vec<_> = all(b"# head\n\n  \t\n1 2\r\n  # x\n3 # not a comment\n")
            .into_iter()
            .map(|r| r.expect("ok"))
            .collect();
        assert_eq!(
            lines,
            [(4, "1 2".to_owned()), (6, "3 # not a comment".to_owned())]
        );
    }

    #[test]
    fn last_line_without_newline_is_read() {
        let lines: Vec<_> = all(b"1\n2").into_iter().map(|r| r.expect("ok").0).collect();
        assert_eq!(lines, [1, 2]);
    }

    #[test]
    fn a_line_over_the_cap_is_refused_with_its_number() {
        let mut text = b"1\n".to_vec();
        text.extend(std::iter::repeat_n(b'7', MAX_LINE_BYTES + 10));
        let results = all(&text);
        assert_eq!(results.len(), 2);
        let error = results[1].as_ref().expect_err("too long");
        assert!(
            matches!(error, LineError::TooLong { line: 2, .. }),
            "{error}"
        );
    }

    #[test]
    fn a_line_exactly_at_the_cap_is_accepted() {
        let mut text = vec![b'7'; MAX_LINE_BYTES];
        text.push(b'\n');
        let results = all(&text);
        assert_eq!(results.len(), 1);
        assert_eq!(
            results[0].as_ref().expect("at the cap").1.len(),
            MAX_LINE_BYTES
        );
    }

    #[test]
    fn invalid_utf8_names_the_line_and_stops() {
        let results = all(b"1\n\xff\xfe\n2\n");
        assert_eq!(results.len(), 2);
        let error = results[1].as_ref().expect_err("not UTF-8");
        assert!(
            matches!(error, LineError::InvalidUtf8 { line: 2 }),
            "{error}"
        );
    }

    #[test]
    fn numbers_by_commas_and_whitespace() {
        let expected = vec![1.0, -2.5, 300.0, 0.0, 4.0, -0.5];
        for text in [
            "1 -2.5 3e2 0 4 -0.5",
            "1,-2.5,3e2,0,4,-0.5",
            " 1, -2.5 ,3e2\t0 , 4 -0.5 ",
        ] {
            assert_eq!(parse_numbers(text, 1).expect(text), expected, "{text}");
        }
    }

    #[test]
    fn bad_numbers_are_named_and_quoted_briefly() {
        for (text, reason) in [
            ("1 2 x", "'x' is not a number"),
            ("1 nan", "'nan' is not a finite"),
            ("1,,2", "empty field 2"),
            ("1,2,", "empty field 3"),
        ] {
            let error = parse_numbers(text, 7).expect_err(text);
            assert_eq!(error.line(), 7);
            assert!(error.to_string().contains(reason), "{text}: {error}");
        }
        let huge = "x".repeat(100_000);
        let message = parse_numbers(&huge, 3).expect_err("huge").to_string();
        assert!(message.len() < 200, "{message}");
        assert!(message.contains("100000 characters"), "{message}");
    }

    #[test]
    fn wrench_files_read_every_line_or_name_the_bad_one() {
        let wrenches = read_wrenches(&b"# Fx Fy Fz Tx Ty Tz\n1 2 3 4 5 6\n\n0,0,-1,0,0,0.5\n"[..])
            .expect("two wrenches");
        assert_eq!(wrenches.len(), 2);
        assert_eq!(wrenches[1][2], -1.0);
        assert_eq!(wrenches[1][5], 0.5);
        let error = read_wrenches(&b"1 2 3 4 5 6\n1 2 3\n"[..]).expect_err("short line");
        assert_eq!(error.line(), 2);
        assert!(error.to_string().contains("expected 6 numbers"), "{error}");
    }

    #[test]
    fn exact_count() {
        let error = parse_exact("1 2 3", 2, 6, "Fx Fy Fz Tx Ty Tz").expect_err("3 of 6");
        assert!(error.to_string().contains("expected 6 numbers"), "{error}");
        assert_eq!(parse_exact("1 2", 2, 2, "a b").expect("2 of 2"), [1.0, 2.0]);
    }
}
