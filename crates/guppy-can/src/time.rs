//! [`MonoTime`]: a point on the caller's monotonic clock. The interface has no clock of its own:
//! on the vehicle the time is `CLOCK_MONOTONIC`, in the simulator it is simulated time, so the
//! same schedule, heartbeat watchdog and e-stop handling run in both.

use std::ops::{Add, AddAssign, Sub};
use std::time::Duration;

/// Nanoseconds since an arbitrary origin of one monotonic clock.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct MonoTime {
    ns: u64,
}

impl MonoTime {
    /// The clock's origin.
    pub const ZERO: MonoTime = MonoTime { ns: 0 };

    /// `ns` nanoseconds after the origin.
    #[must_use]
    pub const fn from_ns(ns: u64) -> MonoTime {
        MonoTime { ns }
    }

    /// Time from `earlier` to `self`, zero if `earlier` is later.
    #[must_use]
    pub fn saturating_duration_since(self, earlier: MonoTime) -> Duration {
        Duration::from_nanos(self.ns.saturating_sub(earlier.ns))
    }
}

/// Nanoseconds of a duration, saturating at `u64::MAX` (about 584 years).
fn duration_ns(duration: Duration) -> u64 {
    u64::try_from(duration.as_nanos()).unwrap_or(u64::MAX)
}

impl Add<Duration> for MonoTime {
    type Output = MonoTime;

    /// Saturates at the end of the clock rather than wrapping.
    fn add(self, duration: Duration) -> MonoTime {
        MonoTime::from_ns(self.ns.saturating_add(duration_ns(duration)))
    }
}

impl Sub<MonoTime> for MonoTime {
    type Output = Duration;

    /// Saturates at zero.
    fn sub(self, earlier: MonoTime) -> Duration {
        self.saturating_duration_since(earlier)
    }
}

impl AddAssign<Duration> for MonoTime {
    fn add_assign(&mut self, duration: Duration) {
        *self = *self + duration;
    }
}
