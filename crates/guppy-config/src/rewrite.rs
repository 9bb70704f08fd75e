//! A params file with some parameters' values replaced in place: every other byte (the other
//! lines, comments, indentation, list markers, line ends: LF or CRLF) kept as it was
//! (`guppy tune` writes its gains this way).
//!
//! The values are found on the YAML parser's event stream, so a changed parameter may be
//! written `name: value`, `name: [a, b, c]` (on one line or several) or as a block list
//! (`name:` then one `- a` line per item, indented or not, with comments between them). Each
//! plain scalar is replaced by the new value's text; a flow list on one line may change length,
//! a list over several lines may not. If several of the sections that apply to the node set
//! the parameter, the most specific one's value is replaced (that is the value in force). An
//! alias or anchor, a quoted, tagged or block scalar, or a parameter the file does not set is a
//! [`RewriteError`] naming the line and the cause. The rewritten text is read back through
//! [`crate::parse_params_str`] and must give exactly the parameters asked for.

use guppy_control::params::ChassisControllerParams;

use std::collections::HashMap;

use crate::{ConfigError, ParamMap, ParamMapExt, ParamValue, parse_params_str};

mod spans;

use spans::Written;

/// Why a params file could not be rewritten with new values (always the file's layout or
/// content: the input's fault).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RewriteError {
    /// The file itself does not read.
    #[error("{0}")]
    Read(Box<ConfigError>),
    /// No entry of the node's sections sets the parameter.
    #[error(
        "{source_name}: no entry `{name}: ...` in the section of node {node}; values are \
         replaced where the file writes them, so add `{name}: {value}` to that section and run \
         again"
    )]
    NotInFile {
        /// File or source name.
        source_name: String,
        /// The parameter.
        name: String,
        /// The node.
        node: String,
        /// Its current value (params-file syntax), to paste.
        value: String,
    },
    /// The parameter's value cannot be replaced where it is written (an alias or anchor, a
    /// quoted, tagged or block scalar, a list over several lines of another length).
    #[error("{source_name}:{line}: the value of `{name}` cannot be replaced in place: {reason}")]
    NotReplaceable {
        /// File or source name.
        source_name: String,
        /// The parameter.
        name: String,
        /// Line, 1-based.
        line: usize,
        /// The cause.
        reason: String,
    },
    /// The rewritten text does not read back.
    #[error("{source_name}: the rewritten file does not read back: {error}")]
    Reread {
        /// File or source name.
        source_name: String,
        /// Why.
        error: Box<ConfigError>,
    },
    /// The rewritten text reads back to other parameters than asked for.
    #[error(
        "{source_name}: the rewritten file reads back other values than asked for ({names}): \
         its layout sets them elsewhere too"
    )]
    Mismatch {
        /// File or source name.
        source_name: String,
        /// The parameters that differ, comma-separated.
        names: String,
    },
}

/// The rewritten text and what changed.
#[derive(Clone, Debug, PartialEq)]
pub struct Rewritten {
    /// The new file text.
    pub text: String,
    /// Each rewritten parameter with its line (1-based), in file order.
    pub lines: Vec<(String, usize)>,
}

/// `text` (params file `source_name`, node `node_name`) with the value of every parameter
/// whose value in `wanted` differs from the file's replaced by `wanted`'s, in place; read back
/// and checked to equal `wanted`.
pub fn rewrite_params(
    text: &str,
    node_name: &str,
    source_name: &str,
    wanted: &ChassisControllerParams,
) -> Result<Rewritten, RewriteError> {
    let loaded = parse_params_str(text, node_name, source_name)
        .map_err(|e| RewriteError::Read(Box::new(e)))?;
    let (before, after) = (loaded.params.to_param_map(), wanted.to_param_map());
    let found = spans::locate(text, &loaded.node_keys)
        .map_err(|e| RewriteError::Read(Box::new(crate::syntax_error(&e, source_name))))?;
    let (mut edits, mut changed) = plan(text, (&before, &after), &found, (node_name, source_name))?;
    changed.sort_by_key(|(_, line)| *line);
    edits.sort_by_key(|edit| edit.start);
    let text = apply(text, &edits);
    check_reads_back(&text, node_name, source_name, wanted)?;
    Ok(Rewritten {
        text,
        lines: changed,
    })
}

/// Checks that `text` (params file `source_name`, node `node_name`) sets each parameter of
/// `names` in the node's sections where [`rewrite_params`] can replace its value (new values
/// of the same type and length), before any long work that would end in writing them:
/// the errors `rewrite_params` would give for these parameters, found now.
pub fn check_replaceable<'a>(
    text: &str,
    node_name: &str,
    source_name: &str,
    names: impl IntoIterator<Item = &'a str>,
) -> Result<(), RewriteError> {
    let loaded = parse_params_str(text, node_name, source_name)
        .map_err(|e| RewriteError::Read(Box::new(e)))?;
    let found = spans::locate(text, &loaded.node_keys)
        .map_err(|e| RewriteError::Read(Box::new(crate::syntax_error(&e, source_name))))?;
    let current = loaded.params.to_param_map();
    for name in names {
        let Some(entry) = found.get(name) else {
            return Err(RewriteError::NotInFile {
                source_name: source_name.to_owned(),
                name: name.to_owned(),
                node: node_name.to_owned(),
                value: current.get(name).map_or(String::new(), |v| v.to_string()),
            });
        };
        if let Err((line, reason)) = &entry.value {
            return Err(RewriteError::NotReplaceable {
                source_name: source_name.to_owned(),
                name: name.to_owned(),
                line: *line,
                reason: reason.clone(),
            });
        }
    }
    Ok(())
}

/// The edits to make, and each changed parameter with its key's line (1-based).
type Plan = (Vec<Edit>, Vec<(String, usize)>);

/// The edits that give each parameter of `after` that differs from `before` its new value
/// where `found` says `text` writes it, and each such parameter with its key's line.
fn plan(
    text: &str,
    (before, after): (&ParamMap, &ParamMap),
    found: &HashMap<String, spans::Entry>,
    (node_name, source_name): (&str, &str),
) -> Result<Plan, RewriteError> {
    let mut edits = Vec::new();
    let mut changed = Vec::new();
    for (name, value) in after.iter() {
        if before.get(name) == Some(value) {
            continue;
        }
        let entry = found.get(name).ok_or_else(|| RewriteError::NotInFile {
            source_name: source_name.to_owned(),
            name: name.to_owned(),
            node: node_name.to_owned(),
            value: before.get(name).map_or(String::new(), |v| v.to_string()),
        })?;
        let refused = |(line, reason): (usize, String)| RewriteError::NotReplaceable {
            source_name: source_name.to_owned(),
            name: name.to_owned(),
            line,
            reason,
        };
        let written = entry.value.clone().map_err(refused)?;
        edits.extend(edits_for(text, &written, value).map_err(|r| refused((entry.line, r)))?);
        changed.push((name.to_owned(), entry.line));
    }
    Ok((edits, changed))
}

/// One replacement: bytes `start..end` of the file become `text`.
#[derive(Debug)]
struct Edit {
    start: usize,
    end: usize,
    text: String,
}

/// A new value as the file's scalars: one text, or one per list item (with the number it
/// stands for, so that an item already equal to it is left as written).
enum NewValue {
    Scalar(String),
    List(Vec<(String, Option<f64>)>),
}

fn new_value(value: &ParamValue) -> NewValue {
    fn items<T>(values: &[T], text: impl Fn(&T) -> (String, Option<f64>)) -> NewValue {
        NewValue::List(values.iter().map(text).collect())
    }
    match value {
        ParamValue::BoolArray(v) => items(v, |b| (b.to_string(), None)),
        ParamValue::IntegerArray(v) => items(v, |i| (i.to_string(), Some(*i as f64))),
        ParamValue::DoubleArray(v) => items(v, |x| (format!("{x:?}"), Some(*x))),
        ParamValue::StringArray(v) => items(v, |s| (format!("{s:?}"), None)),
        scalar => NewValue::Scalar(scalar.to_string()),
    }
}

/// The edits that write `value` where `written` is, or why it cannot be written there.
fn edits_for(text: &str, written: &Written, value: &ParamValue) -> Result<Vec<Edit>, String> {
    let edit = |span: &spans::Span, new: String| Edit {
        start: span.start,
        end: span.end,
        text: new,
    };
    match (written, new_value(value)) {
        (Written::Scalar(span), NewValue::Scalar(new)) => Ok(vec![edit(span, new)]),
        (Written::List { items, .. }, NewValue::List(new))
            if items.len() == new.len() && !items.is_empty() =>
        {
            Ok(items
                .iter()
                .zip(new)
                .filter(|(span, (_, number))| {
                    let old = text[span.start..span.end].parse::<f64>().ok();
                    number.is_none() || old != *number
                })
                .map(|(span, (new, _))| edit(span, new))
                .collect())
        }
        (
            Written::List {
                one_line: Some((start, end)),
                ..
            },
            NewValue::List(_),
        ) => Ok(vec![Edit {
            start: *start,
            end: *end,
            text: value.to_string(),
        }]),
        (Written::List { items, .. }, NewValue::List(new)) => Err(format!(
            "it is a list of {} items over several lines and the new value has {}: its items \
             are replaced one by one, so write it as `[a, b, ...]` on one line",
            items.len(),
            new.len()
        )),
        (Written::List { .. }, NewValue::Scalar(_)) => {
            Err("it is a list and the new value is not".to_owned())
        }
        (Written::Scalar(_), NewValue::List(_)) => {
            Err("it is a scalar and the new value is a list".to_owned())
        }
    }
}

/// `text` with `edits` (sorted, not overlapping) made; after the last edit on a line, a
/// comment that follows keeps its column when the new text leaves room.
fn apply(text: &str, edits: &[Edit]) -> String {
    let mut out = String::with_capacity(text.len() + 64);
    let mut at = 0;
    for (k, edit) in edits.iter().enumerate() {
        if edit.start < at {
            // Overlapping edits cannot come from distinct scalars; should they ever, the
            // read-back check reports the parameters that did not take their value.
            continue;
        }
        out.push_str(&text[at..edit.start]);
        out.push_str(&edit.text);
        at = edit.end;
        let last_on_line = edits.get(k + 1).is_none_or(|next| {
            text.get(edit.end..next.start)
                .is_none_or(|gap| gap.contains(['\n', '\r']))
        });
        if last_on_line {
            at = realign_comment(text, at, &mut out);
        }
    }
    out.push_str(&text[at..]);
    out
}

/// At `at`, just after a line's last replaced value in `text`: when a `#` comment follows on
/// that line (a `#` after a blank, with no quote before it that could hold one), writes what
/// comes before it (other items, `]`, `,`) to `out` with the blanks before the comment set so
/// that it stays at its column (at least one blank, and two if there were two or more) and
/// returns the comment's offset, from where copying goes on; else `at`.
fn realign_comment(text: &str, at: usize, out: &mut String) -> usize {
    let line_end = text[at..].find(['\n', '\r']).map_or(text.len(), |k| at + k);
    let rest = &text[at..line_end];
    let Some(hash) = rest.find('#') else {
        return at;
    };
    let code = rest[..hash].trim_end_matches([' ', '\t']);
    let gap = hash - code.len();
    if gap == 0 || code.contains(['"', '\'']) {
        return at;
    }
    let line_start = text[..at].rfind(['\n', '\r']).map_or(0, |k| k + 1);
    let column = text[line_start..at + hash].chars().count();
    out.push_str(code);
    let out_line_start = out.rfind(['\n', '\r']).map_or(0, |k| k + 1);
    let now = out[out_line_start..].chars().count();
    let pad = column.saturating_sub(now).max(gap.min(2)).max(1);
    if pad == gap {
        out.push_str(&rest[code.len()..hash]);
    } else {
        out.extend(std::iter::repeat_n(' ', pad));
    }
    at + hash
}

fn check_reads_back(
    text: &str,
    node_name: &str,
    source_name: &str,
    wanted: &ChassisControllerParams,
) -> Result<(), RewriteError> {
    let back =
        parse_params_str(text, node_name, source_name).map_err(|error| RewriteError::Reread {
            source_name: source_name.to_owned(),
            error: Box::new(error),
        })?;
    if back.params == *wanted {
        return Ok(());
    }
    let (got, asked) = (back.params.to_param_map(), wanted.to_param_map());
    let differ: Vec<&str> = asked
        .iter()
        .filter(|(name, value)| got.get(name) != Some(value))
        .map(|(name, _)| name)
        .collect();
    Err(RewriteError::Mismatch {
        source_name: source_name.to_owned(),
        names: differ.join(", "),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> (String, ChassisControllerParams) {
        let vehicle = crate::Vehicle::Guppy;
        let params = vehicle.params().expect("shipped params").params;
        (vehicle.params_text().to_owned(), params)
    }

    #[test]
    fn only_the_changed_lines_change_and_the_file_reads_back() {
        let (text, mut wanted) = shipped();
        wanted.pid_gains_vel_linear.p = 75.0;
        wanted.pose_integral_limit[5] = 12.5;
        let out = rewrite_params(&text, "control_chassis", "guppy.yaml", &wanted).expect("ok");
        let (old, new): (Vec<&str>, Vec<&str>) =
            (text.lines().collect(), out.text.lines().collect());
        assert_eq!(old.len(), new.len());
        let differing: Vec<usize> = (0..old.len()).filter(|&k| old[k] != new[k]).collect();
        let lines: Vec<usize> = out.lines.iter().map(|(_, l)| l - 1).collect();
        assert_eq!(differing, lines);
        let names: Vec<&str> = out.lines.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["pid_gains_vel_linear", "pose_integral_limit"]);
        let (i, d) = (wanted.pid_gains_vel_linear.i, wanted.pid_gains_vel_linear.d);
        let expected = format!("pid_gains_vel_linear: [75.0, {i:?}, {d:?}]");
        assert!(new[lines[0]].contains(&expected), "{}", new[lines[0]]);
        assert!(new[lines[0]].ends_with("# N per m/s of body velocity error"));
    }

    #[test]
    fn a_parameter_the_file_does_not_set_is_named() {
        let (text, mut wanted) = shipped();
        let without: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("pose_integral_limit:"))
            .map(|l| format!("{l}\n"))
            .collect();
        wanted.pose_integral_limit = guppy_control::params::DEFAULT_INTEGRAL_LIMIT.into();
        wanted.pose_integral_limit[0] = 99.0;
        let error =
            rewrite_params(&without, "control_chassis", "g.yaml", &wanted).expect_err("refused");
        assert!(
            matches!(&error, RewriteError::NotInFile { name, .. } if name == "pose_integral_limit"),
            "{error}"
        );
    }

    #[test]
    fn the_most_specific_section_is_rewritten() {
        let (text, mut wanted) = shipped();
        let text =
            format!("/**:\n  ros__parameters:\n    pid_gains_vel_linear: [1.0, 2.0, 3.0]\n{text}");
        wanted.pid_gains_vel_linear.p = 75.0;
        let out = rewrite_params(&text, "control_chassis", "g.yaml", &wanted).expect("ok");
        assert!(
            out.text.starts_with(
                "/**:\n  ros__parameters:\n    pid_gains_vel_linear: [1.0, 2.0, 3.0]\n"
            )
        );
        assert_eq!(out.lines.len(), 1);
        assert!(out.lines[0].1 > 3);
    }

    fn rewrite(text: &str, wanted: &ChassisControllerParams) -> Result<Rewritten, RewriteError> {
        rewrite_params(text, "control_chassis", "g.yaml", wanted)
    }

    /// The line of `text` that sets `name` (`name:` at its start, after blanks).
    fn line_of<'a>(text: &'a str, name: &str) -> &'a str {
        text.lines()
            .find(|l| l.trim_start().starts_with(&format!("{name}:")))
            .expect("the parameter's line")
    }

    /// The lines of `old` and `new` that differ (the files have as many lines).
    fn differing(old: &str, new: &str) -> Vec<(String, String)> {
        let (old, new): (Vec<&str>, Vec<&str>) =
            (old.split('\n').collect(), new.split('\n').collect());
        assert_eq!(old.len(), new.len(), "as many lines");
        old.iter()
            .zip(&new)
            .filter(|(a, b)| a != b)
            .map(|(a, b)| ((*a).to_owned(), (*b).to_owned()))
            .collect()
    }

    /// `text` with every one-line flow list of the node's parameters (`    name: [a, b]  # c`)
    /// written as a block list, as PyYAML's default dump writes it: the items at the key's
    /// indentation + `indent`, the comment kept on the key's line.
    fn to_block(text: &str, indent: usize) -> String {
        let mut out = String::new();
        for line in text.split_inclusive('\n') {
            let body = line.trim_end_matches(['\n', '\r']);
            let ending = &line[body.len()..];
            let lead = body.len() - body.trim_start().len();
            let Some((key, rest)) = body.split_once(": [") else {
                out.push_str(line);
                continue;
            };
            let Some((items, comment)) = rest.split_once(']') else {
                out.push_str(line);
                continue;
            };
            if lead == 0 || items.trim().is_empty() {
                out.push_str(line);
                continue;
            }
            out.push_str(&format!("{key}:{comment}{ending}"));
            for item in items.split(',') {
                let pad = " ".repeat(lead + indent);
                out.push_str(&format!("{pad}- {}{ending}", item.trim()));
            }
        }
        out
    }

    #[test]
    fn a_value_is_replaced_and_its_comment_keeps_its_column() {
        let (text, mut wanted) = shipped();
        let old = line_of(&text, "pid_gains_vel_linear");
        assert_eq!(
            old,
            "    pid_gains_vel_linear: [400.0, 900.0, 50.0]   # N per m/s of body velocity error"
        );
        wanted.pid_gains_vel_linear.p = 75.0;
        let out = rewrite(&text, &wanted).expect("rewritten");
        assert_eq!(
            line_of(&out.text, "pid_gains_vel_linear"),
            "    pid_gains_vel_linear: [75.0, 900.0, 50.0]    # N per m/s of body velocity error"
        );
        wanted.pid_gains_vel_linear.p = 1234.5;
        wanted.pid_gains_vel_linear.i = 4567.8;
        wanted.pid_gains_vel_linear.d = 40.25;
        let out = rewrite(&text, &wanted).expect("rewritten");
        assert_eq!(
            line_of(&out.text, "pid_gains_vel_linear"),
            "    pid_gains_vel_linear: [1234.5, 4567.8, 40.25]  # N per m/s of body velocity error"
        );
        wanted.thrust_regularization = 0.25;
        let out = rewrite(&text, &wanted).expect("rewritten");
        assert_eq!(
            line_of(&out.text, "thrust_regularization"),
            "    thrust_regularization: 0.25"
        );
    }

    #[test]
    fn block_lists_are_rewritten_item_by_item_indented_or_not() {
        for indent in [2, 0] {
            let (text, mut wanted) = shipped();
            let text = to_block(&text, indent);
            assert!(
                text.contains("    pid_gains_vel_linear:   # N per m/s"),
                "{text}"
            );
            let pad = " ".repeat(4 + indent);
            assert!(
                text.contains(&format!("\n{pad}- 400.0\n{pad}- 900.0\n")),
                "{text}"
            );
            wanted.pid_gains_vel_linear.p = 75.0;
            wanted.pose_integral_limit[5] = 12.5;
            let out = rewrite(&text, &wanted).expect("rewritten");
            assert_eq!(
                differing(&text, &out.text),
                [
                    (format!("{pad}- 400.0"), format!("{pad}- 75.0")),
                    (format!("{pad}- 20.0"), format!("{pad}- 12.5")),
                ]
            );
            let names: Vec<&str> = out.lines.iter().map(|(n, _)| n.as_str()).collect();
            assert_eq!(names, ["pid_gains_vel_linear", "pose_integral_limit"]);
            let key_line = out.lines[0].1;
            assert!(
                text.split('\n')
                    .nth(key_line - 1)
                    .is_some_and(|l| l.starts_with("    pid_gains_vel_linear:")),
                "line {key_line} is the key's"
            );
            let back = parse_params_str(&out.text, "control_chassis", "g").expect("reads");
            assert_eq!(back.params, wanted);
        }
    }

    #[test]
    fn comments_and_blank_lines_between_items_are_kept() {
        let (text, mut wanted) = shipped();
        let old = line_of(&text, "pid_gains_vel_angular").to_owned();
        let block = "    pid_gains_vel_angular:\n      # P, N m per rad/s\n      - 8.0   # a comment\n\n      # I\n      -    12.0\n      - 1.0";
        let text = text.replace(&old, block);
        wanted.pid_gains_vel_angular.p = 6.5;
        wanted.pid_gains_vel_angular.i = 100.0;
        let out = rewrite(&text, &wanted).expect("rewritten");
        let expected = "    pid_gains_vel_angular:\n      # P, N m per rad/s\n      - 6.5   # a comment\n\n      # I\n      -    100.0\n      - 1.0";
        assert_eq!(out.text, text.replace(block, expected));
    }

    #[test]
    fn a_flow_list_over_several_lines_is_rewritten_item_by_item() {
        let (text, mut wanted) = shipped();
        let old = "    motor_lower_bounds: [-49.382, -49.382, -49.382, -49.382,\n                         -49.382, -49.382, -49.382, -49.382]";
        assert!(text.contains(old));
        wanted.motor_lower_bounds[7] = -40.0;
        let out = rewrite(&text, &wanted).expect("rewritten");
        let new = "    motor_lower_bounds: [-49.382, -49.382, -49.382, -49.382,\n                         -49.382, -49.382, -49.382, -40.0]";
        assert_eq!(out.text, text.replace(old, new));
    }

    #[test]
    fn crlf_files_keep_their_line_ends() {
        for indent in [None, Some(2), Some(0)] {
            let (lf, mut wanted) = shipped();
            let lf = indent.map_or(lf.clone(), |k| to_block(&lf, k));
            // Non-ASCII text before the values: the parser's marks count characters.
            let lf = format!("# µ°, ±: not ASCII\n{lf}");
            let crlf = lf.replace('\n', "\r\n");
            wanted.pid_gains_vel_linear.p = 75.0;
            wanted.pose_integral_limit[5] = 12.5;
            wanted.thrust_regularization = 0.25;
            wanted.motor_upper_bounds[0] = 60.0;
            let from_lf = rewrite(&lf, &wanted).expect("LF rewritten");
            let from_crlf = rewrite(&crlf, &wanted).expect("CRLF rewritten");
            assert_eq!(from_crlf.text, from_lf.text.replace('\n', "\r\n"));
            assert_eq!(from_crlf.lines, from_lf.lines);
            assert_eq!(differing(&lf, &from_lf.text).len(), 4);
        }
    }

    #[test]
    fn a_one_line_list_may_change_length_a_block_list_may_not() {
        let (text, mut wanted) = shipped();
        wanted.disabled_motors = vec![2, 5];
        let out = rewrite(&text, &wanted).expect("rewritten");
        assert_eq!(
            line_of(&out.text, "disabled_motors"),
            "    disabled_motors: [2, 5]"
        );
        let block = text.replace("    disabled_motors: []", "    disabled_motors:\n      - 2");
        let error = rewrite(&block, &wanted).expect_err("refused");
        let line = block
            .split('\n')
            .position(|l| l == "    disabled_motors:")
            .expect("key")
            + 1;
        assert!(
            matches!(&error, RewriteError::NotReplaceable { name, line: l, .. }
                if name == "disabled_motors" && *l == line),
            "{error:?}"
        );
        let message = error.to_string();
        assert!(
            message.contains("a list of 1 items over several lines and the new value has 2"),
            "{message}"
        );
        wanted.disabled_motors = vec![5];
        let out = rewrite(&block, &wanted).expect("same length");
        assert_eq!(out.text, block.replace("      - 2", "      - 5"));
    }

    #[test]
    fn a_list_of_lists_is_refused_by_the_reader() {
        let (text, mut wanted) = shipped();
        let old = line_of(&text, "pid_gains_vel_angular").to_owned();
        let text = text.replace(
            &old,
            "    pid_gains_vel_angular:\n      - [8.0, 12.0]\n      - [1.0]",
        );
        wanted.pid_gains_vel_angular.p = 6.5;
        let error = rewrite(&text, &wanted).expect_err("refused");
        assert!(matches!(error, RewriteError::Read(_)), "{error:?}");
        assert!(error.to_string().contains("must be flat"), "{error}");
    }

    #[test]
    fn aliases_and_anchors_are_refused_with_their_line_and_cause() {
        let (text, mut wanted) = shipped();
        let shared = "other:\n  ros__parameters:\n    pl: &pl [500.0, 300.0, 0.0]\n";
        let old = line_of(&text, "pid_gains_pose_linear").to_owned();
        let aliased = format!(
            "{shared}{}",
            text.replace(&old, "    pid_gains_pose_linear: *pl")
        );
        let line = aliased
            .split('\n')
            .position(|l| l.ends_with("*pl"))
            .expect("alias")
            + 1;
        wanted.pid_gains_pose_linear.p = 400.0;
        let error = rewrite(&aliased, &wanted).expect_err("refused");
        let message = error.to_string();
        assert!(
            message.starts_with(&format!(
                "g.yaml:{line}: the value of `pid_gains_pose_linear`"
            )),
            "{message}"
        );
        assert!(message.contains("it is an alias"), "{message}");

        let anchored = format!(
            "{}other:\n  ros__parameters:\n    copy: *pl\n",
            text.replace(&old, "    pid_gains_pose_linear: &pl [500.0, 300.0, 0.0]")
        );
        let error = rewrite(&anchored, &wanted).expect_err("refused");
        assert!(error.to_string().contains("it has an anchor"), "{error}");
        // Parameters that do not change may be written any way.
        wanted.pid_gains_pose_linear.p = 500.0;
        wanted.thrust_regularization = 0.2;
        assert!(rewrite(&anchored, &wanted).is_ok());
        assert!(rewrite(&aliased, &wanted).is_ok());
    }

    #[test]
    fn a_tagged_scalar_is_refused_and_a_block_scalar_is_not_a_number() {
        let (text, mut wanted) = shipped();
        wanted.thrust_regularization = 0.2;
        let with = |value: &str| {
            let line = format!("    thrust_regularization: {value}");
            rewrite(
                &text.replace("    thrust_regularization: 0.1", &line),
                &wanted,
            )
        };
        match with("!!float 0.1") {
            Err(RewriteError::NotReplaceable { reason, .. }) => {
                assert!(reason.contains("it has a tag"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        // A block scalar is a string, which the reader refuses for a number.
        assert!(matches!(with("|-\n      0.1"), Err(RewriteError::Read(_))));
    }

    #[test]
    fn the_parameters_to_change_are_checked_before_any_change() {
        let (text, _) = shipped();
        let names = [
            "pid_gains_vel_linear",
            "pose_integral_limit",
            "hold_capture_speed",
        ];
        let check = |text: &str| check_replaceable(text, "control_chassis", "g.yaml", names);
        assert!(check(&text).is_ok());
        assert!(check(&to_block(&text, 2).replace('\n', "\r\n")).is_ok());
        let old = line_of(&text, "pose_integral_limit").to_owned();
        let shared = "other:\n  ros__parameters:\n    l: &l [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n";
        let aliased = format!(
            "{shared}{}",
            text.replace(&old, "    pose_integral_limit: *l")
        );
        let alias_line = aliased
            .split('\n')
            .position(|l| l.ends_with(": *l"))
            .expect("alias")
            + 1;
        let error = check(&aliased).expect_err("an alias");
        assert!(
            matches!(&error, RewriteError::NotReplaceable { name, line, .. }
                if name == "pose_integral_limit" && *line == alias_line),
            "{error:?}"
        );
        let without = text.replace(&format!("{old}\n"), "");
        let error = check(&without).expect_err("not set");
        assert!(
            matches!(&error, RewriteError::NotInFile { name, value, .. }
                if name == "pose_integral_limit" && value.starts_with('[')),
            "{error:?}"
        );
    }
}
