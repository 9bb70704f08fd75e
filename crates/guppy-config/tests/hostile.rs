//! Hostile params files: alias bombs, NUL bytes and control characters, oversized files,
//! invalid UTF-8 and deep nesting are refused with the file and line, in bounded memory.

use guppy_config::{
    ConfigError, DEFAULT_NODE_NAME, MAX_FILE_BYTES, load_params_file, parse_params_str,
};

/// Counts the bytes this test binary holds, and their high-water mark.
#[global_allocator]
static ALLOCATOR: guppy_alloc_count::CountingAllocator = guppy_alloc_count::CountingAllocator;

/// Guppy's own file, which every hostile variant below starts from.
const GUPPY: &str = include_str!("../../../config/guppy.yaml");

fn parse(text: &str) -> Result<guppy_config::LoadedParams, ConfigError> {
    parse_params_str(text, DEFAULT_NODE_NAME, "hostile.yaml")
}

/// "Billion laughs": ten levels of ten aliases each, 10^10 nodes expanded, ~8 KB of text.
fn alias_bomb() -> String {
    let mut text = String::from("a0: &a0 [\"lol\", \"lol\", \"lol\", \"lol\", \"lol\"]\n");
    for level in 1..=10 {
        let previous = format!("*a{}", level - 1);
        let items = [previous.as_str(); 10].join(", ");
        text.push_str(&format!("a{level}: &a{level} [{items}]\n"));
    }
    text.push_str("control_chassis:\n  ros__parameters:\n    bomb: *a10\n");
    // Pad to the 8 KB with comments: the size is not what is refused.
    while text.len() < 8192 {
        text.push_str("# laughing\n");
    }
    text
}

#[test]
fn alias_bomb_is_refused_in_bounded_memory() {
    let text = alias_bomb();
    assert!(text.len() >= 8192);
    let before = guppy_alloc_count::counts().live_bytes;
    guppy_alloc_count::reset_peak();
    let error = parse(&text).expect_err("alias bomb");
    let peak = guppy_alloc_count::counts()
        .peak_bytes
        .saturating_sub(before);
    assert!(
        matches!(error, ConfigError::AliasExpansion { .. }),
        "{error}"
    );
    let message = error.to_string();
    assert!(message.starts_with("hostile.yaml:"), "{message}");
    assert!(message.contains("aliases expand"), "{message}");
    // Other tests run in parallel and allocate too; 64 MiB is far below what expanding even
    // one level more than the budget would take, and far above what refusing it does.
    assert!(peak < 64 << 20, "peak {peak} bytes");
}

#[test]
fn a_few_aliases_within_the_budget_still_load() {
    let text = GUPPY.replacen("motor_lower_bounds:", "motor_lower_bounds: &lower", 1);
    assert!(text.contains("&lower"), "guppy.yaml layout changed");
    let text = format!("{text}\nother_node:\n  ros__parameters:\n    bounds: *lower\n");
    parse(&text).expect("one anchor and alias load");
}

#[test]
fn nul_byte_in_a_comment_is_refused_with_its_line() {
    let text = format!("{GUPPY}\n# a comment with a NUL \0 here\n    disabled_motors: [4]\n");
    let line = text
        .lines()
        .position(|l| l.contains('\0'))
        .expect("NUL line")
        + 1;
    let error = parse(&text).expect_err("NUL byte");
    match &error {
        ConfigError::ControlCharacter {
            line: reported,
            code: 0,
            ..
        } => assert_eq!(*reported, line),
        other => panic!("expected ControlCharacter, got {other}"),
    }
    assert!(
        error
            .to_string()
            .starts_with(&format!("hostile.yaml:{line}:")),
        "{error}"
    );
}

#[test]
fn escape_and_other_control_characters_are_refused_but_tabs_and_crlf_are_not() {
    let error = parse("# \u{1b}[2J\ncontrol_chassis: {}\n").expect_err("escape");
    assert!(
        matches!(
            error,
            ConfigError::ControlCharacter {
                line: 1,
                code: 0x1b,
                ..
            }
        ),
        "{error}"
    );
    let error = parse("a: 1\nb: \"\u{7f}\"\n").expect_err("DEL");
    assert!(
        matches!(error, ConfigError::ControlCharacter { line: 2, .. }),
        "{error}"
    );
    let crlf = GUPPY.replace('\n', "\r\n");
    parse(&crlf).expect("CRLF line ends load");
    let tabbed = GUPPY.replacen("# ", "#\t", 3);
    parse(&tabbed).expect("tabs in comments load");
}

#[test]
fn oversized_file_is_refused_before_parsing() {
    let dir = std::env::temp_dir().join(format!("guppy-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("big.yaml");
    let mut text = GUPPY.to_owned();
    while text.len() <= MAX_FILE_BYTES {
        text.push_str("# padding padding padding padding padding padding padding padding\n");
    }
    std::fs::write(&path, &text).expect("write");
    let error = load_params_file(&path, DEFAULT_NODE_NAME).expect_err("too large");
    assert!(matches!(error, ConfigError::TooLarge { .. }), "{error}");
    assert!(error.to_string().contains("big.yaml"), "{error}");
    let error = parse(&text).expect_err("too large as text too");
    assert!(matches!(error, ConfigError::TooLarge { .. }), "{error}");
    std::fs::remove_dir_all(&dir).expect("clean up");
}

#[test]
fn invalid_utf8_in_a_file_names_the_line() {
    let dir = std::env::temp_dir().join(format!("guppy-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("latin1.yaml");
    let mut bytes = b"# line 1\n# line 2\n# caf".to_vec();
    bytes.push(0xe9);
    bytes.extend_from_slice(b"\ncontrol_chassis: {}\n");
    std::fs::write(&path, &bytes).expect("write");
    let error = load_params_file(&path, DEFAULT_NODE_NAME).expect_err("latin-1");
    assert!(
        matches!(error, ConfigError::InvalidUtf8 { line: 3, .. }),
        "{error}"
    );
    std::fs::remove_dir_all(&dir).expect("clean up");
}

#[test]
fn deep_nesting_is_refused() {
    // Beyond the parser's own recursion limit: a syntax error, not a stack overflow.
    let text = format!("a: {}{}\n", "[".repeat(10_000), "]".repeat(10_000));
    let error = parse(&text).expect_err("very deep");
    assert!(
        matches!(error, ConfigError::Syntax { line: 1, .. }),
        "{error}"
    );
    // Within it but beyond ours.
    let text = format!("a: {}{}\n", "[".repeat(100), "]".repeat(100));
    let error = parse(&text).expect_err("deep");
    assert!(
        matches!(error, ConfigError::TooDeep { line: 1, .. }),
        "{error}"
    );
}
