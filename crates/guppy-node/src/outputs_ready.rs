//! [`OutputsReady`]: how the control thread tells the ROS side's publisher task that a tick has
//! just used a new input, so its outputs go out now rather than at the next keep-alive slot.
//!
//! A Linux eventfd: the control thread's [`OutputsReady::notify`] is one non-blocking
//! `write(2)` (no lock, no allocation, never blocks: a full counter only drops the
//! notification, and one pending is as good as many); the publisher task waits for the
//! descriptor to become readable in the node's async executor (`async-io`'s reactor, the one
//! its timers use) and [`OutputsReady::take`]s the count.

use std::os::fd::{AsFd, AsRawFd, BorrowedFd, FromRawFd, OwnedFd};

/// A notification channel from the control thread to the publisher task.
#[derive(Debug)]
pub struct OutputsReady {
    fd: OwnedFd,
}

impl OutputsReady {
    /// A channel with nothing pending; fails only if the process is out of descriptors.
    pub fn new() -> std::io::Result<Self> {
        // SAFETY: eventfd(2) takes no pointers; a non-negative result is a new descriptor we own.
        let raw = unsafe { libc::eventfd(0, libc::EFD_NONBLOCK | libc::EFD_CLOEXEC) };
        if raw < 0 {
            return Err(std::io::Error::last_os_error());
        }
        // SAFETY: `raw` is a fresh descriptor nobody else owns.
        Ok(Self {
            fd: unsafe { OwnedFd::from_raw_fd(raw) },
        })
    }

    /// Says that new outputs are ready. Never blocks, locks or allocates.
    pub fn notify(&self) {
        let one: u64 = 1;
        // SAFETY: writes the 8 bytes of `one`, which lives through the call. Errors (EAGAIN
        // when the counter is full) leave a notification pending anyway.
        unsafe {
            libc::write(
                self.fd.as_raw_fd(),
                (&one as *const u64).cast::<libc::c_void>(),
                std::mem::size_of::<u64>(),
            );
        }
    }

    /// The notifications since the last call (0 if none), resetting the count. Never blocks.
    pub fn take(&self) -> u64 {
        let mut count: u64 = 0;
        // SAFETY: reads at most 8 bytes into `count`, which lives through the call.
        let read = unsafe {
            libc::read(
                self.fd.as_raw_fd(),
                (&mut count as *mut u64).cast::<libc::c_void>(),
                std::mem::size_of::<u64>(),
            )
        };
        if read == 8 { count } else { 0 }
    }
}

impl AsFd for OutputsReady {
    fn as_fd(&self) -> BorrowedFd<'_> {
        self.fd.as_fd()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notifications_are_counted_and_taken_once() {
        let ready = OutputsReady::new().expect("eventfd");
        assert_eq!(ready.take(), 0);
        ready.notify();
        ready.notify();
        assert_eq!(ready.take(), 2);
        assert_eq!(ready.take(), 0);
    }

    #[test]
    fn the_executor_wakes_on_a_notification_from_another_thread() {
        let ready = std::sync::Arc::new(OutputsReady::new().expect("eventfd"));
        let waiter = async_io::Async::new(std::sync::Arc::clone(&ready)).expect("register");
        let notifier = std::sync::Arc::clone(&ready);
        let thread = std::thread::spawn(move || notifier.notify());
        async_io::block_on(waiter.readable()).expect("readable");
        thread.join().expect("notifier");
        assert_eq!(ready.take(), 1);
    }
}
