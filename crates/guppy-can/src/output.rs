//! The CAN board as the vehicle tick's [`ThrusterOutput`]: the same calls in the same order on
//! the vehicle (SocketCAN) and in the simulator (an in-memory bus to the simulated board).

use guppy_control::supervisor::BoardStatus;
use guppy_control::tick::{OutputCommand, ThrusterOutput};

use crate::bus::CanBus;
use crate::interface::{Counters, T200Interface};
use crate::monitor::DisableReasons;
use crate::time::MonoTime;

/// The interface's state after a tick, copied out for diagnostics (fixed size: the per-motor
/// counts are arrays of `MAX_MOTORS`, so the copy allocates nothing).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CanStatus {
    /// The interface's counters: send failures by kind and by motor (`motor_frames_sent`,
    /// `motor_frames_failed`) and, after shutdown, which motors' zeros the driver's queue took
    /// (`shutdown_zeros`).
    pub counters: Counters,
    /// Why output is disabled (all clear = enabled).
    pub disable_reasons: DisableReasons,
}

impl<B: CanBus> T200Interface<B> {
    fn status(&self) -> CanStatus {
        CanStatus {
            counters: *self.counters(),
            disable_reasons: self.disable_reasons(),
        }
    }
}

impl<B: CanBus> ThrusterOutput for T200Interface<B> {
    type Status = CanStatus;

    fn board_status(&mut self, now_ns: u64) -> BoardStatus {
        self.poll(MonoTime::from_ns(now_ns)).board_status()
    }

    fn update(&mut self, now_ns: u64, command: &OutputCommand<'_>) -> CanStatus {
        self.set_output_enabled(command.enabled);
        self.set_board_state(command.state);
        if command.new_input {
            self.expedite();
        }
        // `board_status` polled this tick. Errors here are the caller's (a wrong count, use
        // after shutdown) and are counted in the interface; the tick carries on.
        let _ = self.send_due(MonoTime::from_ns(now_ns), command.throttles);
        self.status()
    }

    fn shutdown(&mut self) -> CanStatus {
        T200Interface::shutdown(self);
        self.status()
    }
}
