//! The line format of `guppy replay`: recorded inputs in, one output line per tick out, and
//! the replay loop between them ([`replay`]).
//!
//! Input line (JSON): `{"t": s, "cmd_vel": [6], "position": [3], "orientation": [qx, qy, qz,
//! qw], "twist": [6], "enabled": true, "hold": {"type": 0..3, "position": [3], "orientation":
//! [4]}}`. `enabled` defaults to true; `hold` is optional (a `SetHoldPose` request applied at
//! that tick; its position defaults to zero, its orientation to identity). Frames as the node's
//! topics: pose in the odometry frame (ENU), twist and cmd_vel in the body frame (FLU), m, m/s,
//! rad/s. dt is the difference of successive `t` (s); the first line uses the params' `dt_us`.
//! Lines follow [`crate::lines`]: blank and `#` lines are skipped, 1 MiB at most.
//!
//! Output line (JSON): `t`, the wrench and its parts (`velocity`, `drag`, `restoring`, `hold`),
//! `thrust` (N) and `throttle` per motor, `achieved` wrench, `saturated` motors, `locked` axes
//! and `fault`, as [`Outputs`] holds them.

use std::io::{BufRead, Write};

use guppy_control::controller::{ChassisController, Inputs, Odometry, Outputs};
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::lines::{LineError, Lines, shorten};

/// The most a hold orientation's norm may differ from 1 (it is normalised after).
pub const HOLD_NORM_TOLERANCE: f64 = 0.05;

/// Why a replay stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// The line reader refused a line (too long, not UTF-8, or reading failed). The line
    /// error is part of the message, not a separate `source()`, so a printed chain says it
    /// once.
    #[error("stdin {error}")]
    Line {
        /// The reader's error.
        error: LineError,
    },
    /// A line is not the input format's JSON.
    #[error("line {line}: {message}")]
    Json {
        /// Line number, 1-based.
        line: usize,
        /// The JSON parser's message, cut to a bounded length.
        message: String,
    },
    /// `t` is NaN or infinite.
    #[error("line {line}: t is not a finite number")]
    NonFiniteTime {
        /// Line number, 1-based.
        line: usize,
    },
    /// The hold request's type is not a `SetHoldPose` type.
    #[error("line {line}: hold type {value} is not RESET 0, GLOBAL 1, LOCAL 2 or RELATIVE 3")]
    HoldType {
        /// Line number, 1-based.
        line: usize,
        /// The type given.
        value: u8,
    },
    /// The hold request's orientation is not (close to) a unit quaternion.
    #[error("line {line}: hold orientation norm {norm} is not 1")]
    HoldOrientation {
        /// Line number, 1-based.
        line: usize,
        /// Its norm.
        norm: f64,
    },
    /// An output line could not be written.
    #[error("writing the output")]
    Write(#[source] std::io::Error),
}

/// What kind of [`ReplayError`]: what callers branch on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplayErrorKind {
    /// An input line is malformed (the input's fault).
    BadLine,
    /// Reading the input failed.
    Read,
    /// Writing the output failed.
    Write,
}

impl ReplayErrorKind {
    /// Whether the input is at fault: a bad line (not a failure to read or write).
    pub fn is_input(self) -> bool {
        self == Self::BadLine
    }
}

impl ReplayError {
    /// Its kind.
    pub fn kind(&self) -> ReplayErrorKind {
        match self {
            Self::Line { error } if error.kind() == crate::lines::LineErrorKind::Read => {
                ReplayErrorKind::Read
            }
            Self::Write(_) => ReplayErrorKind::Write,
            _ => ReplayErrorKind::BadLine,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct InputLine {
    t: f64,
    cmd_vel: [f64; 6],
    position: [f64; 3],
    orientation: [f64; 4],
    twist: [f64; 6],
    #[serde(default = "enabled_by_default")]
    enabled: bool,
    #[serde(default)]
    hold: Option<HoldLine>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HoldLine {
    #[serde(rename = "type")]
    kind: u8,
    #[serde(default)]
    position: [f64; 3],
    #[serde(default = "identity_quaternion")]
    orientation: [f64; 4],
}

fn enabled_by_default() -> bool {
    true
}

fn identity_quaternion() -> [f64; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

#[derive(Serialize)]
struct OutputLine<'a> {
    t: f64,
    wrench: [f64; 6],
    velocity: [f64; 6],
    drag: [f64; 6],
    restoring: [f64; 6],
    hold: [f64; 6],
    thrust: &'a [f64],
    throttle: &'a [f64],
    achieved: [f64; 6],
    saturated: Vec<usize>,
    locked: [bool; 6],
    fault: Option<String>,
}

/// ROS (x, y, z, w) to nalgebra's quaternion.
fn quaternion([x, y, z, w]: [f64; 4]) -> Quaternion<f64> {
    Quaternion::new(w, x, y, z)
}

fn hold_command(hold: &HoldLine, line: usize) -> Result<HoldCommand, ReplayError> {
    let kind = HoldType::from_u8(hold.kind).ok_or(ReplayError::HoldType {
        line,
        value: hold.kind,
    })?;
    let q = quaternion(hold.orientation);
    let norm = q.norm();
    if !(norm.is_finite() && (norm - 1.0).abs() <= HOLD_NORM_TOLERANCE) {
        return Err(ReplayError::HoldOrientation { line, norm });
    }
    Ok(HoldCommand {
        kind,
        pose: Pose {
            position: Vector3::from(hold.position),
            orientation: UnitQuaternion::new_normalize(q),
        },
    })
}

/// One input line (number `line`, 1-based): its time `t` (s) and the controller's inputs.
pub fn parse_line(text: &str, line: usize) -> Result<(f64, Inputs), ReplayError> {
    // serde_json's message may repeat a whole bad field name or string: cut it.
    let input: InputLine = serde_json::from_str(text).map_err(|e| ReplayError::Json {
        line,
        message: shorten(&e.to_string()),
    })?;
    if !input.t.is_finite() {
        return Err(ReplayError::NonFiniteTime { line });
    }
    let hold_command = input
        .hold
        .as_ref()
        .map(|h| hold_command(h, line))
        .transpose()?;
    let inputs = Inputs {
        command: Vector6::from(input.cmd_vel),
        odometry: Odometry {
            position: Vector3::from(input.position),
            orientation: quaternion(input.orientation),
            twist: Vector6::from(input.twist),
        },
        enabled: input.enabled,
        hold_command,
    };
    Ok((input.t, inputs))
}

/// Writes the output line of the tick at `t` (s) that produced `o`.
pub fn write_output(out: &mut impl Write, t: f64, o: &Outputs) -> std::io::Result<()> {
    let line = OutputLine {
        t,
        wrench: o.wrench.into(),
        velocity: o.velocity.into(),
        drag: o.drag.into(),
        restoring: o.restoring.into(),
        hold: o.hold.into(),
        thrust: o.thrust(),
        throttle: o.throttle(),
        achieved: o.allocation.achieved.into(),
        saturated: o.allocation.saturated().collect(),
        locked: o.locked,
        fault: o.fault.map(|f| f.to_string()),
    };
    serde_json::to_writer(&mut *out, &line)?;
    out.write_all(b"\n")
}

/// Replays `input` through `controller`, writing one line per tick to `out`. A malformed line
/// stops the replay with its number and reason after every earlier line was written (and
/// flushed).
pub fn replay(
    controller: &mut ChassisController,
    input: impl BufRead,
    out: &mut impl Write,
) -> Result<(), ReplayError> {
    let nominal_dt_s = f64::from(controller.params().dt_us) * 1e-6;
    let mut previous_t = None;
    for item in Lines::new(input) {
        let parsed = item
            .map_err(|error| ReplayError::Line { error })
            .and_then(|(number, text)| parse_line(&text, number));
        let (t, inputs) = match parsed {
            Ok(parsed) => parsed,
            Err(error) => {
                out.flush().map_err(ReplayError::Write)?;
                return Err(error);
            }
        };
        let dt_s = previous_t.map_or(nominal_dt_s, |previous| t - previous);
        previous_t = Some(t);
        let outputs = controller.tick(&inputs, dt_s);
        write_output(out, t, &outputs).map_err(ReplayError::Write)?;
    }
    out.flush().map_err(ReplayError::Write)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controller() -> ChassisController {
        let loaded = crate::Vehicle::Guppy.params().expect("guppy params");
        ChassisController::new(&loaded.params).expect("controller")
    }

    const LINE: &str = r#"{"t": 0.5, "cmd_vel": [0.2,0,0,0,0,0], "position": [0,0,-1], "orientation": [0,0,0,1], "twist": [0,0,0,0,0,0]}"#;

    #[test]
    fn one_output_line_per_input_line_with_the_input_time() {
        let input = format!("# recorded\n{LINE}\n\n{}\n", LINE.replace("0.5", "0.51"));
        let mut out = Vec::new();
        replay(&mut controller(), input.as_bytes(), &mut out).expect("replays");
        let text = String::from_utf8(out).expect("UTF-8");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        assert!(
            lines[0].starts_with(r#"{"t":0.5,"wrench":["#),
            "{}",
            lines[0]
        );
        assert!(lines[1].starts_with(r#"{"t":0.51,"#), "{}", lines[1]);
    }

    #[test]
    fn bad_lines_are_named_and_kinded_after_the_good_ones_are_written() {
        let hold = |h: &str| LINE.replace("}", &format!(r#", "hold": {h}}}"#));
        let cases = [
            ("{", "line 2: ", ReplayErrorKind::BadLine),
            (
                r#"{"t": 1}"#,
                "line 2: missing field",
                ReplayErrorKind::BadLine,
            ),
            (
                &hold(r#"{"type": 7}"#),
                "hold type 7 is not",
                ReplayErrorKind::BadLine,
            ),
            (
                &hold(r#"{"type": 1, "orientation": [0,0,0,2]}"#),
                "hold orientation norm 2 is not 1",
                ReplayErrorKind::BadLine,
            ),
            ("\u{1}x", "line 2: ", ReplayErrorKind::BadLine),
        ];
        for (bad, message, kind) in cases {
            let input = format!("{LINE}\n{bad}\n{LINE}\n");
            let mut out = Vec::new();
            let error = replay(&mut controller(), input.as_bytes(), &mut out).expect_err(bad);
            assert!(error.to_string().contains(message), "{bad}: {error}");
            assert_eq!(error.kind(), kind, "{bad}");
            assert_eq!(out.iter().filter(|&&b| b == b'\n').count(), 1, "{bad}");
        }
        let infinite = LINE.replace("0.5", "1e999");
        let error = parse_line(&infinite, 4).expect_err("t = inf");
        assert!(error.to_string().starts_with("line 4: "), "{error}");
    }

    #[test]
    fn invalid_utf8_is_a_bad_line_of_the_reader() {
        let mut input = format!("{LINE}\n").into_bytes();
        input.extend(b"\xff\xfe\n");
        let error = replay(&mut controller(), &input[..], &mut Vec::new()).expect_err("not UTF-8");
        assert_eq!(error.to_string(), "stdin line 2: not valid UTF-8");
        assert_eq!(error.kind(), ReplayErrorKind::BadLine);
    }
}
