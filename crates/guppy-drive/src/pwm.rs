//! `guppy pwm`'s bench loop: the same throttle lines as `guppy t200` (one per motor in
//! [-1, 1]; throttle t is the pulse 1500 + 400 t us), each applied through a
//! [`Pca9685Output`] as it arrives (after the ESC arming time), until the input ends, a
//! duration passes or the stop flag is set; then neutral on every used channel and the run's
//! summary.

use std::fmt;
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde::Serialize;

use guppy_pwm::bus::BusError;
use guppy_pwm::{I2cBus, Pca9685Output};

use crate::{BadInput, DriveInput, DriveInputs, StopReason};

/// How long the loop waits for a line before it writes again (a failed write is retried at
/// this pace; a line that arrives is applied at once).
pub const RETRY_PERIOD: Duration = Duration::from_millis(20);

/// Something the loop reports while it runs, for the caller to log.
#[derive(Debug, Clone, Copy)]
pub enum PwmEvent {
    /// The arming time passed: pulses follow the lines from now on.
    Armed,
    /// The first failed write, then every 1000th: the count so far and the last failure.
    WriteErrors {
        /// Failed channel writes so far.
        count: u64,
        /// The last one.
        last: BusError,
    },
    /// Writes succeed again after failures.
    Recovered,
}

impl PwmEvent {
    /// Whether the event deserves a warning rather than a note.
    #[must_use]
    pub fn is_warning(&self) -> bool {
        matches!(self, PwmEvent::WriteErrors { .. })
    }
}

impl fmt::Display for PwmEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PwmEvent::Armed => f.write_str("ESCs armed: pulses follow the input"),
            PwmEvent::WriteErrors { count, last } => {
                write!(f, "{count} channel write(s) failed so far; last: {last}")
            }
            PwmEvent::Recovered => f.write_str("channel writes succeed again"),
        }
    }
}

/// The loop: applies the latest line (neutral until the first, and until arming is over) at
/// every line and at least every [`RETRY_PERIOD`]. Returns why it stopped, or the bad input.
pub fn drive_pwm<B: I2cBus>(
    out: &mut Pca9685Output<B>,
    inputs: &DriveInputs<'_>,
    mut on_event: impl FnMut(PwmEvent),
) -> Result<StopReason, BadInput> {
    let motors = out.config().motors.len();
    let deadline = inputs.duration.map(|d| Instant::now() + d);
    let mut latest = vec![0.0; motors];
    let mut input_open = true;
    let mut armed = false;
    let mut logged_errors = 0u64;
    let mut failing = false;
    loop {
        if inputs.stop.load(Ordering::Relaxed) {
            return Ok(StopReason::Signal);
        }
        if input_open {
            match next_input(inputs.rx, &mut latest, deadline) {
                Ok(()) => {}
                Err(Some(bad)) => return Err(bad),
                Err(None) => {
                    input_open = false;
                    if deadline.is_none() {
                        return Ok(StopReason::EndOfInput);
                    }
                }
            }
        } else {
            std::thread::sleep(RETRY_PERIOD);
        }
        let now = Instant::now();
        if deadline.is_some_and(|d| now >= d) {
            return Ok(StopReason::Duration);
        }
        let now_ns = u64::try_from(now.saturating_duration_since(inputs.opened).as_nanos())
            .unwrap_or(u64::MAX);
        let status = out.apply(now_ns, &latest, true);
        if status.armed && !armed {
            armed = true;
            on_event(PwmEvent::Armed);
        }
        if let Some(last) = status.last_error {
            let count = status.write_errors;
            if count > logged_errors && (logged_errors == 0 || count >= logged_errors + 1000) {
                on_event(PwmEvent::WriteErrors { count, last });
                logged_errors = count;
            }
        }
        if failing && status.failing == 0 {
            on_event(PwmEvent::Recovered);
        }
        failing = status.failing != 0;
    }
}

/// Waits up to [`RETRY_PERIOD`] (or to the deadline) for the next line and takes every line
/// already queued; `Err(None)` when the input has ended, `Err(Some(_))` for a bad line.
fn next_input(
    rx: &mpsc::Receiver<DriveInput>,
    latest: &mut Vec<f64>,
    deadline: Option<Instant>,
) -> Result<(), Option<BadInput>> {
    let wait = deadline.map_or(RETRY_PERIOD, |d| {
        d.saturating_duration_since(Instant::now())
            .min(RETRY_PERIOD)
    });
    let mut message = match rx.recv_timeout(wait) {
        Ok(message) => message,
        Err(mpsc::RecvTimeoutError::Timeout) => return Ok(()),
        Err(mpsc::RecvTimeoutError::Disconnected) => return Err(None),
    };
    loop {
        match message {
            DriveInput::Throttles(values) => *latest = values,
            DriveInput::Bad(bad) => return Err(Some(bad)),
            DriveInput::End => return Err(None),
        }
        message = match rx.try_recv() {
            Ok(next) => next,
            Err(mpsc::TryRecvError::Empty) => return Ok(()),
            Err(mpsc::TryRecvError::Disconnected) => return Err(None),
        };
    }
}

/// [`drive_pwm`] to its end, then the output's shutdown (neutral on every used channel) and
/// the run's summary on `bus_name`; the summary is made whatever the outcome.
pub fn drive_pwm_to_end<B: I2cBus>(
    bus_name: &str,
    out: &mut Pca9685Output<B>,
    inputs: &DriveInputs<'_>,
    on_event: impl FnMut(PwmEvent),
) -> (Result<StopReason, BadInput>, PwmSummary) {
    let started = Instant::now();
    let outcome = drive_pwm(out, inputs, on_event);
    let elapsed = started.elapsed();
    out.shutdown();
    let stop = outcome.as_ref().map_or(StopReason::BadInput, |stop| *stop);
    let summary = PwmSummary::new(bus_name, stop, elapsed, out);
    (outcome, summary)
}

/// What a `guppy pwm` run did: the line `pwm summary: key=value ...` ([`fmt::Display`]) and,
/// as JSON, the same figures (serde).
#[derive(Debug, Clone, Serialize)]
pub struct PwmSummary {
    /// The I2C device.
    pub bus: String,
    /// Why the run stopped ([`StopReason::name`]).
    pub stop: &'static str,
    /// Seconds from the start of the loop to the stop.
    pub elapsed_s: f64,
    /// The PRE_SCALE value.
    pub prescale: u8,
    /// The PWM frequency it gives (Hz).
    pub frequency_hz: f64,
    /// Whether the arming time had passed.
    pub armed: bool,
    /// Updates run.
    pub updates: u64,
    /// Updates that put out neutral (arming).
    pub neutral_updates: u64,
    /// Channel writes the chip took.
    pub writes: u64,
    /// Channel writes that failed.
    pub write_errors: u64,
    /// Failed writes by motor.
    pub motor_errors: Vec<u64>,
    /// Motors whose neutral the chip took at the end, of `motors`.
    pub neutral_confirmed: usize,
    /// Motors.
    pub motors: usize,
}

impl PwmSummary {
    /// The summary of a run on `bus_name` that stopped for `stop` after `elapsed`.
    #[must_use]
    pub fn new<B: I2cBus>(
        bus_name: &str,
        stop: StopReason,
        elapsed: Duration,
        out: &Pca9685Output<B>,
    ) -> Self {
        let s = out.status();
        let motors = out.config().motors.len();
        let timing = out.timing();
        Self {
            bus: bus_name.to_owned(),
            stop: stop.name(),
            elapsed_s: elapsed.as_secs_f64(),
            prescale: timing.prescale,
            frequency_hz: timing.frequency_hz,
            armed: s.armed,
            updates: s.updates,
            neutral_updates: s.neutral_updates,
            writes: s.writes,
            write_errors: s.write_errors,
            motor_errors: s.motor_errors[..motors].to_vec(),
            neutral_confirmed: s.shutdown_neutral.map_or(0, |m| m.count_ones() as usize),
            motors,
        }
    }
}

impl fmt::Display for PwmSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let errors: Vec<String> = self.motor_errors.iter().map(u64::to_string).collect();
        write!(
            f,
            "pwm summary: bus={} stop={} elapsed_s={:.3} prescale={} frequency_hz={:.3} armed={} \
             updates={} neutral_updates={} writes={} write_errors={} motor_errors={} \
             neutral_confirmed={}/{}",
            self.bus,
            self.stop,
            self.elapsed_s,
            self.prescale,
            self.frequency_hz,
            self.armed,
            self.updates,
            self.neutral_updates,
            self.writes,
            self.write_errors,
            errors.join(","),
            self.neutral_confirmed,
            self.motors,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_pwm::{Pca9685Model, PwmConfig};
    use std::sync::atomic::AtomicBool;

    const OSC: f64 = 25e6;

    fn run(
        lines: &[&str],
        config: PwmConfig,
        chip: &Pca9685Model,
        duration: Option<Duration>,
        fail_after_start: u64,
    ) -> (Result<StopReason, BadInput>, PwmSummary, Vec<String>) {
        let motors = config.motors.len();
        let owned: Vec<Result<(usize, String), String>> = lines
            .iter()
            .enumerate()
            .map(|(i, l)| Ok((i + 1, (*l).to_owned())))
            .collect();
        let rx = crate::spawn_reader(move || owned, motors).unwrap();
        let stop = AtomicBool::new(false);
        let opened = Instant::now();
        let mut out = Pca9685Output::start(chip.clone(), config, 0).unwrap();
        // Faults injected for the loop, not the start.
        chip.fail_next(fail_after_start, EIO);
        let inputs = DriveInputs {
            rx: &rx,
            stop: &stop,
            duration,
            opened,
        };
        let mut events = Vec::new();
        let (outcome, summary) =
            drive_pwm_to_end("model", &mut out, &inputs, |e| events.push(e.to_string()));
        (outcome, summary, events)
    }

    /// Linux's EIO, as the kernel reports a transfer the chip did not complete.
    const EIO: i32 = 5;

    #[test]
    fn failed_writes_are_reported_and_retried() {
        let chip = Pca9685Model::new();
        let mut config = PwmConfig::default_for(2);
        config.arming_s = 0.0;
        let (outcome, summary, events) = run(
            &["0.5 -0.5"],
            config,
            &chip,
            Some(Duration::from_millis(300)),
            3,
        );
        assert_eq!(outcome.unwrap(), StopReason::Duration);
        assert_eq!(summary.write_errors, 3, "{summary}");
        assert!(
            events.iter().any(|e| e.contains("failed so far")),
            "{events:?}"
        );
        assert!(
            events.iter().any(|e| e.contains("succeed again")),
            "{events:?}"
        );
        assert_eq!(summary.neutral_confirmed, 2);
        let neutral = guppy_pwm::regs::pulse_us(307, OSC, 121);
        assert_eq!(chip.pulse_us(1, OSC), Some(neutral));
    }

    #[test]
    fn lines_drive_the_chip_and_the_end_is_neutral() {
        let chip = Pca9685Model::new();
        let mut config = PwmConfig::default_for(2);
        config.arming_s = 0.0;
        // Held for 0.2 s: the last line is applied, then neutral at the end.
        let (outcome, summary, events) = run(
            &["0.5 -1", "1, 0.25"],
            config,
            &chip,
            Some(Duration::from_millis(200)),
            0,
        );
        assert_eq!(outcome.unwrap(), StopReason::Duration);
        assert!(events.iter().any(|e| e.contains("armed")), "{events:?}");
        assert_eq!(summary.neutral_confirmed, 2);
        assert_eq!(summary.prescale, 121);
        // Neutral (307 counts) on both channels after the run.
        let neutral = guppy_pwm::regs::pulse_us(307, OSC, 121);
        assert_eq!(chip.pulse_us(0, OSC), Some(neutral));
        assert_eq!(chip.pulse_us(1, OSC), Some(neutral));
        assert!(summary.writes >= 4, "{summary}");
    }

    #[test]
    fn arming_keeps_neutral_while_lines_arrive() {
        let chip = Pca9685Model::new();
        let mut config = PwmConfig::default_for(1);
        // Longer than the run: no pulse but neutral may go out.
        config.arming_s = 60.0;
        let (outcome, summary, _) = run(&["1"], config, &chip, Some(Duration::from_millis(100)), 0);
        assert_eq!(outcome.unwrap(), StopReason::Duration);
        assert!(!summary.armed);
        assert_eq!(summary.neutral_updates, summary.updates);
    }

    #[test]
    fn a_bad_line_stops_with_neutral() {
        let chip = Pca9685Model::new();
        let mut config = PwmConfig::default_for(2);
        config.arming_s = 0.0;
        let (outcome, summary, _) = run(&["0.5 0.5", "2 0"], config, &chip, None, 0);
        assert!(matches!(outcome, Err(BadInput::Line { line: 2, .. })));
        assert_eq!(summary.stop, "bad-input");
        assert_eq!(summary.neutral_confirmed, 2);
    }
}
