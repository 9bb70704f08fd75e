//! The [`CanBus`] trait the [`crate::T200Interface`] drives, and its backends that need no
//! kernel: the in-memory [`LoopbackBus`] and the [`EmbeddedCanBus`] adapter for any
//! `embedded-can` driver. The SocketCAN backend is [`crate::SocketCanBus`].

use crate::error::CanError;
use crate::frame::CanFrame;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};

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
