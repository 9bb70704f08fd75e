//! The crate's one error type, [`CanError`], and the [`ErrorKind`] that generic code reacts to.

use crate::budget::BusLoad;
use std::fmt;

/// What went wrong, coarsely, so callers (and the counters) can react without matching on
/// every variant or on `errno` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The interface is down (`ENETDOWN`): frames resume by themselves once it is up again.
    NetworkDown,
    /// The driver's transmit queue is full (`ENOBUFS`): the bus is saturated or not acked.
    NoBufferSpace,
    /// The non-blocking socket would have blocked (`EAGAIN`).
    WouldBlock,
    /// The interface is missing or vanished (`ENODEV`, `ENXIO`), e.g. an unplugged adapter.
    NoDevice,
    /// The kernel has no SocketCAN (`EAFNOSUPPORT`).
    Unsupported,
    /// Not allowed (`EPERM`, `EACCES`).
    PermissionDenied,
    /// A frame read from the bus had an unexpected length or content.
    Decode,
    /// A configuration value broke a rule (this includes a bus budget that is refused).
    Config,
    /// The caller broke the API's contract (e.g. wrong number of throttles, used after shutdown).
    Usage,
    /// Anything else (the source error says what).
    Other,
}

impl ErrorKind {
    /// Every kind, in the order of [`ErrorKind::index`]; used to size per-kind counters.
    pub const ALL: [ErrorKind; 10] = [
        ErrorKind::NetworkDown,
        ErrorKind::NoBufferSpace,
        ErrorKind::WouldBlock,
        ErrorKind::NoDevice,
        ErrorKind::Unsupported,
        ErrorKind::PermissionDenied,
        ErrorKind::Decode,
        ErrorKind::Config,
        ErrorKind::Usage,
        ErrorKind::Other,
    ];

    /// Number of kinds (the length of [`ErrorKind::ALL`]).
    pub const COUNT: usize = Self::ALL.len();

    /// Position of this kind in [`ErrorKind::ALL`].
    #[must_use]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Whether this is the driver's queue being full ([`ErrorKind::NoBufferSpace`],
    /// [`ErrorKind::WouldBlock`]): the same frame may be taken a moment later, once the queue has
    /// drained, whereas the other kinds do not clear by waiting a few milliseconds.
    #[must_use]
    pub const fn is_queue_full(self) -> bool {
        matches!(self, ErrorKind::NoBufferSpace | ErrorKind::WouldBlock)
    }

    /// A short, stable, kebab-case name (used in counters and logs).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            ErrorKind::NetworkDown => "network-down",
            ErrorKind::NoBufferSpace => "no-buffer-space",
            ErrorKind::WouldBlock => "would-block",
            ErrorKind::NoDevice => "no-device",
            ErrorKind::Unsupported => "unsupported",
            ErrorKind::PermissionDenied => "permission-denied",
            ErrorKind::Decode => "decode",
            ErrorKind::Config => "config",
            ErrorKind::Usage => "usage",
            ErrorKind::Other => "other",
        }
    }

    /// The kind of an I/O error from a CAN socket, by its `errno`.
    #[must_use]
    pub fn from_io(error: &std::io::Error) -> ErrorKind {
        match error.raw_os_error() {
            Some(libc::ENETDOWN) => ErrorKind::NetworkDown,
            Some(libc::ENOBUFS) => ErrorKind::NoBufferSpace,
            Some(libc::EAGAIN) => ErrorKind::WouldBlock,
            Some(libc::ENODEV | libc::ENXIO) => ErrorKind::NoDevice,
            Some(libc::EAFNOSUPPORT | libc::EPROTONOSUPPORT) => ErrorKind::Unsupported,
            Some(libc::EPERM | libc::EACCES) => ErrorKind::PermissionDenied,
            _ => match error.kind() {
                std::io::ErrorKind::WouldBlock => ErrorKind::WouldBlock,
                std::io::ErrorKind::PermissionDenied => ErrorKind::PermissionDenied,
                _ => ErrorKind::Other,
            },
        }
    }
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Every error of this crate.
///
/// Send and receive errors carry only the `io::Error` made from an `errno` (no heap), so the
/// control loop can create and count them without allocating.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CanError {
    /// The named interface does not exist.
    #[error(
        "CAN interface `{iface}` not found (is the adapter plugged in and the interface created?)"
    )]
    InterfaceNotFound {
        /// Interface name as given.
        iface: String,
    },
    /// This kernel has no SocketCAN at all.
    #[error(
        "cannot open CAN interface `{iface}`: this kernel has no SocketCAN (AF_CAN unsupported)"
    )]
    NoSocketCan {
        /// Interface name as given.
        iface: String,
    },
    /// Opening or setting up the socket failed for another reason.
    #[error("cannot open CAN interface `{iface}`: {source}")]
    Open {
        /// Interface name as given.
        iface: String,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A frame could not be queued for sending.
    #[error("sending frame {id:#05x} failed: {source}")]
    Send {
        /// Standard CAN id of the frame.
        id: u16,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// Reading from the bus failed.
    #[error("receiving from the CAN bus failed: {source}")]
    Receive {
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A received frame could not be decoded.
    #[error("frame {id:#05x} with {len} data bytes: {rule}")]
    Decode {
        /// Standard CAN id of the frame.
        id: u16,
        /// Its data length.
        len: usize,
        /// What was expected.
        rule: &'static str,
    },
    /// A configuration value broke a rule.
    #[error("invalid `{field}` = {value}: {rule}")]
    Config {
        /// The setting's name.
        field: &'static str,
        /// The value given, as text.
        value: String,
        /// The rule it broke.
        rule: &'static str,
    },
    /// The planned traffic would use too much of the bus.
    #[error("CAN bus budget refused: {load} (more than {limit_percent} %)")]
    BusOverload {
        /// The computed load.
        load: BusLoad,
        /// The refusal limit, in percent.
        limit_percent: f64,
    },
    /// An `embedded-can` driver reported an error (see [`crate::EmbeddedCanBus`]).
    #[error("CAN driver error: {kind}")]
    Backend {
        /// The driver's error kind.
        kind: embedded_can::ErrorKind,
    },
    /// `write` got a different number of throttles than there are motor ids.
    #[error("{got} throttles given for {expected} motors")]
    ThrottleCount {
        /// Number of motor ids.
        expected: usize,
        /// Number of throttles given.
        got: usize,
    },
    /// The interface was used after `shutdown`.
    #[error("the T200 interface is shut down")]
    ShutDown,
}

impl CanError {
    /// The coarse kind of this error.
    #[must_use]
    pub fn kind(&self) -> ErrorKind {
        match self {
            CanError::InterfaceNotFound { .. } => ErrorKind::NoDevice,
            CanError::NoSocketCan { .. } => ErrorKind::Unsupported,
            CanError::Open { source, .. }
            | CanError::Send { source, .. }
            | CanError::Receive { source } => ErrorKind::from_io(source),
            CanError::Decode { .. } => ErrorKind::Decode,
            CanError::Config { .. } | CanError::BusOverload { .. } => ErrorKind::Config,
            CanError::Backend { kind } => match kind {
                embedded_can::ErrorKind::Overrun => ErrorKind::NoBufferSpace,
                _ => ErrorKind::Other,
            },
            CanError::ThrottleCount { .. } | CanError::ShutDown => ErrorKind::Usage,
        }
    }

    /// A send error from an `errno` value (allocation-free; used by backends and tests).
    #[must_use]
    pub fn send_errno(id: u16, errno: i32) -> CanError {
        CanError::Send {
            id,
            source: std::io::Error::from_raw_os_error(errno),
        }
    }

    /// Classifies an error from opening interface `iface`.
    #[must_use]
    pub fn from_open(iface: &str, source: std::io::Error) -> CanError {
        match ErrorKind::from_io(&source) {
            ErrorKind::NoDevice => CanError::InterfaceNotFound {
                iface: iface.to_string(),
            },
            ErrorKind::Unsupported => CanError::NoSocketCan {
                iface: iface.to_string(),
            },
            _ => CanError::Open {
                iface: iface.to_string(),
                source,
            },
        }
    }
}

impl embedded_can::Error for CanError {
    fn kind(&self) -> embedded_can::ErrorKind {
        match CanError::kind(self) {
            ErrorKind::NoBufferSpace => embedded_can::ErrorKind::Overrun,
            _ => embedded_can::ErrorKind::Other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_by_errno() {
        let cases = [
            (libc::ENETDOWN, ErrorKind::NetworkDown),
            (libc::ENOBUFS, ErrorKind::NoBufferSpace),
            (libc::EAGAIN, ErrorKind::WouldBlock),
            (libc::ENODEV, ErrorKind::NoDevice),
            (libc::EAFNOSUPPORT, ErrorKind::Unsupported),
            (libc::EPERM, ErrorKind::PermissionDenied),
            (libc::EIO, ErrorKind::Other),
        ];
        for (errno, kind) in cases {
            assert_eq!(
                CanError::send_errno(0x411, errno).kind(),
                kind,
                "errno {errno}"
            );
        }
    }

    #[test]
    fn index_matches_all() {
        for (i, kind) in ErrorKind::ALL.iter().enumerate() {
            assert_eq!(kind.index(), i);
        }
    }

    #[test]
    fn open_errors_name_the_interface() {
        let missing = CanError::from_open("can7", std::io::Error::from_raw_os_error(libc::ENODEV));
        assert!(matches!(missing, CanError::InterfaceNotFound { .. }));
        assert!(missing.to_string().contains("`can7`"));
        let no_can = CanError::from_open(
            "can7",
            std::io::Error::from_raw_os_error(libc::EAFNOSUPPORT),
        );
        assert_eq!(no_can.kind(), ErrorKind::Unsupported);
        assert!(no_can.to_string().contains("`can7`"));
    }

    #[test]
    fn embedded_can_kind() {
        let full = CanError::send_errno(0x411, libc::ENOBUFS);
        assert_eq!(
            embedded_can::Error::kind(&full),
            embedded_can::ErrorKind::Overrun
        );
    }
}
