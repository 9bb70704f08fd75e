//! The loop's calls (`update`, `write`, `poll`) allocate nothing, even while sends fail (and
//! the frames a full queue refused are retried within their slot) and the board's frames
//! arrive.
#![allow(clippy::unwrap_used, missing_docs)]

use guppy_can::codec::{EstopPolarity, EstopStatus, encode_estop, encode_heartbeat};
use guppy_can::{CanBus, CanError, CanFrame, MonoTime, T200Config, T200Interface};
use std::time::Duration;

#[global_allocator]
static GLOBAL: guppy_alloc_count::CountingAllocator = guppy_alloc_count::CountingAllocator;

/// Allocations and frees made on this thread so far.
fn allocations() -> u64 {
    let counts = guppy_alloc_count::counts();
    counts.allocations + counts.frees
}

/// A bus that fails every 7th send with ENOBUFS and every 13th with ENETDOWN, and delivers a
/// heartbeat or an e-stop frame now and then, all without a heap.
struct ScriptedBus {
    sends: u64,
    receives: u64,
}

impl CanBus for ScriptedBus {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanError> {
        self.sends += 1;
        match self.sends {
            n if n % 13 == 0 => Err(CanError::send_errno(frame.raw_id(), libc::ENETDOWN)),
            n if n % 7 == 0 => Err(CanError::send_errno(frame.raw_id(), libc::ENOBUFS)),
            _ => Ok(()),
        }
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, CanError> {
        self.receives += 1;
        let p = EstopPolarity::default();
        Ok(match self.receives % 40 {
            0 => Some(encode_heartbeat(self.receives as i32)),
            10 => Some(encode_estop(EstopStatus::Engaged, p)),
            20 => Some(encode_estop(EstopStatus::Released, p)),
            30 => Some(CanFrame::new(guppy_can::codec::estop_id(), &[]).unwrap()),
            _ => None,
        })
    }
}

#[test]
fn loop_calls_do_not_allocate() {
    let t0 = MonoTime::ZERO;
    let config = T200Config {
        zero_round_gap: Duration::ZERO,
        board_state_hz: Some(10.0),
        ..T200Config::default()
    };
    let mut iface = T200Interface::new(
        ScriptedBus {
            sends: 0,
            receives: 0,
        },
        config,
        t0,
    )
    .unwrap();
    let throttles = [0.1, -0.2, f64::NAN, 0.4, 1.5, -0.6, 0.7, -0.8];
    let mut now = t0;
    for _ in 0..100 {
        now += Duration::from_millis(1);
        iface.update(now, &throttles).unwrap();
    }
    let before = allocations();
    for i in 0..10_000u32 {
        now += Duration::from_millis(1);
        iface.update(now, &throttles).unwrap();
        if i % 100 == 0 {
            iface.write(&throttles).unwrap();
            let _ = iface.write(&throttles[..3]);
        }
    }
    let after = allocations();
    assert_eq!(after - before, 0, "allocations in the loop");
    let c = iface.counters();
    assert!(c.frames_failed > 0 && c.nan_clamped > 0 && c.board.frames > 0);
    // Frames the "full queue" refused were sent later in their slot, counted per motor.
    assert!(c.late_frames_sent > 0 && c.motor_frames_failed[..8].iter().all(|&n| n > 0));
    assert!(c.board.estop_engagements > 0 && c.receive_errors.iter().sum::<u64>() > 0);
}
