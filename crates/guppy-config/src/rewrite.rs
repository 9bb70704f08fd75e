//! A params file with some parameters' values replaced, line by line: every other line, and
//! every comment, kept as it was (`guppy tune` writes its gains this way).
//!
//! Each changed parameter must be set on one line of the node's section, `name: value` or
//! `name: [a, b, c]`, optionally followed by a comment; if several of the sections that apply
//! to the node set it, the most specific one's line is rewritten (that is the value in force).
//! The rewritten text is read back through [`crate::parse_params_str`] and must give exactly
//! the parameters asked for; anything else is a [`RewriteError`].

use guppy_control::params::ChassisControllerParams;

use crate::{ConfigError, ParamMapExt, parse_params_str};

/// Why a params file could not be rewritten with new values (always the file's layout or
/// content: the input's fault).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RewriteError {
    /// The file itself does not read.
    #[error("{0}")]
    Read(Box<ConfigError>),
    /// No line of the node's sections sets the parameter.
    #[error(
        "{source_name}: no line `{name}: ...` in the section of node {node}; the file is \
         rewritten line by line, so add `{name}: {value}` to that section and run again"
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
    /// The parameter's value is not on its line (a block list, a list over several lines, an
    /// alias).
    #[error(
        "{source_name}:{line}: the value of `{name}` is not on one line as `{name}: value` or \
         `{name}: [a, b, ...]`: write it on one line so it can be replaced"
    )]
    NotOneLine {
        /// File or source name.
        source_name: String,
        /// The parameter.
        name: String,
        /// Line, 1-based.
        line: usize,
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

/// `text` (params file `source_name`, node `node_name`) with the lines of every parameter
/// whose value in `wanted` differs from the file's rewritten to `wanted`'s value; read back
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
    let mut lines: Vec<String> = text.split('\n').map(str::to_owned).collect();
    let mut changed = Vec::new();
    for (name, value) in after.iter() {
        if before.get(name) == Some(value) {
            continue;
        }
        let index =
            find_line(&lines, &loaded.node_keys, name).ok_or_else(|| RewriteError::NotInFile {
                source_name: source_name.to_owned(),
                name: name.to_owned(),
                node: node_name.to_owned(),
                value: before.get(name).map_or(String::new(), |v| v.to_string()),
            })?;
        lines[index] = replace_value(&lines[index], name, &value.to_string()).ok_or_else(|| {
            RewriteError::NotOneLine {
                source_name: source_name.to_owned(),
                name: name.to_owned(),
                line: index + 1,
            }
        })?;
        changed.push((name.to_owned(), index + 1));
    }
    changed.sort_by_key(|(_, line)| *line);
    let text = lines.join("\n");
    check_reads_back(&text, node_name, source_name, wanted)?;
    Ok(Rewritten {
        text,
        lines: changed,
    })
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

/// The top-level key a line opens, if it opens one (no indentation, not a comment).
fn top_level_key(line: &str) -> Option<String> {
    if line.starts_with([' ', '\t', '#', '-']) || line.trim().is_empty() {
        return None;
    }
    let key = line.split_once(':')?.0.trim();
    Some(key.trim_matches(|c| c == '"' || c == '\'').to_owned())
}

/// The index of the line setting `name` in the most specific of the sections `node_keys`
/// (least specific first) that sets it.
fn find_line(lines: &[String], node_keys: &[String], name: &str) -> Option<usize> {
    let mut section: Option<usize> = None;
    let mut best: Option<(usize, usize)> = None;
    for (index, line) in lines.iter().enumerate() {
        if let Some(key) = top_level_key(line) {
            section = node_keys.iter().position(|k| *k == key);
            continue;
        }
        let Some(rank) = section else { continue };
        if entry_value(line, name).is_some() && best.is_none_or(|(r, _)| rank >= r) {
            best = Some((rank, index));
        }
    }
    best.map(|(_, index)| index)
}

/// Where the text after `name:` starts on `line`, if the line is an indented `name:` entry.
fn entry_value(line: &str, name: &str) -> Option<usize> {
    let body = line.trim_start_matches([' ', '\t']);
    if body.len() == line.len() {
        return None;
    }
    let rest = body.strip_prefix(name)?.trim_start_matches([' ', '\t']);
    let after = rest.strip_prefix(':')?;
    if !(after.is_empty() || after.starts_with([' ', '\t'])) {
        return None;
    }
    Some(line.len() - after.len())
}

/// `line` (`name: old  # comment`) with `new` in place of the old value, the comment kept
/// (at its column when the new value leaves room); `None` if the value is not on the line.
fn replace_value(line: &str, name: &str, new: &str) -> Option<String> {
    let start = entry_value(line, name)?;
    let after = &line[start..];
    let value_start = start + (after.len() - after.trim_start_matches([' ', '\t']).len());
    let value_text = &line[value_start..];
    let value_len = if value_text.starts_with('[') {
        value_text.find(']')? + 1
    } else {
        value_text
            .find([' ', '\t', '#'])
            .unwrap_or(value_text.len())
    };
    let scalar = &value_text[..value_len];
    if scalar.is_empty() || scalar.starts_with(['&', '*', '!', '|', '>', '{', '"', '\'']) {
        return None;
    }
    let tail = &value_text[value_len..];
    let comment = tail.trim_start_matches([' ', '\t']);
    if !(comment.is_empty() || comment.starts_with('#')) {
        return None;
    }
    let mut out = format!("{}{new}", &line[..value_start]);
    if !comment.is_empty() {
        let column = line.len() - comment.len();
        let gap = tail.len() - comment.len();
        let pad = column.saturating_sub(out.len()).max(gap.min(2)).max(1);
        out.push_str(&" ".repeat(pad));
        out.push_str(comment);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_is_replaced_and_its_comment_kept() {
        let line = "    pid_gains_vel_linear: [300.0, 450.0, 40.0]   # N per m/s";
        let out = replace_value(line, "pid_gains_vel_linear", "[75.0, 450.0, 40.0]");
        assert_eq!(
            out.as_deref(),
            Some("    pid_gains_vel_linear: [75.0, 450.0, 40.0]    # N per m/s")
        );
        let longer = replace_value(line, "pid_gains_vel_linear", "[1234.5, 4567.8, 40.25]");
        assert_eq!(
            longer.as_deref(),
            Some("    pid_gains_vel_linear: [1234.5, 4567.8, 40.25]  # N per m/s")
        );
        let scalar = replace_value(
            "  hold_capture_timeout_s: 3.0",
            "hold_capture_timeout_s",
            "2.5",
        );
        assert_eq!(scalar.as_deref(), Some("  hold_capture_timeout_s: 2.5"));
    }

    #[test]
    fn values_not_on_their_line_are_refused() {
        let name = "motor_positions";
        assert_eq!(replace_value("    motor_positions: [", name, "[1.0]"), None);
        assert_eq!(replace_value("    motor_positions:", name, "[1.0]"), None);
        assert_eq!(
            replace_value("    motor_positions: *shared", name, "[1.0]"),
            None
        );
        assert_eq!(
            replace_value("    motor_positions_x: [1.0]", name, "[1.0]"),
            None
        );
        assert_eq!(replace_value("motor_positions: [1.0]", name, "[1.0]"), None);
    }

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
}
