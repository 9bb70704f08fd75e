//! [`T200Interface`]: throttles to thruster frames, with the safety frames and the bus budget.

use crate::budget::{BusLoad, bus_load};
use crate::bus::CanBus;
use crate::codec::{Clamp, EstopPolarity, encode_board_state, encode_throttle};
use crate::error::{CanError, ErrorKind};
use crate::frame::{
    BOARD_STATE_ID, CanFrame, ESTOP_ID, HEARTBEAT_ID, StandardId, default_throttle_ids,
};
use crate::monitor::{
    BoardMonitor, DEFAULT_HEARTBEAT_TIMEOUT, DisableReasons, MonitorConfig, MonitorCounters,
};
use crate::motor_set::MotorSet;
use guppy_control::{MAX_MOTORS, VehicleState};
use std::fmt;
use std::time::{Duration, Instant};

use crate::time::MonoTime;

/// The rates accepted for throttle rounds and board state frames (Hz): the project's one
/// range.
pub use guppy_control::{MAX_RATE_HZ, MIN_RATE_HZ};

/// The rule text for `ids` names the controller's motor limit, which must stay 16 for it.
const _: () = assert!(
    MAX_MOTORS == 16,
    "update the `ids` rule text in T200Config::validate"
);

/// Settings of a [`T200Interface`]. All are fixed at construction.
#[derive(Debug, Clone, PartialEq)]
pub struct T200Config {
    /// Throttle frame id of each motor, in motor order. Default 0x411..=0x418 (`m0..m7`).
    pub ids: Vec<StandardId>,
    /// Throttle rounds per second sent by [`T200Interface::update`], whatever its call rate.
    /// Default 100 Hz (the board zeroes a motor after 500 ms without a frame, and updates PWM
    /// at 50 Hz).
    pub tx_hz: f64,
    /// Bus bit rate in bit/s, for the budget. Default 500 000.
    pub bitrate: u32,
    /// Rounds of zero throttle sent at start and at shutdown. Default 3.
    pub zero_rounds: u32,
    /// Pause between those rounds. Default 10 ms.
    pub zero_round_gap: Duration,
    /// After the last of those rounds, how long a motor none of whose zeros the driver's queue
    /// has taken yet is still retried (every millisecond; during the gaps too). Default 100 ms,
    /// at most 1 s. With the rounds' gaps it bounds the zeros' time: see
    /// [`T200Config::zero_bound`].
    pub zero_retry: Duration,
    /// Send the board state frame (0x201) at this rate; `None` (default) sends none.
    pub board_state_hz: Option<f64>,
    /// Disable output while the board's e-stop is engaged. Default true.
    pub estop: bool,
    /// How the e-stop payload reads. Default non-zero = engaged.
    pub estop_polarity: EstopPolarity,
    /// Disable output when the board's heartbeat is missing this long; `None` ignores it.
    /// Default 2 s.
    pub heartbeat_timeout: Option<Duration>,
    /// Most received frames handled per poll, so a flooded bus cannot stall the loop. Default 64.
    pub max_rx_per_poll: usize,
}

impl Default for T200Config {
    fn default() -> T200Config {
        T200Config {
            ids: default_throttle_ids(),
            tx_hz: 100.0,
            bitrate: 500_000,
            zero_rounds: 3,
            zero_round_gap: Duration::from_millis(10),
            zero_retry: Duration::from_millis(100),
            board_state_hz: None,
            estop: true,
            estop_polarity: EstopPolarity::default(),
            heartbeat_timeout: Some(DEFAULT_HEARTBEAT_TIMEOUT),
            max_rx_per_poll: 64,
        }
    }
}

impl T200Config {
    /// Frames per second this configuration sends in steady state (throttles + board state).
    #[must_use]
    pub fn frames_per_second(&self) -> f64 {
        self.tx_hz * self.ids.len() as f64 + self.board_state_hz.unwrap_or(0.0)
    }

    /// Longest the start or shutdown zeros take: the rounds' gaps, then `zero_retry`
    /// (120 ms at the defaults; on a bus that takes every frame, only the gaps, 20 ms).
    #[must_use]
    pub fn zero_bound(&self) -> Duration {
        self.zero_round_gap * self.zero_rounds.saturating_sub(1) + self.zero_retry
    }

    /// The worst-case bus load of this configuration's traffic.
    #[must_use]
    pub fn bus_load(&self) -> BusLoad {
        bus_load(self.frames_per_second(), self.bitrate)
    }

    /// Checks every setting and the bus budget; returns the bus load (whose verdict may be a
    /// warning) or the first broken rule.
    pub fn validate(&self) -> Result<BusLoad, CanError> {
        self.check_ids()?;
        self.check_settings()?;
        self.bus_load().check()
    }

    fn check_ids(&self) -> Result<(), CanError> {
        let count = self.ids.len();
        require(
            (1..=MAX_MOTORS).contains(&count),
            "ids",
            || count.to_string(),
            "between 1 and 16 motor ids (guppy_control::MAX_MOTORS, the controller's limit)",
        )?;
        for (i, id) in self.ids.iter().enumerate() {
            let hex = || format!("{:#05x}", id.as_raw());
            require(
                !self.ids[..i].contains(id),
                "ids",
                hex,
                "each motor needs its own id",
            )?;
            let protocol = [BOARD_STATE_ID, ESTOP_ID, HEARTBEAT_ID].contains(&id.as_raw());
            require(
                !protocol,
                "ids",
                hex,
                "0x201, 0x01b and 0x010 belong to the board protocol",
            )?;
        }
        Ok(())
    }

    fn check_settings(&self) -> Result<(), CanError> {
        const RATE: &str = "a rate in [0.1, 10000] Hz";
        // A rate's period becomes a Duration: a tiny rate would overflow it.
        let is_rate = |hz: f64| (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&hz);
        require(
            is_rate(self.tx_hz),
            "can_tx_hz",
            || self.tx_hz.to_string(),
            RATE,
        )?;
        require(
            (10_000..=1_000_000).contains(&self.bitrate),
            "can_bitrate",
            || self.bitrate.to_string(),
            "a classic CAN bit rate, 10000..=1000000 bit/s",
        )?;
        require(
            (1..=100).contains(&self.zero_rounds),
            "zero_rounds",
            || self.zero_rounds.to_string(),
            "between 1 and 100",
        )?;
        require(
            self.zero_round_gap <= Duration::from_millis(500),
            "zero_round_gap",
            || format!("{:?}", self.zero_round_gap),
            "at most 500 ms",
        )?;
        require(
            self.zero_retry <= Duration::from_secs(1),
            "zero_retry",
            || format!("{:?}", self.zero_retry),
            "at most 1 s",
        )?;
        let state_hz = self.board_state_hz.unwrap_or(MIN_RATE_HZ);
        require(
            is_rate(state_hz),
            "board_state_hz",
            || state_hz.to_string(),
            RATE,
        )?;
        require(
            !self.heartbeat_timeout.is_some_and(|t| t.is_zero()),
            "heartbeat_timeout",
            || "0".to_owned(),
            "a positive time, or none",
        )?;
        require(
            self.max_rx_per_poll > 0,
            "max_rx_per_poll",
            || "0".to_owned(),
            "at least 1",
        )
    }
}

/// `Ok` if `ok`, else the configuration error naming `field`, its value and the `rule`.
fn require(
    ok: bool,
    field: &'static str,
    value: impl FnOnce() -> String,
    rule: &'static str,
) -> Result<(), CanError> {
    if ok {
        Ok(())
    } else {
        Err(CanError::Config {
            field,
            value: value(),
            rule,
        })
    }
}

/// What one throttle round did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WriteReport {
    /// Frames queued.
    pub sent: usize,
    /// Frames that failed.
    pub failed: usize,
    /// The kind of the first failure, if any.
    pub first_error: Option<ErrorKind>,
    /// The round carried zeros because output was disabled.
    pub zeros: bool,
}

/// Counts since construction. Only ever grow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Throttle rounds attempted, zero rounds included.
    pub rounds: u64,
    /// Rounds of zeros sent at start and shutdown.
    pub safety_zero_rounds: u64,
    /// Rounds sent as zeros because output was disabled.
    pub disabled_rounds: u64,
    /// Frames queued (throttle and board state).
    pub frames_sent: u64,
    /// Frames that failed to queue.
    pub frames_failed: u64,
    /// Send failures by [`ErrorKind::index`].
    pub send_errors: [u64; ErrorKind::COUNT],
    /// Last send failure's kind.
    pub last_send_error: Option<ErrorKind>,
    /// Throttles that were NaN and were sent as 0.
    pub nan_clamped: u64,
    /// Throttles outside [-1, 1] that were clamped.
    pub out_of_range_clamped: u64,
    /// Board state frames queued.
    pub state_frames_sent: u64,
    /// Receive failures by [`ErrorKind::index`] (decode errors under [`ErrorKind::Decode`]).
    pub receive_errors: [u64; ErrorKind::COUNT],
    /// The board monitor's counts.
    pub board: MonitorCounters,
    /// Throttle frames queued, by motor (index in [`T200Config::ids`]; zero rounds included).
    pub motor_frames_sent: [u64; MAX_MOTORS],
    /// Throttle sends that failed, by motor (a frame refused, then taken later in its slot,
    /// counts here once and in `motor_frames_sent` once).
    pub motor_frames_failed: [u64; MAX_MOTORS],
    /// Throttle frames refused because the driver's queue was full and taken later in their
    /// round's slot (also in `frames_sent`).
    pub late_frames_sent: u64,
    /// What the shutdown's zeros confirmed; `None` until [`T200Interface::shutdown`] has run.
    pub shutdown_zeros: Option<ZeroReport>,
}

impl Counters {
    /// Send failures of one kind.
    #[must_use]
    pub fn send_errors_of(&self, kind: ErrorKind) -> u64 {
        self.send_errors[kind.index()]
    }

    /// Non-zero send failure counts, by kind.
    pub fn send_errors_by_kind(&self) -> impl Iterator<Item = (ErrorKind, u64)> + '_ {
        nonzero(&self.send_errors)
    }

    /// Non-zero receive failure counts, by kind.
    pub fn receive_errors_by_kind(&self) -> impl Iterator<Item = (ErrorKind, u64)> + '_ {
        nonzero(&self.receive_errors)
    }
}

/// What the start or shutdown zeros did, per motor. A motor's zero is *confirmed* once the
/// driver's queue has taken one of its zero frames (the socket accepted it): from there the
/// kernel sends it without us, though nothing here sees the board receive it (on a bus with no
/// board acking, the adapter keeps retrying it on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ZeroReport {
    /// Number of motors.
    pub motors: usize,
    /// Motors with at least one zero frame taken.
    pub confirmed: MotorSet,
    /// Zero rounds sent (every motor's frame tried once per round).
    pub rounds: u32,
    /// Time from the first zero frame to the end, retries included.
    pub elapsed: Duration,
}

impl ZeroReport {
    /// The motors none of whose zero frames was taken.
    #[must_use]
    pub fn unconfirmed(&self) -> MotorSet {
        MotorSet::first(self.motors).without(self.confirmed)
    }

    /// Whether every motor's zero was taken.
    #[must_use]
    pub fn all_confirmed(&self) -> bool {
        self.unconfirmed().is_empty()
    }
}

/// `zero confirmed on 8 of 8 motors`, or `zero confirmed on 6 of 8 motors, not on m2, m5`.
impl fmt::Display for ZeroReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "zero confirmed on {} of {} motors",
            self.confirmed.len(),
            self.motors
        )?;
        if !self.all_confirmed() {
            write!(f, ", not on {}", self.unconfirmed())?;
        }
        Ok(())
    }
}

fn nonzero(counts: &[u64; ErrorKind::COUNT]) -> impl Iterator<Item = (ErrorKind, u64)> + '_ {
    ErrorKind::ALL
        .iter()
        .zip(counts.iter())
        .filter(|(_, n)| **n > 0)
        .map(|(k, n)| (*k, *n))
}

/// Drives T200 thrusters through the board: one throttle frame per motor per round.
///
/// - **Never blocks in the loop**: [`write`](Self::write), [`poll`](Self::poll) and
///   [`update`](Self::update) only make non-blocking socket calls and allocate nothing. A failed
///   send is counted by kind and by motor, and the other motors still get their frames.
/// - **A full queue starves no motor**: a round starts with the motor after the last one whose
///   frame the driver's queue took in the previous round (`m0` while it takes them all), and a
///   frame the full queue refused (`ENOBUFS`, `EAGAIN`) is tried again at the later calls of
///   [`send_due`](Self::send_due) within the same slot (in round order, stopping at the first
///   refusal, so a queue that stays full costs one failed send per call). A queue that takes
///   `k` of `n` frames per slot serves each motor `k / n` of the rounds, in turn.
/// - **Zeros**: `zero_rounds` rounds of zeros are sent by [`new`](Self::new) and by
///   [`shutdown`](Self::shutdown), which `Drop` calls, so a panic that unwinds stops the motors
///   too. Zeros a full queue refused are retried until every motor has one taken, for at most
///   [`T200Config::zero_bound`] in all; the shutdown's result, per motor, is in
///   [`Counters::shutdown_zeros`]. While output is disabled, rounds carry zeros.
/// - **Disabled** when the board's e-stop is engaged, its heartbeat is missing (both
///   configurable) or the controller says so ([`set_output_enabled`](Self::set_output_enabled));
///   [`disable_reasons`](Self::disable_reasons) says why.
/// - **Decimated**: [`update`](Self::update) may be called at the loop rate (at least twice per
///   1 / `tx_hz`); it sends a round on a fixed 1 / `tx_hz` grid, so the average rate holds when
///   a call comes late (a missed slot follows at the next call, never closer than half a period
///   to the previous round; more than 4 periods late, missed slots are dropped). A round asked
///   for by [`expedite`](Self::expedite) may go before its slot, taking it.
/// - **Polled once per tick**: a loop that needs the board's status before computing the
///   throttles calls [`poll`](Self::poll), then [`send_due`](Self::send_due).
#[derive(Debug)]
pub struct T200Interface<B: CanBus> {
    bus: B,
    config: T200Config,
    load: BusLoad,
    monitor: BoardMonitor,
    reasons: DisableReasons,
    output_enabled: bool,
    board_state: VehicleState,
    tx_schedule: Schedule,
    state_schedule: Option<Schedule>,
    /// [`Self::expedite`] asked for an early round that has not gone yet.
    expedite: bool,
    /// The motor the next round starts with: the one after the last frame the queue took.
    next_motor: usize,
    /// Motors of the current slot's round whose frame a full queue refused, still to be sent.
    pending: MotorSet,
    counters: Counters,
    shut_down: bool,
}

#[cfg(target_os = "linux")]
impl T200Interface<crate::SocketCanBus> {
    /// Validates `config`, opens SocketCAN interface `iface` and sends the start zeros.
    pub fn open(iface: &str, config: T200Config, now: MonoTime) -> Result<Self, CanError> {
        config.validate()?;
        let bus = crate::SocketCanBus::open(iface)?;
        T200Interface::new(bus, config, now)
    }
}

impl<B: CanBus> T200Interface<B> {
    /// Validates `config` (including the bus budget: above 90 % is refused) and sends
    /// `zero_rounds` rounds of zeros. `now` starts the heartbeat clock.
    pub fn new(bus: B, config: T200Config, now: MonoTime) -> Result<Self, CanError> {
        let load = config.validate()?;
        let monitor = BoardMonitor::new(
            MonitorConfig {
                estop: config.estop,
                estop_polarity: config.estop_polarity,
                heartbeat_timeout: config.heartbeat_timeout,
            },
            now,
        );
        let mut interface = T200Interface {
            bus,
            tx_schedule: Schedule::new(Duration::from_secs_f64(1.0 / config.tx_hz)),
            state_schedule: config
                .board_state_hz
                .map(|hz| Schedule::new(Duration::from_secs_f64(1.0 / hz))),
            config,
            load,
            monitor,
            reasons: DisableReasons::default(),
            output_enabled: true,
            board_state: VehicleState::Disabled,
            expedite: false,
            next_motor: 0,
            pending: MotorSet::EMPTY,
            counters: Counters::default(),
            shut_down: false,
        };
        interface.reasons = interface.monitor.update(now);
        interface.safety_zeros();
        Ok(interface)
    }

    /// Drains frames from the board (at most `max_rx_per_poll`) and re-evaluates the disabled
    /// state at `now`. Output just disabled: the next [`send_due`](Self::send_due) sends its
    /// round of zeros at once.
    pub fn poll(&mut self, now: MonoTime) -> DisableReasons {
        let was_disabled = self.reasons.is_disabled();
        for _ in 0..self.config.max_rx_per_poll {
            match self.bus.try_receive() {
                Ok(Some(frame)) => {
                    if self.monitor.on_frame(now, &frame).is_err() {
                        self.counters.receive_errors[ErrorKind::Decode.index()] += 1;
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    self.counters.receive_errors[e.kind().index()] += 1;
                    break;
                }
            }
        }
        self.reasons = DisableReasons {
            commanded: !self.output_enabled,
            ..self.monitor.update(now)
        };
        self.counters.board = self.monitor.counters();
        if self.reasons.is_disabled() && !was_disabled {
            self.tx_schedule.restart();
        }
        self.reasons
    }

    /// Sends one round now: each motor's throttle (clamped to [-1, 1], NaN sent as 0), or zeros
    /// while disabled (as of the last [`poll`](Self::poll)). No decimation; prefer
    /// [`update`](Self::update) in a loop. The only errors are the caller's: a throttle count
    /// that differs from the number of ids (a round of zeros is sent instead) or use after
    /// shutdown.
    pub fn write(&mut self, throttles: &[f64]) -> Result<WriteReport, CanError> {
        if self.shut_down {
            return Err(CanError::ShutDown);
        }
        if throttles.len() != self.config.ids.len() {
            self.send_round(None);
            return Err(CanError::ThrottleCount {
                expected: self.config.ids.len(),
                got: throttles.len(),
            });
        }
        Ok(self.send_round(Some(throttles)))
    }

    /// The loop's call: [`poll`](Self::poll), then [`send_due`](Self::send_due).
    pub fn update(
        &mut self,
        now: MonoTime,
        throttles: &[f64],
    ) -> Result<Option<WriteReport>, CanError> {
        if self.shut_down {
            return Err(CanError::ShutDown);
        }
        self.poll(now);
        self.send_due(now, throttles)
    }

    /// After a [`poll`](Self::poll) in the same tick: the board state frame if one is due,
    /// then a throttle round if one is due at `tx_hz` (at once when output has just been
    /// disabled, early when [`expedite`](Self::expedite) asked). Returns the round's report,
    /// or `None` when no round was due; then the frames of this slot's round that a full queue
    /// refused are tried again, with `throttles` (zeros while disabled).
    pub fn send_due(
        &mut self,
        now: MonoTime,
        throttles: &[f64],
    ) -> Result<Option<WriteReport>, CanError> {
        if self.shut_down {
            return Err(CanError::ShutDown);
        }
        if let Some(schedule) = self.state_schedule.as_mut()
            && schedule.due(now, false)
        {
            self.send_board_state();
        }
        if self.tx_schedule.due(now, self.expedite) {
            self.expedite = false;
            self.write(throttles).map(Some)
        } else {
            if !self.pending.is_empty() {
                let values = (throttles.len() == self.config.ids.len()).then_some(throttles);
                self.send_pending(values);
            }
            Ok(None)
        }
    }

    /// New throttles that should not wait for the grid (the controller has just used a new
    /// input): the next round goes as soon as half a period has passed since the last one,
    /// taking the grid's next slot, so the average rate and the bus budget stay those of
    /// `tx_hz` (at most one round per slot, no two closer than half a period).
    pub fn expedite(&mut self) {
        self.expedite = true;
    }

    /// Turns output on or off for the controller's own reasons (e.g. its DISABLED state).
    /// Turned off, the next [`update`](Self::update) sends its round of zeros at once.
    pub fn set_output_enabled(&mut self, enabled: bool) {
        if self.output_enabled && !enabled {
            self.tx_schedule.restart();
        }
        self.output_enabled = enabled;
        self.reasons.commanded = !enabled;
    }

    /// The state sent in board state frames while output is enabled (DISABLED is sent while it
    /// is not). Has no effect unless `board_state_hz` is set.
    pub fn set_board_state(&mut self, state: VehicleState) {
        self.board_state = state;
    }

    /// Why output is disabled, as of the last poll (all clear = enabled).
    #[must_use]
    pub fn disable_reasons(&self) -> DisableReasons {
        self.reasons
    }

    /// Whether rounds currently carry the commanded throttles.
    #[must_use]
    pub fn is_enabled(&self) -> bool {
        !self.reasons.is_disabled()
    }

    /// Counts since construction.
    #[must_use]
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &T200Config {
        &self.config
    }

    /// The bus load of this configuration (checked at construction).
    #[must_use]
    pub fn bus_load(&self) -> BusLoad {
        self.load
    }

    /// The board monitor (last e-stop status and heartbeat).
    #[must_use]
    pub fn monitor(&self) -> &BoardMonitor {
        &self.monitor
    }

    /// The bus.
    pub fn bus(&self) -> &B {
        &self.bus
    }

    /// Sends `zero_rounds` rounds of zeros (and DISABLED in a board state frame if those are
    /// enabled) and stops; later calls do nothing. `Drop` calls this. Zeros a full queue
    /// refused are retried until every motor has one taken, for at most
    /// [`T200Config::zero_bound`] (120 ms at the defaults). Returns the final counts, with
    /// what was confirmed per motor in [`Counters::shutdown_zeros`].
    pub fn shutdown(&mut self) -> Counters {
        if !self.shut_down {
            let zeros = self.safety_zeros();
            self.counters.shutdown_zeros = Some(zeros);
            if self.state_schedule.is_some() {
                self.send_board_state_value(VehicleState::Disabled);
            }
            self.shut_down = true;
        }
        self.counters
    }

    /// One frame per motor, starting with `next_motor`; the frames a full queue refused become
    /// this slot's `pending`.
    fn send_round(&mut self, throttles: Option<&[f64]>) -> WriteReport {
        let zeros = throttles.is_none() || self.reasons.is_disabled();
        let mut report = WriteReport {
            zeros,
            ..WriteReport::default()
        };
        let values = throttles.filter(|_| !zeros);
        let n = self.config.ids.len();
        let start = self.next_motor;
        self.pending = MotorSet::EMPTY;
        for k in 0..n {
            let i = (start + k) % n;
            match self.send_throttle(i, values.map_or(0.0, |t| t[i])) {
                Ok(()) => {
                    report.sent += 1;
                    self.next_motor = (i + 1) % n;
                }
                Err(kind) => {
                    report.failed += 1;
                    report.first_error.get_or_insert(kind);
                    if kind.is_queue_full() {
                        self.pending.insert(i);
                    }
                }
            }
        }
        self.counters.rounds += 1;
        if zeros && throttles.is_some() {
            self.counters.disabled_rounds += 1;
        }
        report
    }

    /// The pending frames of this slot's round, with the current values (zeros while disabled
    /// or without `throttles`).
    fn send_pending(&mut self, throttles: Option<&[f64]>) {
        let zeros = throttles.is_none() || self.reasons.is_disabled();
        let values = throttles.filter(|_| !zeros);
        let mut pending = self.pending;
        let taken = self.send_until_refused(&mut pending, |i| values.map_or(0.0, |t| t[i]));
        self.pending = pending;
        self.counters.late_frames_sent += taken.len() as u64;
    }

    /// Tries the frames of the motors in `motors`, in round order from `next_motor`, with
    /// `throttle(i)`, until the first refusal (the queue is still full: the rest would be
    /// refused too). A frame taken, or refused for another reason than a full queue, leaves
    /// `motors`; `next_motor` moves past each frame taken. Returns the motors whose frames
    /// were taken.
    fn send_until_refused(
        &mut self,
        motors: &mut MotorSet,
        throttle: impl Fn(usize) -> f64,
    ) -> MotorSet {
        let n = self.config.ids.len();
        let start = self.next_motor;
        let tried = *motors;
        let mut taken = MotorSet::EMPTY;
        for i in (0..n)
            .map(|k| (start + k) % n)
            .filter(|&i| tried.contains(i))
        {
            match self.send_throttle(i, throttle(i)) {
                Ok(()) => {
                    motors.remove(i);
                    taken.insert(i);
                    self.next_motor = (i + 1) % n;
                }
                Err(kind) => {
                    if !kind.is_queue_full() {
                        motors.remove(i);
                    }
                    break;
                }
            }
        }
        taken
    }

    /// Motor `i`'s throttle frame (clamped, counted by motor).
    fn send_throttle(&mut self, i: usize, throttle: f64) -> Result<(), ErrorKind> {
        let (frame, clamp) = encode_throttle(self.config.ids[i], throttle);
        match clamp {
            Clamp::None => {}
            Clamp::Nan => self.counters.nan_clamped += 1,
            Clamp::OutOfRange => self.counters.out_of_range_clamped += 1,
        }
        let sent = self.send(&frame);
        match sent {
            Ok(()) => self.counters.motor_frames_sent[i] += 1,
            Err(_) => self.counters.motor_frames_failed[i] += 1,
        }
        sent
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), ErrorKind> {
        match self.bus.try_send(frame) {
            Ok(()) => {
                self.counters.frames_sent += 1;
                Ok(())
            }
            Err(e) => Err(self.count_failure(e.kind())),
        }
    }

    fn count_failure(&mut self, kind: ErrorKind) -> ErrorKind {
        self.counters.frames_failed += 1;
        self.counters.send_errors[kind.index()] += 1;
        self.counters.last_send_error = Some(kind);
        kind
    }

    fn send_board_state(&mut self) {
        let state = if self.reasons.is_disabled() {
            VehicleState::Disabled
        } else {
            self.board_state
        };
        self.send_board_state_value(state);
    }

    fn send_board_state_value(&mut self, state: VehicleState) {
        if self.send(&encode_board_state(state)).is_ok() {
            self.counters.state_frames_sent += 1;
        }
    }

    /// Zero rounds at start and shutdown, outside the loop, so they may wait: `zero_rounds`
    /// rounds `zero_round_gap` apart, each trying every motor (those with no zero taken yet
    /// first); a motor whose zero a full queue refused is retried every millisecond, during the
    /// gaps and for `zero_retry` after the last round, until one is taken. Ends by
    /// [`T200Config::zero_bound`] after the first frame, plus at most one retry pass (a sleep
    /// that overran the bound is followed by one last try, not by a wait).
    fn safety_zeros(&mut self) -> ZeroReport {
        let n = self.config.ids.len();
        let started = Instant::now();
        let mut report = ZeroReport {
            motors: n,
            ..ZeroReport::default()
        };
        // Motors whose last refusal was the queue being full: worth retrying.
        let mut retry = MotorSet::EMPTY;
        for round in 0..self.config.zero_rounds {
            if round > 0 {
                let slot = started + self.config.zero_round_gap * round;
                self.retry_zeros_until(slot, true, &mut retry, &mut report);
            }
            let unconfirmed = MotorSet::first(n).without(report.confirmed);
            let order = unconfirmed.iter().chain(report.confirmed.iter());
            for i in order {
                match self.send_throttle(i, 0.0) {
                    Ok(()) => {
                        report.confirmed.insert(i);
                        retry.remove(i);
                    }
                    Err(kind) if kind.is_queue_full() && !report.confirmed.contains(i) => {
                        retry.insert(i);
                    }
                    Err(_) => retry.remove(i),
                }
            }
            report.rounds += 1;
            self.counters.rounds += 1;
            self.counters.safety_zero_rounds += 1;
        }
        self.retry_zeros_until(
            started + self.config.zero_bound(),
            false,
            &mut retry,
            &mut report,
        );
        report.elapsed = started.elapsed();
        report
    }

    /// Retries the zeros of `retry` every millisecond until `until` (stopping each pass at the
    /// first refusal); with `wait`, sleeps out the time to `until` once `retry` is empty.
    fn retry_zeros_until(
        &mut self,
        until: Instant,
        wait: bool,
        retry: &mut MotorSet,
        report: &mut ZeroReport,
    ) {
        const STEP: Duration = Duration::from_millis(1);
        loop {
            let now = Instant::now();
            if retry.is_empty() {
                if wait && now < until {
                    std::thread::sleep(until - now);
                }
                return;
            }
            if now >= until {
                return;
            }
            std::thread::sleep(STEP.min(until - now));
            let taken = self.send_until_refused(retry, |_| 0.0);
            report.confirmed = report.confirmed.union(taken);
        }
    }
}

impl<B: CanBus> Drop for T200Interface<B> {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// When a periodic send is due. Slots are kept on a fixed grid so the average rate is the
/// configured one even when the caller runs late now and then: a missed slot is sent at the
/// next call, but never closer than half a period to the previous send (so catching up cannot
/// flood the driver's queue). More than [`Schedule::MAX_BEHIND`] periods behind, the missed
/// slots are dropped and the grid restarts from now.
#[derive(Debug, Clone, Copy)]
struct Schedule {
    period: Duration,
    next: Option<MonoTime>,
    earliest: Option<MonoTime>,
}

impl Schedule {
    const MAX_BEHIND: u32 = 4;

    fn new(period: Duration) -> Schedule {
        Schedule {
            period,
            next: None,
            earliest: None,
        }
    }

    /// The next call is due at once, and the grid restarts from it.
    fn restart(&mut self) {
        self.next = None;
        self.earliest = None;
    }

    /// Whether a send is due at `now`; if so, the slot is taken. With `early`, the next slot
    /// may be taken before its time, once per slot: only while it is at most one period away
    /// (after an early send the following slot is more than a period away until the slot
    /// taken has passed), so the rounds never outnumber the slots.
    fn due(&mut self, now: MonoTime, early: bool) -> bool {
        let Some(next) = self.next else {
            self.next = Some(now + self.period);
            self.earliest = Some(now + self.period / 2);
            return true;
        };
        if self.earliest.is_some_and(|e| now < e) {
            return false;
        }
        if now < next && !(early && now + self.period >= next) {
            return false;
        }
        self.next = Some(if now >= next + self.period * Self::MAX_BEHIND {
            now + self.period
        } else {
            next + self.period
        });
        self.earliest = Some(now + self.period / 2);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::LoopbackBus;
    use crate::codec::{EstopStatus, decode_throttle, encode_estop, encode_heartbeat};

    const MS: Duration = Duration::from_millis(1);

    fn quiet_config() -> T200Config {
        T200Config {
            zero_round_gap: Duration::ZERO,
            heartbeat_timeout: None,
            ..T200Config::default()
        }
    }

    fn throttles_of(frames: &[CanFrame]) -> Vec<(u16, f32)> {
        frames
            .iter()
            .map(|f| (f.raw_id(), decode_throttle(f).unwrap()))
            .collect()
    }

    fn round(values: [f32; 8]) -> Vec<(u16, f32)> {
        (0x411..=0x418).zip(values).collect()
    }

    #[test]
    fn start_sends_zero_rounds_then_throttles() {
        let probe = LoopbackBus::new();
        let t0 = MonoTime::ZERO;
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), t0).unwrap();
        let start = throttles_of(&probe.take_sent());
        assert_eq!(start.len(), 24);
        assert!(start.iter().all(|&(_, t)| t == 0.0));
        assert_eq!(&start[..8], &round([0.0; 8])[..]);
        let cmd = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.8];
        let report = iface.write(&cmd).unwrap();
        assert_eq!(
            report,
            WriteReport {
                sent: 8,
                ..WriteReport::default()
            }
        );
        let sent = probe.take_sent();
        assert!(sent.iter().all(|f| f.data().len() == 4));
        assert_eq!(throttles_of(&sent), round(cmd.map(|t| t as f32)));
        assert_eq!(iface.counters().frames_sent, 32);
        assert_eq!(iface.counters().rounds, 4);
    }

    #[test]
    fn clamps_and_counts_nan() {
        let probe = LoopbackBus::new();
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), MonoTime::ZERO).unwrap();
        probe.take_sent();
        iface
            .write(&[f64::NAN, 2.0, -3.0, 0.0, 1.0, -1.0, f64::INFINITY, f64::NAN])
            .unwrap();
        assert_eq!(
            throttles_of(&probe.take_sent()),
            round([0.0, 1.0, -1.0, 0.0, 1.0, -1.0, 1.0, 0.0])
        );
        assert_eq!(iface.counters().nan_clamped, 2);
        assert_eq!(iface.counters().out_of_range_clamped, 3);
    }

    #[test]
    fn failed_send_is_counted_and_others_still_sent() {
        let probe = LoopbackBus::new();
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), MonoTime::ZERO).unwrap();
        probe.take_sent();
        probe.state().failing_ids.push((0x413, libc::ENOBUFS));
        let report = iface.write(&[0.5; 8]).unwrap();
        assert_eq!(report.sent, 7);
        assert_eq!(report.failed, 1);
        assert_eq!(report.first_error, Some(ErrorKind::NoBufferSpace));
        let ids: Vec<u16> = probe.take_sent().iter().map(CanFrame::raw_id).collect();
        assert_eq!(ids, vec![0x411, 0x412, 0x414, 0x415, 0x416, 0x417, 0x418]);
        assert_eq!(iface.counters().send_errors_of(ErrorKind::NoBufferSpace), 1);
        probe.state().failing_ids.clear();
        probe.set_send_errno(Some(libc::ENETDOWN));
        let report = iface.write(&[0.5; 8]).unwrap();
        assert_eq!((report.sent, report.failed), (0, 8));
        probe.set_send_errno(None);
        assert_eq!(iface.write(&[0.5; 8]).unwrap().sent, 8);
        let c = iface.counters();
        assert_eq!(c.send_errors_of(ErrorKind::NetworkDown), 8);
        assert_eq!(c.frames_failed, 9);
        assert_eq!(c.last_send_error, Some(ErrorKind::NetworkDown));
        assert_eq!(
            c.send_errors_by_kind().collect::<Vec<_>>(),
            vec![(ErrorKind::NetworkDown, 8), (ErrorKind::NoBufferSpace, 1)]
        );
    }

    /// A round starts after the last motor the queue took; a refusal that is not the queue
    /// being full (here a link error on m7) is not retried within the slot.
    #[test]
    fn rounds_resume_after_the_last_frame_taken() {
        let probe = LoopbackBus::new();
        let t0 = MonoTime::ZERO;
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), t0).unwrap();
        probe.take_sent();
        probe.set_queue(Some(crate::bus::TxQueue::new(3)));
        let ids = |frames: Vec<CanFrame>| -> Vec<u16> {
            frames.iter().map(|f| f.raw_id() - 0x411).collect()
        };
        iface.update(t0, &[0.1; 8]).unwrap();
        assert_eq!(ids(probe.take_sent()), vec![0, 1, 2]);
        probe.drain(3);
        // Within the slot: the refused frames go as room appears, in round order.
        iface.update(t0 + MS, &[0.1; 8]).unwrap();
        assert_eq!(ids(probe.take_sent()), vec![3, 4, 5]);
        probe.drain(3);
        iface.update(t0 + 10 * MS, &[0.1; 8]).unwrap();
        assert_eq!(
            ids(probe.take_sent()),
            vec![6, 7, 0],
            "the next round starts at m6"
        );
        assert_eq!(iface.counters().late_frames_sent, 3);
        probe.set_queue(None);
        probe.state().failing_ids.push((0x418, libc::ENETDOWN));
        iface.update(t0 + 20 * MS, &[0.1; 8]).unwrap();
        assert_eq!(ids(probe.take_sent()), vec![1, 2, 3, 4, 5, 6, 0]);
        iface.update(t0 + 21 * MS, &[0.1; 8]).unwrap();
        assert!(
            probe.take_sent().is_empty(),
            "a link error waits for the next round"
        );
        let c = iface.counters();
        // m7: refused by the full queue in the first round, then the link error.
        assert_eq!(c.motor_frames_failed[7], 2);
        // 5 refused in each queue-full round, 1 retry (m6) and the link error.
        assert_eq!(c.frames_failed, 5 + 1 + 5 + 1);
    }

    #[test]
    fn wrong_throttle_count_sends_zeros() {
        let probe = LoopbackBus::new();
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), MonoTime::ZERO).unwrap();
        probe.take_sent();
        let e = iface.write(&[0.5; 3]).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Usage);
        assert_eq!(throttles_of(&probe.take_sent()), round([0.0; 8]));
    }

    #[test]
    fn shutdown_and_drop_send_zeros() {
        let probe = LoopbackBus::new();
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), MonoTime::ZERO).unwrap();
        iface.write(&[0.5; 8]).unwrap();
        probe.take_sent();
        assert_eq!(iface.counters().shutdown_zeros, None);
        let counters = iface.shutdown();
        assert_eq!(counters.safety_zero_rounds, 6);
        let zeros = counters.shutdown_zeros.unwrap();
        assert_eq!((zeros.motors, zeros.rounds), (8, 3));
        assert!(zeros.all_confirmed());
        assert_eq!(
            counters.motor_frames_sent[..8],
            [7; 8],
            "3 + 1 + 3 frames each"
        );
        let end = throttles_of(&probe.take_sent());
        assert_eq!(end.len(), 24);
        assert!(end.iter().all(|&(_, t)| t == 0.0));
        assert!(matches!(iface.write(&[0.5; 8]), Err(CanError::ShutDown)));
        iface.shutdown();
        drop(iface);
        assert!(probe.take_sent().is_empty(), "shutdown runs once");

        let iface = T200Interface::new(probe.clone(), quiet_config(), MonoTime::ZERO).unwrap();
        probe.take_sent();
        drop(iface);
        assert_eq!(probe.take_sent().len(), 24);
    }

    #[test]
    fn panic_path_sends_zeros() {
        let probe = LoopbackBus::new();
        let inner = probe.clone();
        let result = std::panic::catch_unwind(move || {
            let mut iface = T200Interface::new(inner, quiet_config(), MonoTime::ZERO).unwrap();
            iface.write(&[0.9; 8]).unwrap();
            panic!("controller bug");
        });
        assert!(result.is_err());
        let sent = throttles_of(&probe.take_sent());
        assert_eq!(sent.len(), 24 + 8 + 24);
        assert!(sent[sent.len() - 24..].iter().all(|&(_, t)| t == 0.0));
    }

    #[test]
    fn update_decimates_to_tx_hz() {
        let probe = LoopbackBus::new();
        let t0 = MonoTime::ZERO;
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), t0).unwrap();
        probe.take_sent();
        // A 1 kHz loop for 1 s sends 100 rounds at 100 Hz.
        let mut rounds = 0;
        for tick in 0..1000u32 {
            if iface.update(t0 + tick * MS, &[0.2; 8]).unwrap().is_some() {
                rounds += 1;
            }
        }
        assert_eq!(rounds, 100);
        assert_eq!(probe.take_sent().len(), 800);
    }

    #[test]
    fn schedule_catches_up_short_stalls_and_drops_long_ones() {
        let t0 = MonoTime::ZERO;
        let mut s = Schedule::new(10 * MS);
        assert!(s.due(t0, false));
        assert!(!s.due(t0 + 9 * MS, false));
        // 25 ms late: the missed slots follow, at least 5 ms apart, then the grid goes on.
        assert!(s.due(t0 + 35 * MS, false));
        assert!(
            !s.due(t0 + 36 * MS, false),
            "no two sends closer than half a period"
        );
        assert!(s.due(t0 + 40 * MS, false));
        assert!(s.due(t0 + 45 * MS, false));
        assert!(!s.due(t0 + 49 * MS, false));
        assert!(s.due(t0 + 50 * MS, false));
        assert!(
            s.due(t0 + 55 * MS, false),
            "slot 50 ms, the last one missed"
        );
        assert_eq!(s.next, Some(t0 + 60 * MS));
        assert!(!s.due(t0 + 59 * MS, false));
        assert!(s.due(t0 + 60 * MS, false));
        // Far behind: no burst, the grid restarts from now.
        assert!(s.due(t0 + 500 * MS, false));
        assert_eq!(s.next, Some(t0 + 510 * MS));
        s.restart();
        assert!(s.due(t0 + 501 * MS, false));
    }

    /// An early round (new input) goes once half a period has passed since the last round and
    /// takes the next slot: the grid's slot after it is skipped, and asked every tick the rate
    /// stays at `tx_hz`.
    #[test]
    fn expedited_rounds_go_early_but_keep_the_rate_and_spacing() {
        let probe = LoopbackBus::new();
        let t0 = MonoTime::ZERO;
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), t0).unwrap();
        probe.take_sent();
        // Whether a round went at `ms` (ms), with an early round asked for or not.
        let call = |iface: &mut T200Interface<LoopbackBus>, ms: u32, early: bool| {
            if early {
                iface.expedite();
            }
            let now = t0 + ms * MS;
            iface.poll(now);
            iface.send_due(now, &[0.2; 8]).unwrap().is_some()
        };
        let script = [
            (0, false),
            (10, false),
            (12, true),
            (14, false),
            (15, false),
            (20, false),
            (29, false),
            (30, false),
        ];
        let sent_at: Vec<u32> = script
            .into_iter()
            .filter(|&(ms, early)| call(&mut iface, ms, early))
            .map(|(ms, _)| ms)
            .collect();
        assert_eq!(
            sent_at,
            vec![0, 10, 15, 30],
            "12 asked, 15 sent, slot 20 taken"
        );
        let sent_at: Vec<u32> = (31..1031)
            .filter(|&ms| call(&mut iface, ms, true))
            .collect();
        assert!(
            (100..=101).contains(&sent_at.len()),
            "{} rounds in 1 s",
            sent_at.len()
        );
        assert!(sent_at.windows(2).all(|w| w[1] - w[0] >= 5), "{sent_at:?}");
    }

    #[test]
    fn update_keeps_the_average_rate_when_called_late() {
        let probe = LoopbackBus::new();
        let t0 = MonoTime::ZERO;
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), t0).unwrap();
        probe.take_sent();
        // Called every 5 ms, but every 20th call comes 17 ms late.
        let mut now = t0;
        let mut rounds = 0;
        for call in 0..400u32 {
            now += if call % 20 == 19 { 22 * MS } else { 5 * MS };
            if iface.update(now, &[0.2; 8]).unwrap().is_some() {
                rounds += 1;
            }
        }
        let elapsed = (now - t0).as_secs_f64();
        let rate = f64::from(rounds) / elapsed;
        assert!((rate - 100.0).abs() < 1.5, "rate {rate} over {elapsed} s");
    }

    #[test]
    fn estop_gives_zeros_until_released() {
        let probe = LoopbackBus::new();
        let t0 = MonoTime::ZERO;
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), t0).unwrap();
        probe.take_sent();
        let p = EstopPolarity::default();
        iface.update(t0, &[0.5; 8]).unwrap();
        probe.inject(encode_estop(EstopStatus::Engaged, p));
        // Disabling sends zeros at once, without waiting for the next 10 ms slot.
        let report = iface.update(t0 + MS, &[0.5; 8]).unwrap().unwrap();
        assert!(report.zeros);
        assert!(!iface.is_enabled());
        assert!(iface.disable_reasons().estop_engaged);
        for tick in 2..50u32 {
            iface.update(t0 + tick * MS, &[0.5; 8]).unwrap();
        }
        probe.inject(encode_estop(EstopStatus::Released, p));
        for tick in 50..100u32 {
            iface.update(t0 + tick * MS, &[0.5; 8]).unwrap();
        }
        let sent = throttles_of(&probe.take_sent());
        let values: Vec<f32> = sent.iter().map(|&(_, t)| t).collect();
        assert!(values[..8].iter().all(|&t| t == 0.5));
        assert!(values[8..8 * 6].iter().all(|&t| t == 0.0), "{values:?}");
        assert!(values[values.len() - 8..].iter().all(|&t| t == 0.5));
        assert_eq!(iface.counters().board.estop_engagements, 1);
        assert!(iface.counters().disabled_rounds >= 5);
    }

    #[test]
    fn heartbeat_loss_disables() {
        let probe = LoopbackBus::new();
        let t0 = MonoTime::ZERO;
        let config = T200Config {
            heartbeat_timeout: Some(2000 * MS),
            ..quiet_config()
        };
        let mut iface = T200Interface::new(probe.clone(), config, t0).unwrap();
        probe.take_sent();
        assert!(
            iface.update(t0, &[0.5; 8]).unwrap().unwrap().zeros,
            "no heartbeat yet"
        );
        probe.inject(encode_heartbeat(10));
        assert!(
            !iface
                .update(t0 + 10 * MS, &[0.5; 8])
                .unwrap()
                .unwrap()
                .zeros
        );
        assert!(
            !iface
                .update(t0 + 2000 * MS, &[0.5; 8])
                .unwrap()
                .unwrap()
                .zeros
        );
        let report = iface.update(t0 + 2020 * MS, &[0.5; 8]).unwrap().unwrap();
        assert!(report.zeros);
        assert!(
            iface
                .disable_reasons()
                .to_string()
                .contains("heartbeat lost")
        );
        assert_eq!(iface.counters().board.heartbeat_losses, 1);
    }

    #[test]
    fn commanded_disable_and_board_state_frames() {
        let probe = LoopbackBus::new();
        let t0 = MonoTime::ZERO;
        let config = T200Config {
            board_state_hz: Some(10.0),
            ..quiet_config()
        };
        let mut iface = T200Interface::new(probe.clone(), config, t0).unwrap();
        probe.take_sent();
        iface.set_board_state(VehicleState::Teleop);
        for tick in 0..100u32 {
            iface.update(t0 + tick * MS, &[0.5; 8]).unwrap();
        }
        iface.set_output_enabled(false);
        for tick in 100..200u32 {
            iface.update(t0 + tick * MS, &[0.5; 8]).unwrap();
        }
        let sent = probe.take_sent();
        let states: Vec<i32> = sent
            .iter()
            .filter(|f| f.raw_id() == BOARD_STATE_ID)
            .map(|f| crate::codec::decode_board_state(f).unwrap())
            .collect();
        assert_eq!(states, vec![4, 5]);
        let last = throttles_of(&sent[sent.len() - 8..]);
        assert_eq!(last, round([0.0; 8]));
        assert!(iface.disable_reasons().commanded);
        drop(iface);
        let end = probe.take_sent();
        assert_eq!(
            end.last()
                .map(|f| crate::codec::decode_board_state(f).unwrap()),
            Some(5)
        );
    }

    /// The controller turning output off (its watchdog, its state) zeroes the motors in the same
    /// call, not at the next slot of the 100 Hz grid.
    #[test]
    fn commanded_disable_sends_zeros_at_once() {
        let probe = LoopbackBus::new();
        let t0 = MonoTime::ZERO;
        let mut iface = T200Interface::new(probe.clone(), quiet_config(), t0).unwrap();
        for tick in 0..=104u32 {
            iface.update(t0 + tick * MS, &[0.5; 8]).unwrap();
        }
        probe.take_sent();
        iface.set_output_enabled(false);
        let report = iface.update(t0 + 105 * MS, &[0.5; 8]).unwrap();
        assert!(
            report.is_some_and(|r| r.zeros),
            "a round of zeros at 105 ms"
        );
        assert_eq!(throttles_of(&probe.take_sent()), round([0.0; 8]));
    }

    #[test]
    fn config_is_validated() {
        let bad = |config: T200Config| {
            T200Interface::new(LoopbackBus::new(), config, MonoTime::ZERO).unwrap_err()
        };
        // Rates whose period would overflow a Duration are refused, not a panic.
        for tx_hz in [1e-300, 0.0, -1.0, f64::NAN, f64::INFINITY] {
            bad(T200Config {
                tx_hz,
                ..quiet_config()
            });
        }
        bad(T200Config {
            board_state_hz: Some(1e-300),
            ..quiet_config()
        });
        let id = |raw| StandardId::new(raw).unwrap();
        let e = bad(T200Config {
            ids: vec![],
            ..quiet_config()
        });
        assert!(e.to_string().contains("`ids`"), "{e}");
        // One more motor than the controller drives is refused; exactly that many is not.
        let ids = |count: u16| (0..count).map(|i| id(0x411 + i)).collect::<Vec<_>>();
        let e = bad(T200Config {
            ids: ids(MAX_MOTORS as u16 + 1),
            ..quiet_config()
        });
        assert!(e.to_string().contains("between 1 and 16 motor ids"), "{e}");
        T200Config {
            ids: ids(MAX_MOTORS as u16),
            ..quiet_config()
        }
        .validate()
        .expect("16 motors are within the limit");
        let e = bad(T200Config {
            ids: vec![id(0x411), id(0x411)],
            ..quiet_config()
        });
        assert!(e.to_string().contains("own id"), "{e}");
        let e = bad(T200Config {
            ids: vec![id(0x201)],
            ..quiet_config()
        });
        assert!(e.to_string().contains("board protocol"), "{e}");
        let e = bad(T200Config {
            tx_hz: 0.0,
            ..quiet_config()
        });
        assert!(e.to_string().contains("can_tx_hz"), "{e}");
        let e = bad(T200Config {
            tx_hz: f64::NAN,
            ..quiet_config()
        });
        assert!(e.to_string().contains("can_tx_hz"), "{e}");
        let e = bad(T200Config {
            bitrate: 0,
            ..quiet_config()
        });
        assert!(e.to_string().contains("can_bitrate"), "{e}");
        let e = bad(T200Config {
            zero_rounds: 0,
            ..quiet_config()
        });
        assert!(e.to_string().contains("zero_rounds"), "{e}");
        let e = bad(T200Config {
            zero_retry: Duration::from_secs(2),
            ..quiet_config()
        });
        assert!(e.to_string().contains("zero_retry"), "{e}");
        let e = bad(T200Config {
            zero_round_gap: Duration::from_secs(1),
            ..quiet_config()
        });
        assert!(e.to_string().contains("zero_round_gap"), "{e}");
        for hz in [0.0, f64::NAN, 20_000.0] {
            let e = bad(T200Config {
                board_state_hz: Some(hz),
                ..quiet_config()
            });
            assert!(e.to_string().contains("board_state_hz"), "{e}");
        }
        let e = bad(T200Config {
            heartbeat_timeout: Some(Duration::ZERO),
            ..quiet_config()
        });
        assert!(e.to_string().contains("heartbeat_timeout"), "{e}");
        let e = bad(T200Config {
            max_rx_per_poll: 0,
            ..quiet_config()
        });
        assert!(e.to_string().contains("max_rx_per_poll"), "{e}");
        // 8 motors at 1 kHz would need 152 % of a 500 kbit/s bus.
        let e = bad(T200Config {
            tx_hz: 1000.0,
            ..quiet_config()
        });
        assert!(matches!(e, CanError::BusOverload { .. }), "{e}");
        assert!(e.to_string().contains("152.0 %"), "{e}");
        // 400 Hz is 60.8 %: allowed, with a warning verdict.
        let load = T200Config {
            tx_hz: 400.0,
            ..quiet_config()
        }
        .validate()
        .unwrap();
        assert_eq!(load.verdict(), crate::BusVerdict::Warn);
    }
}
