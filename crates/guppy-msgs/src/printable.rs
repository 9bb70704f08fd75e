//! Text from outside (topic and frame names from a recording or a peer, file names, parameter
//! values) made safe to print: in a terminal an ESC or OSC sequence would act on the screen,
//! and in a log a newline would forge a line of its own. [`printable`] writes every control
//! character as its Rust escape (`\n`, `\u{1b}`) and leaves everything else, non-ASCII
//! included, as it is.

use std::borrow::Cow;

/// `text` with each control character escaped (`\n`, `\t`, `\u{1b}`, ...); borrowed when there
/// is none.
pub fn printable(text: &str) -> Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_and_the_rest_kept() {
        assert!(matches!(printable("/odometry/filtered"), Cow::Borrowed(_)));
        assert_eq!(printable("été/topic"), "été/topic");
        assert_eq!(printable("a\nb"), "a\\nb");
        assert_eq!(printable("\u{1b}]0;owned\u{7}x"), "\\u{1b}]0;owned\\u{7}x");
        assert_eq!(printable("\u{9b}31m"), "\\u{9b}31m");
    }
}
