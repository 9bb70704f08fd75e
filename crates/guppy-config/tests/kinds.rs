//! Every reading error has a kind that says what went wrong, and every kind of a params file
//! error is the input's fault (what `guppy` turns into exit status 2).

use guppy_config::lines::{LineErrorKind, Lines, parse_numbers};
use guppy_config::{
    ConfigErrorKind, DEFAULT_NODE_NAME, ParamReadErrorKind, Vehicle, load_params_file,
    parse_params_str,
};

fn kind_of(text: &str) -> ConfigErrorKind {
    match parse_params_str(text, DEFAULT_NODE_NAME, "kinds.yaml") {
        Ok(_) => panic!("{text:?} should be refused"),
        Err(error) => error.kind(),
    }
}

/// The shipped Guppy file with `from` replaced by `to` (once).
fn guppy_with(from: &str, to: &str) -> String {
    let text = Vehicle::Guppy.params_text();
    assert!(text.contains(from), "guppy.yaml has {from:?}");
    text.replacen(from, to, 1)
}

#[test]
fn config_errors_have_the_kind_of_what_is_wrong() {
    let missing = std::path::Path::new("/nonexistent/params.yaml");
    let read = load_params_file(missing, DEFAULT_NODE_NAME).expect_err("no such file");
    assert_eq!(read.kind(), ConfigErrorKind::Read);
    assert_eq!(kind_of("a: 1\u{0}\n"), ConfigErrorKind::Text);
    assert_eq!(kind_of("a: [1, 2\n"), ConfigErrorKind::Yaml);
    assert_eq!(
        kind_of("other_node:\n  ros__parameters: {}\n"),
        ConfigErrorKind::Node
    );
    let geometry = guppy_with("motor_positions:", "motor_positions_x:");
    assert_eq!(
        kind_of(&geometry),
        ConfigErrorKind::Params(ParamReadErrorKind::Geometry)
    );
    let wrong_type = guppy_with("robot_mass:", "robot_mass: \"heavy\"\n    unused_mass:");
    assert_eq!(
        kind_of(&wrong_type),
        ConfigErrorKind::Params(ParamReadErrorKind::WrongType)
    );
    let invalid = guppy_with("robot_mass:", "robot_mass: -1.0\n    unused_mass:");
    assert_eq!(
        kind_of(&invalid),
        ConfigErrorKind::Params(ParamReadErrorKind::Invalid)
    );
    for kind in [
        ConfigErrorKind::Read,
        ConfigErrorKind::Text,
        ConfigErrorKind::Yaml,
        ConfigErrorKind::Node,
        ConfigErrorKind::Params(ParamReadErrorKind::Missing),
    ] {
        assert!(kind.is_input(), "{kind:?}");
    }
}

#[test]
fn line_errors_blame_the_input_unless_reading_failed() {
    let mut long = vec![b'1'; guppy_config::lines::MAX_LINE_BYTES + 1];
    long.push(b'\n');
    let kinds: Vec<LineErrorKind> = [&long[..], b"\xff\n", b""]
        .into_iter()
        .filter_map(|bytes| Lines::new(bytes).find_map(Result::err))
        .map(|error| error.kind())
        .collect();
    assert_eq!(kinds, [LineErrorKind::TooLong, LineErrorKind::InvalidUtf8]);
    let invalid = parse_numbers("1 x", 3).expect_err("x").kind();
    assert_eq!(invalid, LineErrorKind::Invalid);
    for kind in [invalid, LineErrorKind::TooLong, LineErrorKind::InvalidUtf8] {
        assert!(kind.is_input(), "{kind:?}");
    }
    assert!(
        !LineErrorKind::Read.is_input(),
        "a failing disk is not the input's fault"
    );
}
