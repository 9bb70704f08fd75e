//! # guppy-drive
//!
//! The thruster bench drive loop behind `guppy t200`: throttle lines from a reader, the latest
//! one sent through a [`T200Interface`] at its `tx_hz` until the input ends, a duration passes,
//! a stop flag is set or a line is bad; and the run's summary.
//!
//! Each input line holds one throttle per motor in [-1, 1], separated by commas and/or
//! whitespace (`#` starts a comment; blank lines are skipped). `nan` is accepted and is sent as
//! 0 (and counted by the interface), as a NaN from the controller would be.
//!
//! [`pwm`] is `guppy pwm`'s loop on the same lines, through a PCA9685 (guppy-pwm).

#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod pwm;

use std::collections::BTreeMap;
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde::Serialize;

use guppy_can::CanBus;
use guppy_can::MonoTime;
use guppy_can::error::ErrorKind;
use guppy_can::interface::{Counters, T200Interface};
use guppy_can::monitor::DisableReasons;

/// Why a throttle line is bad.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ThrottleLineError {
    /// The line does not hold one throttle per motor.
    #[error("expected {expected} throttles, got {got}")]
    Count {
        /// Motors.
        expected: usize,
        /// Values on the line.
        got: usize,
    },
    /// A token is not a number.
    #[error("`{token}` is not a number")]
    NotANumber {
        /// The token.
        token: String,
    },
    /// A throttle is outside [-1, 1].
    #[error("throttle {token} is outside [-1, 1]")]
    OutOfRange {
        /// The token.
        token: String,
    },
}

/// Parses one input line: `None` for a blank or comment line, else exactly `motors` throttles
/// (dimensionless, [-1, 1], or NaN).
pub fn parse_throttle_line(
    line: &str,
    motors: usize,
) -> Result<Option<Vec<f64>>, ThrottleLineError> {
    let body = line.split('#').next().unwrap_or_default();
    let tokens: Vec<&str> = body
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .collect();
    if tokens.is_empty() {
        return Ok(None);
    }
    if tokens.len() != motors {
        return Err(ThrottleLineError::Count {
            expected: motors,
            got: tokens.len(),
        });
    }
    tokens
        .iter()
        .map(|t| {
            let value: f64 = t.parse().map_err(|_| ThrottleLineError::NotANumber {
                token: (*t).to_owned(),
            })?;
            if value.is_nan() || (-1.0..=1.0).contains(&value) {
                Ok(value)
            } else {
                Err(ThrottleLineError::OutOfRange {
                    token: (*t).to_owned(),
                })
            }
        })
        .collect::<Result<Vec<f64>, _>>()
        .map(Some)
}

/// A bad input line, or a failure to read one: the run stops with zeros. The caller's input is
/// at fault either way (`guppy t200` exits with status 2).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BadInput {
    /// A line that is not one throttle per motor.
    #[error("stdin line {line}: {error}")]
    Line {
        /// The line's number, 1-based.
        line: usize,
        /// What is wrong with it.
        error: ThrottleLineError,
    },
    /// The line reader's own error (an overlong line, invalid UTF-8, a read failure), as it
    /// words it (naming the line).
    #[error("stdin {message}")]
    Reader {
        /// The reader's message.
        message: String,
    },
}

/// What the line reader hands the loop.
#[derive(Debug)]
pub enum DriveInput {
    /// A line's throttles.
    Throttles(Vec<f64>),
    /// A bad line (or a read error).
    Bad(BadInput),
    /// The input ended.
    End,
}

/// Reads numbered lines (1-based, e.g. from guppy-config's capped line reader) on the calling
/// thread, sending each line's throttles to `tx`; stops after the first bad line or read error,
/// at the end (sending [`DriveInput::End`]) or when the loop has gone.
pub fn read_lines<E: fmt::Display>(
    lines: impl IntoIterator<Item = Result<(usize, String), E>>,
    motors: usize,
    tx: &mpsc::Sender<DriveInput>,
) {
    for item in lines {
        let message = match item {
            Ok((number, line)) => match parse_throttle_line(&line, motors) {
                Ok(Some(values)) => DriveInput::Throttles(values),
                Ok(None) => continue,
                Err(error) => DriveInput::Bad(BadInput::Line {
                    line: number,
                    error,
                }),
            },
            Err(e) => DriveInput::Bad(BadInput::Reader {
                message: e.to_string(),
            }),
        };
        let stop = matches!(message, DriveInput::Bad(_));
        if tx.send(message).is_err() || stop {
            return;
        }
    }
    let _ = tx.send(DriveInput::End);
}

/// Starts a thread (`t200-stdin`) that reads the lines `open` makes (on that thread: a stdin
/// lock cannot move between threads) with [`read_lines`]; the loop receives them.
pub fn spawn_reader<I, E>(
    open: impl FnOnce() -> I + Send + 'static,
    motors: usize,
) -> std::io::Result<mpsc::Receiver<DriveInput>>
where
    I: IntoIterator<Item = Result<(usize, String), E>>,
    E: fmt::Display,
{
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("t200-stdin".into())
        .spawn(move || read_lines(open(), motors, &tx))?;
    Ok(rx)
}

/// Why a drive run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The duration passed.
    Duration,
    /// The input ended (no duration given).
    EndOfInput,
    /// The stop flag was set (a signal).
    Signal,
    /// A line was bad.
    BadInput,
}

impl StopReason {
    /// A short, stable name (`duration`, `end-of-input`, `signal`, `bad-input`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Duration => "duration",
            StopReason::EndOfInput => "end-of-input",
            StopReason::Signal => "signal",
            StopReason::BadInput => "bad-input",
        }
    }
}

/// Something the loop reports while it runs, for the caller to log.
#[derive(Debug, Clone, Copy)]
pub enum DriveEvent {
    /// Output became enabled or disabled (or the e-stop changed): the reasons now.
    Reasons(DisableReasons),
    /// The first send failure of a kind, then every 1000th: the count so far.
    SendErrors {
        /// The kind.
        kind: ErrorKind,
        /// Failures of that kind so far.
        count: u64,
    },
}

impl DriveEvent {
    /// Whether the event deserves a warning (output disabled, send failures) rather than a
    /// note (output enabled).
    #[must_use]
    pub fn is_warning(&self) -> bool {
        match self {
            DriveEvent::Reasons(reasons) => reasons.is_disabled(),
            DriveEvent::SendErrors { .. } => true,
        }
    }
}

impl fmt::Display for DriveEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DriveEvent::Reasons(reasons) if reasons.is_disabled() => {
                write!(f, "output {reasons}; sending zeros")
            }
            DriveEvent::Reasons(_) => f.write_str("output enabled"),
            DriveEvent::SendErrors { kind, count } => {
                write!(f, "{count} frame(s) failed to send so far: {kind}")
            }
        }
    }
}

/// Where a drive run's inputs come from and when it stops.
pub struct DriveInputs<'a> {
    /// Lines from the reader.
    pub rx: &'a mpsc::Receiver<DriveInput>,
    /// Set to stop (with zeros).
    pub stop: &'a AtomicBool,
    /// Keep the last line for this long; `None` stops at the end of the input.
    pub duration: Option<Duration>,
    /// When the interface was opened (its `MonoTime::ZERO`).
    pub opened: Instant,
}

/// The send loop. Wakes twice per 1 / tx_hz (at least every 5 ms, so board frames are read
/// promptly and a late round can be caught up) and lets the interface decide whether a round
/// is due. Returns why it stopped, or the bad input.
pub fn drive<B: CanBus>(
    iface: &mut T200Interface<B>,
    inputs: &DriveInputs<'_>,
    mut on_event: impl FnMut(DriveEvent),
) -> Result<StopReason, BadInput> {
    let period = Duration::from_secs_f64(0.5 / iface.config().tx_hz).min(Duration::from_millis(5));
    let started = Instant::now();
    let deadline = inputs.duration.map(|d| started + d);
    let mut latest = vec![0.0; iface.config().ids.len()];
    let mut reasons = iface.disable_reasons();
    on_event(DriveEvent::Reasons(reasons));
    let mut logged_errors = [0u64; ErrorKind::COUNT];
    let mut input_open = true;
    let mut wake = started;
    loop {
        if inputs.stop.load(Ordering::Relaxed) {
            return Ok(StopReason::Signal);
        }
        while input_open {
            match inputs.rx.try_recv() {
                Ok(DriveInput::Throttles(values)) => {
                    latest = values;
                    // A new command need not wait for the next slot of the grid.
                    iface.expedite();
                }
                Ok(DriveInput::Bad(bad)) => return Err(bad),
                Ok(DriveInput::End) | Err(mpsc::TryRecvError::Disconnected) => {
                    input_open = false;
                    if deadline.is_none() {
                        return Ok(StopReason::EndOfInput);
                    }
                }
                Err(mpsc::TryRecvError::Empty) => break,
            }
        }
        let now = Instant::now();
        if deadline.is_some_and(|d| now >= d) {
            return Ok(StopReason::Duration);
        }
        // The interface's clock starts with it (MonoTime::ZERO at open, just before `started`).
        let since_open = MonoTime::ZERO + now.saturating_duration_since(inputs.opened);
        // The only errors are a wrong throttle count (parsing prevents it) or use after
        // shutdown; neither can happen here.
        let _ = iface.update(since_open, &latest);
        let current = iface.disable_reasons();
        if current.is_disabled() != reasons.is_disabled()
            || current.estop_engaged != reasons.estop_engaged
        {
            on_event(DriveEvent::Reasons(current));
        }
        reasons = current;
        report_new_errors(iface.counters(), &mut logged_errors, &mut on_event);
        wake += period;
        let now = Instant::now();
        if wake > now {
            std::thread::sleep(wake - now);
        } else {
            wake = now;
        }
    }
}

/// [`drive`] to its end, then the interface's shutdown (its zero rounds) and the run's
/// summary on `iface_name`, with the motors whose zeros were confirmed; the summary is made
/// whatever the outcome.
pub fn drive_to_end<B: CanBus>(
    iface_name: &str,
    iface: &mut T200Interface<B>,
    inputs: &DriveInputs<'_>,
    on_event: impl FnMut(DriveEvent),
) -> (Result<StopReason, BadInput>, DriveSummary) {
    let started = Instant::now();
    let outcome = drive(iface, inputs, on_event);
    let elapsed = started.elapsed();
    iface.shutdown();
    let stop = outcome.as_ref().map_or(StopReason::BadInput, |stop| *stop);
    let summary = DriveSummary::new(iface_name, stop, elapsed, iface);
    (outcome, summary)
}

/// Frame ids as `guppy t200` logs them: hex, comma separated (`0x411,0x412`).
pub fn ids_text(ids: &[guppy_can::StandardId]) -> String {
    let ids: Vec<String> = ids
        .iter()
        .map(|id| format!("{:#05x}", id.as_raw()))
        .collect();
    ids.join(",")
}

/// Reports the first send failure of each kind, then every 1000th, so a long outage does not
/// flood the log.
fn report_new_errors(
    counters: &Counters,
    logged: &mut [u64; ErrorKind::COUNT],
    on_event: &mut impl FnMut(DriveEvent),
) {
    for (kind, count) in counters.send_errors_by_kind() {
        let seen = &mut logged[kind.index()];
        if *seen == 0 || count >= *seen + 1000 {
            on_event(DriveEvent::SendErrors { kind, count });
            *seen = count;
        }
    }
}

/// The board's counters in a [`DriveSummary`].
#[derive(Debug, Clone, Serialize)]
pub struct BoardSummary {
    /// Board frames read.
    pub frames: u64,
    /// Board frames that did not decode.
    pub decode_errors: u64,
    /// E-stop engagements seen.
    pub estop_engagements: u64,
    /// Heartbeat losses.
    pub heartbeat_losses: u64,
    /// Board reboots seen.
    pub reboots: u64,
}

/// What a drive run did: the line `t200 summary: key=value ...` ([`fmt::Display`]) and, as
/// JSON, the same figures (serde).
#[derive(Debug, Clone, Serialize)]
pub struct DriveSummary {
    /// The interface name.
    pub iface: String,
    /// Why the run stopped ([`StopReason::name`]).
    pub stop: &'static str,
    /// Seconds from the first round to the stop.
    pub elapsed_s: f64,
    /// Throttle rounds per second asked for (Hz).
    pub tx_hz: f64,
    /// Rounds sent, zero rounds included.
    pub rounds: u64,
    /// Rounds of the loop (without the safety zero rounds).
    pub loop_rounds: u64,
    /// Loop rounds per elapsed second (Hz).
    #[serde(skip)]
    pub rate_hz: f64,
    /// Zero rounds at start and at the end.
    pub safety_zero_rounds: u64,
    /// Rounds sent as zeros while disabled.
    pub disabled_rounds: u64,
    /// Frames sent.
    pub frames_sent: u64,
    /// Frames that failed to send.
    pub frames_failed: u64,
    /// Throttle frames sent, by motor (zero rounds included).
    pub motor_frames_sent: Vec<u64>,
    /// Throttle sends that failed, by motor.
    pub motor_frames_failed: Vec<u64>,
    /// Frames a full queue refused and took later in their round's slot.
    pub late_frames_sent: u64,
    /// Motors whose shutdown zero the queue took (all of them, when the interface has not
    /// been shut down: nothing to say yet).
    pub zero_confirmed: usize,
    /// The motors whose shutdown zero it never took (`m2`, ...).
    pub zero_unconfirmed: Vec<String>,
    /// Seconds the shutdown zeros took.
    pub zero_s: f64,
    /// Send failures by kind ([`ErrorKind::name`]).
    pub send_errors: BTreeMap<&'static str, u64>,
    /// Receive failures by kind.
    pub receive_errors: BTreeMap<&'static str, u64>,
    /// NaN throttles sent as 0.
    pub nan_clamped: u64,
    /// Throttles outside [-1, 1] clamped.
    pub out_of_range_clamped: u64,
    /// Board state frames sent.
    pub state_frames_sent: u64,
    /// The board's counters.
    pub board: BoardSummary,
    /// Worst-case bus load of the configuration (%).
    pub bus_load_percent: f64,
}

impl DriveSummary {
    /// The summary of a run on `iface` that stopped for `stop` after `elapsed`.
    #[must_use]
    pub fn new<B: CanBus>(
        iface_name: &str,
        stop: StopReason,
        elapsed: Duration,
        iface: &T200Interface<B>,
    ) -> Self {
        let c = iface.counters();
        let secs = elapsed.as_secs_f64();
        let loop_rounds = c.rounds - c.safety_zero_rounds;
        let by_kind = |counts: &mut dyn Iterator<Item = (ErrorKind, u64)>| {
            counts.map(|(k, n)| (k.name(), n)).collect()
        };
        let motors = iface.config().ids.len();
        let zeros = c.shutdown_zeros.unwrap_or(guppy_can::ZeroReport {
            motors,
            confirmed: guppy_can::MotorSet::first(motors),
            ..guppy_can::ZeroReport::default()
        });
        Self {
            iface: iface_name.to_owned(),
            stop: stop.name(),
            elapsed_s: secs,
            tx_hz: iface.config().tx_hz,
            rounds: c.rounds,
            loop_rounds,
            rate_hz: if secs > 0.0 {
                loop_rounds as f64 / secs
            } else {
                0.0
            },
            safety_zero_rounds: c.safety_zero_rounds,
            disabled_rounds: c.disabled_rounds,
            frames_sent: c.frames_sent,
            frames_failed: c.frames_failed,
            motor_frames_sent: c.motor_frames_sent[..motors].to_vec(),
            motor_frames_failed: c.motor_frames_failed[..motors].to_vec(),
            late_frames_sent: c.late_frames_sent,
            zero_confirmed: zeros.confirmed.len(),
            zero_unconfirmed: zeros
                .unconfirmed()
                .iter()
                .map(|i| format!("m{i}"))
                .collect(),
            zero_s: zeros.elapsed.as_secs_f64(),
            send_errors: by_kind(&mut c.send_errors_by_kind()),
            receive_errors: by_kind(&mut c.receive_errors_by_kind()),
            nan_clamped: c.nan_clamped,
            out_of_range_clamped: c.out_of_range_clamped,
            state_frames_sent: c.state_frames_sent,
            board: BoardSummary {
                frames: c.board.frames,
                decode_errors: c.board.decode_errors,
                estop_engagements: c.board.estop_engagements,
                heartbeat_losses: c.board.heartbeat_losses,
                reboots: c.board.board_reboots,
            },
            bus_load_percent: iface.bus_load().percent(),
        }
    }
}

/// `1,2,3`, or `none` when empty.
fn list_text<T: fmt::Display>(items: &[T]) -> String {
    if items.is_empty() {
        return "none".to_owned();
    }
    let parts: Vec<String> = items.iter().map(ToString::to_string).collect();
    parts.join(",")
}

fn kinds_text(counts: &BTreeMap<&'static str, u64>) -> String {
    if counts.is_empty() {
        return "none".to_owned();
    }
    let parts: Vec<String> = counts.iter().map(|(k, n)| format!("{k}={n}")).collect();
    parts.join(",")
}

impl fmt::Display for DriveSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "t200 summary: stop={} elapsed_s={:.3} rounds={} loop_rounds={} rate_hz={:.2} \
             safety_zero_rounds={} disabled_rounds={} frames_sent={} frames_failed={} \
             send_errors={} nan_clamped={} out_of_range_clamped={} state_frames_sent={} \
             board_frames={} board_decode_errors={} estop_engagements={} heartbeat_losses={} \
             board_reboots={} receive_errors={} bus_load_percent={:.1} motor_frames_sent={} \
             motor_frames_failed={} late_frames_sent={} zero_confirmed={}/{} zero_unconfirmed={} \
             zero_s={:.3}",
            self.stop,
            self.elapsed_s,
            self.rounds,
            self.loop_rounds,
            self.rate_hz,
            self.safety_zero_rounds,
            self.disabled_rounds,
            self.frames_sent,
            self.frames_failed,
            kinds_text(&self.send_errors),
            self.nan_clamped,
            self.out_of_range_clamped,
            self.state_frames_sent,
            self.board.frames,
            self.board.decode_errors,
            self.board.estop_engagements,
            self.board.heartbeat_losses,
            self.board.reboots,
            kinds_text(&self.receive_errors),
            self.bus_load_percent,
            list_text(&self.motor_frames_sent),
            list_text(&self.motor_frames_failed),
            self.late_frames_sent,
            self.zero_confirmed,
            self.motor_frames_sent.len(),
            list_text(&self.zero_unconfirmed),
            self.zero_s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_can::codec::decode_throttle;

    /// An 8-motor interface on a loopback bus (no zero-round gap, no heartbeat watchdog) and
    /// the channel `text`'s lines were read into (the reader done, as at end of input).
    fn loopback_drive(
        text: &str,
    ) -> (
        guppy_can::LoopbackBus,
        T200Interface<guppy_can::LoopbackBus>,
        mpsc::Receiver<DriveInput>,
    ) {
        let bus = guppy_can::LoopbackBus::new();
        let config = guppy_can::T200Config {
            zero_round_gap: Duration::ZERO,
            heartbeat_timeout: None,
            ..guppy_can::T200Config::default()
        };
        let iface = T200Interface::new(bus.clone(), config, MonoTime::ZERO).unwrap();
        let (tx, rx) = mpsc::channel();
        read_lines(numbered(text), 8, &tx);
        (bus, iface, rx)
    }

    fn numbered(text: &str) -> impl Iterator<Item = Result<(usize, String), String>> + '_ {
        text.lines()
            .enumerate()
            .map(|(i, l)| Ok((i + 1, l.to_owned())))
    }

    #[test]
    fn parses_commas_and_whitespace() {
        assert_eq!(
            parse_throttle_line("0.1, -0.2\t0.3 ,0.4", 4),
            Ok(Some(vec![0.1, -0.2, 0.3, 0.4]))
        );
        assert_eq!(
            parse_throttle_line("1 -1 # full", 2),
            Ok(Some(vec![1.0, -1.0]))
        );
        assert_eq!(parse_throttle_line("   ", 2), Ok(None));
        assert_eq!(parse_throttle_line("# only a comment", 2), Ok(None));
    }

    #[test]
    fn nan_is_accepted() {
        let parsed = parse_throttle_line("nan 0", 2);
        assert!(
            matches!(parsed, Ok(Some(ref v)) if v[0].is_nan() && v[1] == 0.0),
            "{parsed:?}"
        );
    }

    #[test]
    fn rejects_bad_lines() {
        let message =
            |line: &str, motors| parse_throttle_line(line, motors).unwrap_err().to_string();
        assert_eq!(message("0.1 0.2", 3), "expected 3 throttles, got 2");
        assert_eq!(message("0.1 x", 2), "`x` is not a number");
        assert_eq!(message("1.5 0", 2), "throttle 1.5 is outside [-1, 1]");
        assert!(parse_throttle_line("inf 0", 2).is_err());
    }

    /// The loop keeps sending the line it was given until the duration has passed (the input
    /// having ended first), and the summary counts the NaN it sent as 0.
    #[test]
    fn drives_the_last_line_for_the_duration() {
        let (bus, mut iface, rx) = loopback_drive("0.5 0 0 0 0 0 0 nan\n");
        let stop = AtomicBool::new(false);
        let inputs = DriveInputs {
            rx: &rx,
            stop: &stop,
            duration: Some(Duration::from_secs(1)),
            opened: Instant::now(),
        };
        let mut events = Vec::new();
        let outcome = drive(&mut iface, &inputs, |event| events.push(event.to_string()));
        assert_eq!(outcome, Ok(StopReason::Duration));
        assert_eq!(events, ["output enabled"], "the initial reasons only");
        let sent = bus.take_sent();
        let last_round = &sent[sent.len() - 8..];
        assert_eq!(decode_throttle(&last_round[0]).unwrap(), 0.5);
        assert_eq!(decode_throttle(&last_round[7]).unwrap(), 0.0);
        let summary = DriveSummary::new("loop", StopReason::Duration, Duration::ZERO, &iface);
        assert!(summary.nan_clamped >= 1, "{summary}");
        assert!(summary.to_string().contains("stop=duration"), "{summary}");
    }

    /// A bad line ends the run with its error, the interface shut down (zeros last) and a
    /// summary saying why.
    #[test]
    fn driving_to_a_bad_line_shuts_down_and_sums_up() {
        let (bus, mut iface, rx) = loopback_drive("0.5 0 0 0 0 0 0 0\n2 0 0 0 0 0 0 0\n");
        let stop = AtomicBool::new(false);
        let inputs = DriveInputs {
            rx: &rx,
            stop: &stop,
            duration: Some(Duration::from_secs(10)),
            opened: Instant::now(),
        };
        let (outcome, summary) = drive_to_end("loop", &mut iface, &inputs, |_| {});
        let bad = outcome.expect_err("line 2 is out of range");
        assert_eq!(
            bad.to_string(),
            "stdin line 2: throttle 2 is outside [-1, 1]"
        );
        assert_eq!(summary.stop, "bad-input");
        let text = summary.to_string();
        assert!(
            text.contains("zero_confirmed=8/8 zero_unconfirmed=none"),
            "{text}"
        );
        let sent = bus.take_sent();
        assert!(
            sent[sent.len() - 8..]
                .iter()
                .all(|f| decode_throttle(f).unwrap() == 0.0)
        );
        assert_eq!(ids_text(&iface.config().ids[..2]), "0x411,0x412");
    }

    /// The summary says which motors' shutdown zeros the bus refused (here all: a queue with no
    /// room, retried for the 100 ms of `zero_retry`), and counts per motor.
    #[test]
    fn the_summary_names_the_unconfirmed_zeros() {
        let (bus, mut iface, _rx) = loopback_drive("");
        bus.set_queue(Some(guppy_can::TxQueue::new(0)));
        iface.shutdown();
        let summary = DriveSummary::new("loop", StopReason::Signal, Duration::ZERO, &iface);
        let text = summary.to_string();
        assert!(
            text.contains("zero_confirmed=0/8 zero_unconfirmed=m0,m1,m2,m3,m4,m5,m6,m7"),
            "{text}"
        );
        assert!(text.contains("motor_frames_sent=3,3,3,3,3,3,3,3"), "{text}");
        assert!(
            summary.motor_frames_failed.iter().all(|&n| n >= 3),
            "{text}"
        );
    }

    #[test]
    fn a_bad_line_stops_the_run_naming_it() {
        let (tx, rx) = mpsc::channel();
        read_lines(numbered("0 0\n0 x\n0 0\n"), 2, &tx);
        drop(tx);
        assert!(matches!(rx.recv(), Ok(DriveInput::Throttles(_))));
        match rx.recv() {
            Ok(DriveInput::Bad(bad)) => {
                assert_eq!(bad.to_string(), "stdin line 2: `x` is not a number");
                assert!(matches!(bad, BadInput::Line { line: 2, .. }), "{bad:?}");
            }
            other => panic!("{other:?}"),
        }
        assert!(rx.recv().is_err(), "nothing after a bad line");
    }
}
