//! The [`CanBus`] trait the [`crate::T200Interface`] drives, and its backends that need no
//! kernel: the in-memory [`LoopbackBus`] and the [`EmbeddedCanBus`] adapter for any
//! `embedded-can` driver. The SocketCAN backend is [`crate::SocketCanBus`].

use crate::error::CanError;
use crate::frame::CanFrame;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// A CAN bus seen by the thruster interface: send and receive one frame, never blocking.
///
/// For backend authors: `try_send` must return at once (a full queue is an error of kind
/// [`crate::ErrorKind::NoBufferSpace`] or [`crate::ErrorKind::WouldBlock`], not a wait), and
/// `try_receive` returns `Ok(None)` when nothing is waiting. Only frames from the board need to
/// be delivered (ids 0x01B and 0x010); a backend may filter the rest out.
pub trait CanBus {
    /// Queues `frame` for sending without blocking.
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanError>;

    /// Takes one received frame if one is waiting, without blocking.
    fn try_receive(&mut self) -> Result<Option<CanFrame>, CanError>;
}

impl<T: CanBus + ?Sized> CanBus for &mut T {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanError> {
        (**self).try_send(frame)
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, CanError> {
        (**self).try_receive()
    }
}

impl<T: CanBus + ?Sized> CanBus for Box<T> {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanError> {
        (**self).try_send(frame)
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, CanError> {
        (**self).try_receive()
    }
}

/// What a [`LoopbackBus`] holds; shared by all its clones.
#[derive(Debug, Default)]
pub struct LoopbackState {
    /// Every frame sent successfully, in order.
    pub sent: Vec<CanFrame>,
    /// Frames waiting to be received, oldest first.
    pub inbox: VecDeque<CanFrame>,
    /// While set, every send fails with this `errno` (e.g. `libc::ENETDOWN` for a link down).
    pub send_errno: Option<i32>,
    /// Sends of these ids fail with the paired `errno` (e.g. one motor's frames refused).
    pub failing_ids: Vec<(u16, i32)>,
    /// The next receive fails once with this `errno`.
    pub receive_errno: Option<i32>,
    /// A driver's transmit queue of a few frames; `None` (default): room for every frame.
    pub queue: Option<TxQueue>,
}

/// The transmit queue of a slow adapter or of a bus nobody acks, as a [`LoopbackBus`] models
/// it: it holds at most `capacity` frames, and a send while it is full fails with `ENOBUFS`,
/// as a SocketCAN send does when the interface's queue is full. A frame it accepts is recorded
/// in [`LoopbackState::sent`] at once (that is the order frames reach the bus) and occupies a
/// place until the queue drains it: when told ([`LoopbackBus::drain`]), or at `drain_per_s`
/// frames per second of wall-clock time (0: only when told; a queue that never drains is a bus
/// with no board acking).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TxQueue {
    /// Most frames held.
    pub capacity: usize,
    /// Frames held now.
    pub held: usize,
    /// Frames drained per second of wall-clock time (0 = only by [`LoopbackBus::drain`]).
    pub drain_per_s: f64,
    /// From when the time drain is counted (the last whole frame drained, or the queue
    /// becoming busy).
    since: Option<Instant>,
}

impl TxQueue {
    /// An empty queue of `capacity` frames that drains only when told.
    #[must_use]
    pub fn new(capacity: usize) -> TxQueue {
        TxQueue {
            capacity,
            held: 0,
            drain_per_s: 0.0,
            since: None,
        }
    }

    /// The same queue draining `per_s` frames per second of wall-clock time on its own.
    #[must_use]
    pub fn draining(self, per_s: f64) -> TxQueue {
        TxQueue {
            drain_per_s: per_s,
            ..self
        }
    }

    /// Takes `frames` off the queue (as the wire does).
    pub fn drain(&mut self, frames: usize) {
        self.held = self.held.saturating_sub(frames);
        if self.held == 0 {
            // An idle queue banks no drain for later.
            self.since = None;
        }
    }

    /// Drains what the time since the queue became busy (or last drained a frame) allows,
    /// then says whether a frame fits.
    fn accepts(&mut self, now: Instant) -> bool {
        if let Some(since) = self.since
            && self.drain_per_s > 0.0
        {
            let whole =
                (now.saturating_duration_since(since).as_secs_f64() * self.drain_per_s).floor();
            if whole >= 1.0 {
                self.drain(whole as usize);
                if self.since.is_some() {
                    self.since = Some(since + Duration::from_secs_f64(whole / self.drain_per_s));
                }
            }
        }
        self.held < self.capacity
    }

    /// Holds one more frame.
    fn push(&mut self, now: Instant) {
        self.held += 1;
        self.since.get_or_insert(now);
    }
}

/// An in-memory bus for tests and simulation: records what is sent, delivers what is injected,
/// and fails on demand. Clones share one state, so a test keeps a clone to look and inject while
/// the interface owns another.
#[derive(Debug, Clone, Default)]
pub struct LoopbackBus {
    state: Arc<Mutex<LoopbackState>>,
}

impl LoopbackBus {
    /// An empty bus with no faults.
    #[must_use]
    pub fn new() -> LoopbackBus {
        LoopbackBus::default()
    }

    /// Locks and returns the shared state (a poisoned lock is taken over: it is test data).
    pub fn state(&self) -> MutexGuard<'_, LoopbackState> {
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Queues `frame` to be received, as if the board had sent it.
    pub fn inject(&self, frame: CanFrame) {
        self.state().inbox.push_back(frame);
    }

    /// Takes every frame sent so far.
    pub fn take_sent(&self) -> Vec<CanFrame> {
        std::mem::take(&mut self.state().sent)
    }

    /// Makes every send fail with `errno` (`Some`) or succeed again (`None`).
    pub fn set_send_errno(&self, errno: Option<i32>) {
        self.state().send_errno = errno;
    }

    /// Puts a transmit queue in front of the bus (`Some`), or removes it (`None`).
    pub fn set_queue(&self, queue: Option<TxQueue>) {
        self.state().queue = queue;
    }

    /// Takes `frames` off the transmit queue, if there is one.
    pub fn drain(&self, frames: usize) {
        if let Some(queue) = self.state().queue.as_mut() {
            queue.drain(frames);
        }
    }
}

impl CanBus for LoopbackBus {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanError> {
        let mut state = self.state();
        if let Some(errno) = state.send_errno {
            return Err(CanError::send_errno(frame.raw_id(), errno));
        }
        if let Some(&(_, errno)) = state
            .failing_ids
            .iter()
            .find(|(id, _)| *id == frame.raw_id())
        {
            return Err(CanError::send_errno(frame.raw_id(), errno));
        }
        if let Some(queue) = state.queue.as_mut() {
            let now = Instant::now();
            if !queue.accepts(now) {
                return Err(CanError::send_errno(frame.raw_id(), libc::ENOBUFS));
            }
            queue.push(now);
        }
        state.sent.push(*frame);
        Ok(())
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, CanError> {
        let mut state = self.state();
        if let Some(errno) = state.receive_errno.take() {
            return Err(CanError::Receive {
                source: std::io::Error::from_raw_os_error(errno),
            });
        }
        Ok(state.inbox.pop_front())
    }
}

impl embedded_can::nb::Can for LoopbackBus {
    type Frame = CanFrame;
    type Error = CanError;

    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, CanError> {
        match CanBus::try_send(self, frame) {
            Ok(()) => Ok(None),
            Err(e) if e.kind() == crate::ErrorKind::WouldBlock => Err(nb::Error::WouldBlock),
            Err(e) => Err(nb::Error::Other(e)),
        }
    }

    fn receive(&mut self) -> nb::Result<CanFrame, CanError> {
        match CanBus::try_receive(self) {
            Ok(Some(frame)) => Ok(frame),
            Ok(None) => Err(nb::Error::WouldBlock),
            Err(e) => Err(nb::Error::Other(e)),
        }
    }
}

/// Adapts any non-blocking `embedded-can` driver (an MCP2515 over SPI, a microcontroller's
/// bxCAN, ...) to [`CanBus`]. Frames the driver hands back from `transmit` (a lower-priority
/// frame it displaced) are dropped: the next round replaces them anyway.
#[derive(Debug)]
pub struct EmbeddedCanBus<T> {
    inner: T,
}

impl<T> EmbeddedCanBus<T> {
    /// Wraps `inner`.
    pub fn new(inner: T) -> EmbeddedCanBus<T> {
        EmbeddedCanBus { inner }
    }

    /// The wrapped driver.
    pub fn into_inner(self) -> T {
        self.inner
    }
}

impl<T> CanBus for EmbeddedCanBus<T>
where
    T: embedded_can::nb::Can,
    T::Error: embedded_can::Error,
{
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanError> {
        let theirs = <T::Frame as embedded_can::Frame>::new(frame.id(), frame.data()).ok_or(
            CanError::Decode {
                id: frame.raw_id(),
                len: frame.data().len(),
                rule: "the driver cannot build this frame",
            },
        )?;
        match self.inner.transmit(&theirs) {
            Ok(_) => Ok(()),
            Err(nb::Error::WouldBlock) => Err(CanError::send_errno(frame.raw_id(), libc::EAGAIN)),
            Err(nb::Error::Other(e)) => Err(CanError::Backend {
                kind: embedded_can::Error::kind(&e),
            }),
        }
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, CanError> {
        loop {
            match self.inner.receive() {
                Ok(frame) => {
                    use embedded_can::Frame as _;
                    // Only classic standard-id data frames are part of the board's protocol.
                    if let (embedded_can::Id::Standard(id), false) =
                        (frame.id(), frame.is_remote_frame())
                        && let Ok(ours) = CanFrame::new(id, frame.data())
                    {
                        return Ok(Some(ours));
                    }
                }
                Err(nb::Error::WouldBlock) => return Ok(None),
                Err(nb::Error::Other(e)) => {
                    return Err(CanError::Backend {
                        kind: embedded_can::Error::kind(&e),
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::StandardId;

    fn frame(id: u16) -> CanFrame {
        CanFrame::with4(StandardId::new(id).unwrap(), [1, 2, 3, 4])
    }

    #[test]
    fn loopback_records_and_delivers() {
        let probe = LoopbackBus::new();
        let mut bus = probe.clone();
        bus.try_send(&frame(0x411)).unwrap();
        assert_eq!(probe.take_sent(), vec![frame(0x411)]);
        assert_eq!(bus.try_receive().unwrap(), None);
        probe.inject(frame(0x010));
        assert_eq!(bus.try_receive().unwrap(), Some(frame(0x010)));
    }

    #[test]
    fn loopback_faults() {
        let probe = LoopbackBus::new();
        let mut bus = probe.clone();
        probe.set_send_errno(Some(libc::ENETDOWN));
        assert_eq!(
            bus.try_send(&frame(0x411)).unwrap_err().kind(),
            crate::ErrorKind::NetworkDown
        );
        probe.set_send_errno(None);
        probe.state().failing_ids.push((0x412, libc::ENOBUFS));
        assert!(bus.try_send(&frame(0x411)).is_ok());
        assert_eq!(
            bus.try_send(&frame(0x412)).unwrap_err().kind(),
            crate::ErrorKind::NoBufferSpace
        );
        probe.state().receive_errno = Some(libc::ENETDOWN);
        assert!(bus.try_receive().is_err());
        assert!(bus.try_receive().unwrap().is_none());
    }

    #[test]
    fn loopback_queue_refuses_when_full_until_drained() {
        let probe = LoopbackBus::new();
        let mut bus = probe.clone();
        probe.set_queue(Some(TxQueue::new(2)));
        assert!(bus.try_send(&frame(0x411)).is_ok());
        assert!(bus.try_send(&frame(0x412)).is_ok());
        let full = bus.try_send(&frame(0x413)).unwrap_err();
        assert_eq!(full.kind(), crate::ErrorKind::NoBufferSpace);
        probe.drain(1);
        assert!(bus.try_send(&frame(0x413)).is_ok());
        assert!(bus.try_send(&frame(0x414)).is_err());
        let ids: Vec<u16> = probe.take_sent().iter().map(CanFrame::raw_id).collect();
        assert_eq!(
            ids,
            vec![0x411, 0x412, 0x413],
            "only accepted frames reach the bus"
        );
        // Draining on its own, fast: a full queue takes frames again a little later.
        probe.set_queue(Some(TxQueue::new(1).draining(1e6)));
        assert!(bus.try_send(&frame(0x415)).is_ok());
        std::thread::sleep(std::time::Duration::from_millis(1));
        assert!(bus.try_send(&frame(0x416)).is_ok());
    }

    #[test]
    fn embedded_can_adapter_round_trips() {
        let probe = LoopbackBus::new();
        let mut bus = EmbeddedCanBus::new(probe.clone());
        bus.try_send(&frame(0x413)).unwrap();
        assert_eq!(probe.take_sent(), vec![frame(0x413)]);
        probe.inject(frame(0x01B));
        assert_eq!(bus.try_receive().unwrap(), Some(frame(0x01B)));
        assert_eq!(bus.try_receive().unwrap(), None);
        probe.set_send_errno(Some(libc::ENOBUFS));
        let e = bus.try_send(&frame(0x413)).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::NoBufferSpace);
    }
}
