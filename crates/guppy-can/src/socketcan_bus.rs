//! The Linux SocketCAN backend: one raw CAN socket, non-blocking, receiving only the board's
//! e-stop and heartbeat frames.

use crate::bus::CanBus;
use crate::error::CanError;
use crate::frame::{CanFrame, ESTOP_ID, HEARTBEAT_ID};
use embedded_can::Frame as _;
use socketcan::{CanDataFrame, CanFilter, CanSocket, Socket, SocketOptions};

/// A raw SocketCAN socket on one interface (`can0`, `vcan0`, ...), non-blocking.
///
/// Frames this socket sends reach every other socket on the interface (the kernel's local
/// loopback, so `candump` sees them) but not this one. Its receive filter passes only standard
/// data frames with ids 0x01B (e-stop) and 0x010 (heartbeat). When the interface goes down,
/// sends fail with `ENETDOWN` and resume on the same socket once it is up again.
#[derive(Debug)]
pub struct SocketCanBus {
    socket: CanSocket,
    iface: String,
}

impl SocketCanBus {
    /// Opens `iface`. A missing interface is [`CanError::InterfaceNotFound`] naming it; a kernel
    /// without SocketCAN is [`CanError::NoSocketCan`].
    pub fn open(iface: &str) -> Result<SocketCanBus, CanError> {
        let socket = CanSocket::open(iface).map_err(|e| CanError::from_open(iface, e))?;
        socket
            .set_nonblocking(true)
            .map_err(|e| CanError::from_open(iface, e))?;
        let mask = libc::CAN_SFF_MASK | libc::CAN_EFF_FLAG | libc::CAN_RTR_FLAG;
        let filters = [
            CanFilter::new(u32::from(ESTOP_ID), mask),
            CanFilter::new(u32::from(HEARTBEAT_ID), mask),
        ];
        socket
            .set_filters(&filters)
            .map_err(|e| CanError::from_open(iface, e))?;
        Ok(SocketCanBus {
            socket,
            iface: iface.to_string(),
        })
    }

    /// The interface's name.
    #[must_use]
    pub fn iface(&self) -> &str {
        &self.iface
    }
}

impl CanBus for SocketCanBus {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanError> {
        let Some(data_frame) = CanDataFrame::new(frame.id(), frame.data()) else {
            return Err(CanError::Decode {
                id: frame.raw_id(),
                len: frame.data().len(),
                rule: "SocketCAN cannot build this frame",
            });
        };
        self.socket
            .write_frame(&data_frame)
            .map_err(|source| CanError::Send {
                id: frame.raw_id(),
                source,
            })
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, CanError> {
        loop {
            match self.socket.read_frame() {
                Ok(socketcan::CanFrame::Data(data)) => {
                    if let embedded_can::Id::Standard(id) = data.id()
                        && let Ok(frame) = CanFrame::new(id, data.data())
                    {
                        return Ok(Some(frame));
                    }
                }
                // Remote and error frames are not part of the board's protocol.
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(None),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(source) => return Err(CanError::Receive { source }),
            }
        }
    }
}
