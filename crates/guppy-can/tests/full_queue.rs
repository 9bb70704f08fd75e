//! Issue 24, item 11: the driver's transmit queue full (a slow adapter, a bus with no board
//! acking), on the in-memory bus behind a small [`TxQueue`]: no motor is starved round after
//! round, the failures are counted per motor, and the shutdown's zeros end within their bound
//! and say which motors they reached. `--nocapture` prints the per-motor figures.
#![allow(clippy::unwrap_used, missing_docs)]

use guppy_can::{LoopbackBus, MonoTime, T200Config, T200Interface, TxQueue, ZeroReport};
use std::time::{Duration, Instant};

const MOTORS: usize = 8;
const MS: Duration = Duration::from_millis(1);
/// 1 s of a 1 kHz loop at the default 100 Hz rounds.
const TICKS: u32 = 1000;
const ROUNDS: u64 = 100;

fn quiet_config() -> T200Config {
    T200Config {
        zero_round_gap: Duration::ZERO,
        heartbeat_timeout: None,
        ..T200Config::default()
    }
}

/// Per motor over the run: frames the queue took (from the bus's own record, by id) and the
/// interface's counts of frames sent and sends failed.
struct PerMotor {
    on_bus: [u64; MOTORS],
    sent: [u64; MOTORS],
    failed: [u64; MOTORS],
    /// The longest run of consecutive rounds in which a motor got no frame.
    longest_gap_rounds: [u64; MOTORS],
}

/// A 1 kHz loop for 1 s on a queue of `capacity` frames; before tick `t` the queue drains
/// `drain(t)` frames. The start zeros go before the queue is there.
fn run(capacity: usize, drain: impl Fn(u32) -> usize) -> PerMotor {
    let probe = LoopbackBus::new();
    let t0 = MonoTime::ZERO;
    let mut iface = T200Interface::new(probe.clone(), quiet_config(), t0).unwrap();
    probe.take_sent();
    let before = *iface.counters();
    probe.set_queue(Some(TxQueue::new(capacity)));
    let mut on_bus = [0u64; MOTORS];
    let mut last_round = [0u64; MOTORS];
    let mut longest_gap_rounds = [0u64; MOTORS];
    for tick in 0..TICKS {
        probe.drain(drain(tick));
        iface.update(t0 + tick * MS, &[0.3; MOTORS]).unwrap();
        // The round this tick belongs to (rounds go every 10 ms, at ticks 0, 10, ...).
        let round = u64::from(tick / 10) + 1;
        for frame in probe.take_sent() {
            let i = usize::from(frame.raw_id() - 0x411);
            on_bus[i] += 1;
            longest_gap_rounds[i] = longest_gap_rounds[i].max(round - last_round[i] - 1);
            last_round[i] = round;
        }
    }
    for i in 0..MOTORS {
        longest_gap_rounds[i] = longest_gap_rounds[i].max(ROUNDS - last_round[i]);
    }
    let c = iface.counters();
    assert_eq!(c.rounds - before.rounds, ROUNDS, "one round per 10 ms slot");
    let delta = |now: &[u64; 16], then: &[u64; 16]| std::array::from_fn(|i| now[i] - then[i]);
    PerMotor {
        on_bus,
        sent: delta(&c.motor_frames_sent, &before.motor_frames_sent),
        failed: delta(&c.motor_frames_failed, &before.motor_frames_failed),
        longest_gap_rounds,
    }
}

fn spread(values: &[u64]) -> u64 {
    values.iter().max().unwrap() - values.iter().min().unwrap()
}

fn print(name: &str, m: &PerMotor) {
    println!("{name}: over {ROUNDS} rounds, per motor m0..m7");
    println!("  frames on the bus {:?}", m.on_bus);
    println!("  sent (counted)    {:?}", m.sent);
    println!("  failed (counted)  {:?}", m.failed);
    println!("  longest gap       {:?} rounds", m.longest_gap_rounds);
}

/// Room for 3 of the 8 frames per round, and none in between (the queue drains all at once,
/// just before each round's slot, then stays full): each round starts where the last stopped
/// getting through, so every motor gets 3/8 of the rounds, never more than 2 in a row without a
/// frame, and the failures (the round's own and one retry per tick that finds the queue still
/// full) are shared out too. Before the fix, m0..m2 got all 100 rounds and m3..m7 none.
#[test]
fn a_queue_with_room_for_three_frames_per_round_serves_every_motor_in_turn() {
    let m = run(3, |tick| if tick % 10 == 0 { 3 } else { 0 });
    print("room for 3 per round", &m);
    assert_eq!(m.on_bus, m.sent, "the counts match the bus");
    assert_eq!(m.on_bus.iter().sum::<u64>(), 3 * ROUNDS);
    assert!(
        m.on_bus.iter().all(|&n| n == 37 || n == 38),
        "{:?}",
        m.on_bus
    );
    assert!(
        m.longest_gap_rounds.iter().all(|&g| g <= 2),
        "{:?}",
        m.longest_gap_rounds
    );
    // Each round refuses 5 frames; each of the 9 other ticks of the slot retries the next
    // pending frame once: 1400 failures, about 175 per motor.
    assert_eq!(m.failed.iter().sum::<u64>(), 14 * ROUNDS);
    assert!(spread(&m.failed) <= 10, "{:?}", m.failed);
}

/// A queue of 4 frames that drains one every 2 ms (5 frames per 10 ms slot, 8 wanted): the
/// round takes what fits and the rest of the slot's calls send the refused frames as room
/// appears, so the bus carries all it can (5 per round) and every motor gets 5/8 of it.
/// Before the fix, m0..m3 got every round and m4..m7 none.
#[test]
fn a_queue_draining_slower_than_the_rounds_is_shared_out() {
    let m = run(4, |tick| usize::from(tick % 2 == 1));
    print("queue of 4 draining 1 frame per 2 ms", &m);
    assert_eq!(m.on_bus, m.sent);
    let total: u64 = m.on_bus.iter().sum();
    assert!(
        (496..=504).contains(&total),
        "the bus carries what drains: {total}"
    );
    assert!(spread(&m.on_bus) <= 1, "{:?}", m.on_bus);
    assert!(
        m.longest_gap_rounds.iter().all(|&g| g <= 2),
        "{:?}",
        m.longest_gap_rounds
    );
    assert!(spread(&m.failed) <= 10, "{:?}", m.failed);
}

/// A round bigger than the queue (16 motors, a queue of 10 that drains 5 frames per ms, as a
/// 500 kbit/s bus does): the frames refused at the round's burst go at the next tick, so every
/// motor gets every round.
#[test]
fn a_round_bigger_than_the_queue_is_finished_within_its_slot() {
    let probe = LoopbackBus::new();
    let config = T200Config {
        ids: guppy_can::frame::throttle_ids(16).unwrap(),
        ..quiet_config()
    };
    let t0 = MonoTime::ZERO;
    let mut iface = T200Interface::new(probe.clone(), config, t0).unwrap();
    probe.take_sent();
    let before = *iface.counters();
    probe.set_queue(Some(TxQueue::new(10)));
    for tick in 0..TICKS {
        probe.drain(5);
        iface.update(t0 + tick * MS, &[0.3; 16]).unwrap();
    }
    let c = iface.counters();
    let sent: Vec<u64> = (0..16)
        .map(|i| c.motor_frames_sent[i] - before.motor_frames_sent[i])
        .collect();
    println!(
        "16 motors, queue of 10: sent {sent:?}, {} late",
        c.late_frames_sent
    );
    assert!(sent.iter().all(|&n| n == ROUNDS), "{sent:?}");
    assert_eq!(c.late_frames_sent, 6 * ROUNDS, "6 of 16 go a tick late");
}

/// The shutdown with the default zero rounds (3, 10 ms apart) and retry time (100 ms), the
/// bus made hostile by `hostile` just before it; the report and the time `shutdown` took.
fn shut_down(probe: &LoopbackBus, hostile: impl FnOnce(&LoopbackBus)) -> (ZeroReport, Duration) {
    let config = T200Config {
        heartbeat_timeout: None,
        ..T200Config::default()
    };
    let mut iface = T200Interface::new(probe.clone(), config, MonoTime::ZERO).unwrap();
    iface.write(&[0.5; MOTORS]).unwrap();
    probe.take_sent();
    let bound = iface.config().zero_bound();
    assert_eq!(bound, Duration::from_millis(120));
    hostile(probe);
    let started = Instant::now();
    let counters = iface.shutdown();
    let took = started.elapsed();
    let report = counters.shutdown_zeros.expect("the shutdown's report");
    println!("{report} in {took:?} (bound {bound:?})");
    assert_eq!(report.rounds, 3);
    assert!(report.elapsed <= took);
    // Bounded: nothing is tried after the bound but the pass after the last sleep; the slack
    // is for a loaded machine's late wake-ups, not for work.
    assert!(took < bound + Duration::from_millis(500), "{took:?}");
    (report, took)
}

/// A bus that takes nothing (a queue that is full and never drains: no board acking): the
/// zeros are retried until the bound, no longer, and every motor is reported unconfirmed.
#[test]
fn shutdown_on_a_bus_that_refuses_everything_ends_at_its_bound_with_nothing_confirmed() {
    let probe = LoopbackBus::new();
    // No room at all: every send is refused with ENOBUFS.
    let (report, _) = shut_down(&probe, |probe| probe.set_queue(Some(TxQueue::new(0))));
    assert!(probe.take_sent().is_empty());
    assert_eq!(report.confirmed.len(), 0);
    assert_eq!(report.unconfirmed().len(), MOTORS);
    assert_eq!(
        report.to_string(),
        "zero confirmed on 0 of 8 motors, not on m0, m1, m2, m3, m4, m5, m6, m7"
    );
    let bound = T200Config::default().zero_bound();
    assert!(
        report.elapsed >= bound,
        "retried until the bound: {:?}",
        report.elapsed
    );
}

/// Only some ids refused (full-queue errors for m2 and m5, a link error for m7): the others'
/// zeros are taken in the first round and the report names exactly the refused ones.
#[test]
fn shutdown_names_exactly_the_motors_whose_zeros_were_refused() {
    let probe = LoopbackBus::new();
    let (report, _) = shut_down(&probe, |probe| {
        probe.state().failing_ids.extend([
            (0x413, libc::ENOBUFS),
            (0x416, libc::ENOBUFS),
            (0x418, libc::ENETDOWN),
        ]);
    });
    assert_eq!(
        report.unconfirmed().iter().collect::<Vec<_>>(),
        vec![2, 5, 7]
    );
    assert_eq!(
        report.to_string(),
        "zero confirmed on 5 of 8 motors, not on m2, m5, m7"
    );
    assert_eq!(
        probe.take_sent().len(),
        5 * 3,
        "three rounds of the five others"
    );
}

/// A slow queue (2 frames, draining one per ms): every motor's zero is taken, within the
/// bound.
#[test]
fn shutdown_on_a_slow_queue_confirms_every_motor() {
    let probe = LoopbackBus::new();
    let (report, _) = shut_down(&probe, |probe| {
        probe.set_queue(Some(TxQueue::new(2).draining(1000.0)));
    });
    assert_eq!(report.to_string(), "zero confirmed on 8 of 8 motors");
}
