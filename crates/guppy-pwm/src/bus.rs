//! The I2C transfers the driver uses, SMBus only: byte-data reads and writes and I2C-block
//! writes (what real PCA9685s accept and all the kernel's `i2c-stub` speaks), with the Linux
//! implementation ([`LinuxI2c`]) and an emulation of the chip ([`Pca9685Model`]).

use std::fmt;
use std::fs::{File, OpenOptions};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use crate::error::PwmError;
use crate::regs;

/// The longest I2C-block transfer (bytes), the SMBus limit.
pub const BLOCK_MAX: usize = 32;

/// Which transfer failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BusOp {
    /// SMBus write byte data.
    WriteByte,
    /// SMBus I2C-block write.
    WriteBlock,
    /// SMBus read byte data.
    ReadByte,
}

impl BusOp {
    fn name(self) -> &'static str {
        match self {
            BusOp::WriteByte => "byte write",
            BusOp::WriteBlock => "block write",
            BusOp::ReadByte => "byte read",
        }
    }
}

/// A failed transfer: which, at which register, and the system's `errno` (`Copy`, so that a
/// tick can keep the last one without allocating).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub struct BusError {
    /// The transfer.
    pub op: BusOp,
    /// The register it started at.
    pub register: u8,
    /// The system's error number (`ENXIO`: no acknowledge; `EIO`, `ETIMEDOUT`, ...).
    pub errno: i32,
}

impl fmt::Display for BusError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "I2C {} at register {:#04x} failed: {}",
            self.op.name(),
            self.register,
            std::io::Error::from_raw_os_error(self.errno)
        )
    }
}

/// The SMBus transfers to one chip (the address is chosen when the bus is opened).
pub trait I2cBus {
    /// Writes `value` to `register` (SMBus write byte data).
    fn write_byte(&mut self, register: u8, value: u8) -> Result<(), BusError>;
    /// Writes `data` (1 to 32 bytes) from `register` on (SMBus I2C-block write; the chip's
    /// auto-increment spreads it over consecutive registers).
    fn write_block(&mut self, register: u8, data: &[u8]) -> Result<(), BusError>;
    /// Reads `register` (SMBus read byte data).
    fn read_byte(&mut self, register: u8) -> Result<u8, BusError>;
}

impl<B: I2cBus + ?Sized> I2cBus for &mut B {
    fn write_byte(&mut self, register: u8, value: u8) -> Result<(), BusError> {
        (**self).write_byte(register, value)
    }
    fn write_block(&mut self, register: u8, data: &[u8]) -> Result<(), BusError> {
        (**self).write_block(register, data)
    }
    fn read_byte(&mut self, register: u8) -> Result<u8, BusError> {
        (**self).read_byte(register)
    }
}

// linux/i2c-dev.h and linux/i2c.h.
const I2C_SLAVE: libc::c_ulong = 0x0703;
const I2C_FUNCS: libc::c_ulong = 0x0705;
const I2C_SMBUS: libc::c_ulong = 0x0720;
const I2C_SMBUS_READ: u8 = 1;
const I2C_SMBUS_WRITE: u8 = 0;
const I2C_SMBUS_BYTE_DATA: u32 = 2;
const I2C_SMBUS_I2C_BLOCK_DATA: u32 = 8;
const I2C_FUNC_SMBUS_READ_BYTE_DATA: u64 = 0x0008_0000;
const I2C_FUNC_SMBUS_WRITE_BYTE_DATA: u64 = 0x0010_0000;
const I2C_FUNC_SMBUS_WRITE_I2C_BLOCK: u64 = 0x0800_0000;

/// `union i2c_smbus_data`: a byte, a word, or a block (length first, up to 32 bytes, one spare).
#[repr(C)]
union SmbusData {
    byte: u8,
    word: u16,
    block: [u8; BLOCK_MAX + 2],
}

/// `struct i2c_smbus_ioctl_data`.
#[repr(C)]
struct SmbusIoctl {
    read_write: u8,
    command: u8,
    size: u32,
    data: *mut SmbusData,
}

/// One chip on a Linux I2C bus through i2c-dev (`/dev/i2c-N`).
#[derive(Debug)]
pub struct LinuxI2c {
    file: File,
    path: PathBuf,
    address: u16,
}

impl LinuxI2c {
    /// Opens `path` and selects the 7-bit `address` (`I2C_SLAVE`), checking that the adapter
    /// does SMBus byte-data and I2C-block writes. Touches no chip: the caller's first read
    /// finds out whether one answers.
    pub fn open(path: &Path, address: u16) -> Result<Self, PwmError> {
        if !(0x03..=0x77).contains(&address) {
            return Err(PwmError::Address { address });
        }
        let open_error = |source| PwmError::Open {
            path: path.to_owned(),
            source,
        };
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(open_error)?;
        let mut funcs: libc::c_ulong = 0;
        // SAFETY: I2C_FUNCS writes one unsigned long through the pointer, which lives here.
        let rc = unsafe { libc::ioctl(file.as_raw_fd(), I2C_FUNCS as _, &mut funcs) };
        if rc < 0 {
            return Err(open_error(std::io::Error::last_os_error()));
        }
        // c_ulong is 32 bits on 32-bit targets.
        #[allow(clippy::useless_conversion)]
        let funcs = u64::from(funcs);
        let needed = I2C_FUNC_SMBUS_READ_BYTE_DATA
            | I2C_FUNC_SMBUS_WRITE_BYTE_DATA
            | I2C_FUNC_SMBUS_WRITE_I2C_BLOCK;
        if funcs & needed != needed {
            return Err(PwmError::Unsupported {
                path: path.to_owned(),
                funcs,
            });
        }
        // SAFETY: I2C_SLAVE takes the address as its integer argument.
        let rc = unsafe {
            libc::ioctl(
                file.as_raw_fd(),
                I2C_SLAVE as _,
                libc::c_ulong::from(address),
            )
        };
        if rc < 0 {
            return Err(open_error(std::io::Error::last_os_error()));
        }
        Ok(Self {
            file,
            path: path.to_owned(),
            address,
        })
    }

    /// The device path.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The 7-bit address.
    #[must_use]
    pub fn address(&self) -> u16 {
        self.address
    }

    fn smbus(
        &mut self,
        op: BusOp,
        read_write: u8,
        register: u8,
        size: u32,
        data: &mut SmbusData,
    ) -> Result<(), BusError> {
        let mut args = SmbusIoctl {
            read_write,
            command: register,
            size,
            data,
        };
        // SAFETY: I2C_SMBUS reads the struct and reads or writes the union it points to; both
        // outlive the call and the union is as large as the kernel's.
        let rc = unsafe { libc::ioctl(self.file.as_raw_fd(), I2C_SMBUS as _, &mut args) };
        if rc < 0 {
            let errno = std::io::Error::last_os_error()
                .raw_os_error()
                .unwrap_or(libc::EIO);
            return Err(BusError {
                op,
                register,
                errno,
            });
        }
        Ok(())
    }
}

impl I2cBus for LinuxI2c {
    fn write_byte(&mut self, register: u8, value: u8) -> Result<(), BusError> {
        let mut data = SmbusData { byte: value };
        self.smbus(
            BusOp::WriteByte,
            I2C_SMBUS_WRITE,
            register,
            I2C_SMBUS_BYTE_DATA,
            &mut data,
        )
    }

    fn write_block(&mut self, register: u8, bytes: &[u8]) -> Result<(), BusError> {
        if bytes.is_empty() || bytes.len() > BLOCK_MAX {
            return Err(BusError {
                op: BusOp::WriteBlock,
                register,
                errno: libc::EINVAL,
            });
        }
        let mut block = [0u8; BLOCK_MAX + 2];
        // At most 32, checked above.
        block[0] = bytes.len() as u8;
        block[1..=bytes.len()].copy_from_slice(bytes);
        let mut data = SmbusData { block };
        self.smbus(
            BusOp::WriteBlock,
            I2C_SMBUS_WRITE,
            register,
            I2C_SMBUS_I2C_BLOCK_DATA,
            &mut data,
        )
    }

    fn read_byte(&mut self, register: u8) -> Result<u8, BusError> {
        let mut data = SmbusData { word: 0 };
        self.smbus(
            BusOp::ReadByte,
            I2C_SMBUS_READ,
            register,
            I2C_SMBUS_BYTE_DATA,
            &mut data,
        )?;
        // SAFETY: a byte-data read filled the union's byte (any bit pattern is a valid u8).
        Ok(unsafe { data.byte })
    }
}

/// The emulated chip's state.
#[derive(Debug, Clone)]
struct Chip {
    registers: [u8; 256],
    /// When SLEEP was last cleared.
    woke_at: Option<Instant>,
    /// RESTART writes less than 500 us after the wake-up (the datasheet forbids them).
    early_restarts: u64,
    /// PRE_SCALE writes ignored because SLEEP was clear.
    ignored_prescale_writes: u64,
    /// Transfers that succeeded.
    transfers: u64,
    /// Transfers still to fail, and with which errno.
    failing: u64,
    errno: i32,
    /// Every transfer fails with ENXIO (no chip at the address).
    absent: bool,
}

impl Chip {
    /// The datasheet's power-on values: MODE1 SLEEP and ALLCALL, MODE2 OUTDRV, sub-addresses,
    /// every channel full off, PRE_SCALE 0x1E (200 Hz at 25 MHz).
    fn power_on() -> Self {
        let mut registers = [0u8; 256];
        registers[usize::from(regs::MODE1)] = 0x11;
        registers[usize::from(regs::MODE2)] = regs::MODE2_OUTDRV;
        registers[0x02..=0x05].copy_from_slice(&[0xE2, 0xE4, 0xE8, 0xE0]);
        for channel in 0..regs::CHANNELS as u8 {
            registers[usize::from(regs::channel_base(channel)) + 3] = regs::FULL_OFF;
        }
        registers[0xFD] = regs::FULL_OFF;
        registers[usize::from(regs::PRE_SCALE)] = 0x1E;
        Self {
            registers,
            woke_at: None,
            early_restarts: 0,
            ignored_prescale_writes: 0,
            transfers: 0,
            failing: 0,
            errno: libc::EIO,
            absent: false,
        }
    }

    fn fault(&mut self, op: BusOp, register: u8) -> Result<(), BusError> {
        let errno = if self.absent {
            libc::ENXIO
        } else if self.failing > 0 {
            self.failing -= 1;
            self.errno
        } else {
            self.transfers += 1;
            return Ok(());
        };
        Err(BusError {
            op,
            register,
            errno,
        })
    }

    fn store(&mut self, register: u8, value: u8) {
        let old = self.registers[usize::from(register)];
        let value = match register {
            regs::MODE1 => self.mode1(old, value),
            regs::PRE_SCALE if self.sleeping() => value.max(regs::PRESCALE_MIN),
            regs::PRE_SCALE => {
                self.ignored_prescale_writes += 1;
                old
            }
            _ => value,
        };
        self.registers[usize::from(register)] = value;
    }

    fn sleeping(&self) -> bool {
        self.registers[usize::from(regs::MODE1)] & regs::MODE1_SLEEP != 0
    }

    /// MODE1's write rules: EXTCLK is sticky; writing RESTART clears it (the restart is done);
    /// clearing SLEEP starts the oscillator, which needs 500 us before a restart.
    fn mode1(&mut self, old: u8, value: u8) -> u8 {
        let now = Instant::now();
        if old & regs::MODE1_SLEEP != 0 && value & regs::MODE1_SLEEP == 0 {
            self.woke_at = Some(now);
        }
        if value & regs::MODE1_RESTART != 0 {
            let settled = self.woke_at.is_some_and(|t| {
                now.duration_since(t).as_micros() >= u128::from(regs::WAKE_WAIT_US)
            });
            if !settled {
                self.early_restarts += 1;
            }
        }
        (value & !regs::MODE1_RESTART) | (old & regs::MODE1_EXTCLK)
    }
}

/// An emulated PCA9685: its 256 registers with the chip's write rules (PRE_SCALE only while
/// asleep and at least 3, auto-increment of block writes only with MODE1's AI set, EXTCLK
/// sticky, RESTART cleared once written), power-on values from the datasheet, and injected
/// faults. Clones share the chip, so a test keeps a handle to read what the driver wrote.
#[derive(Debug, Clone)]
pub struct Pca9685Model {
    chip: Arc<Mutex<Chip>>,
}

impl Default for Pca9685Model {
    fn default() -> Self {
        Self::new()
    }
}

impl Pca9685Model {
    /// A chip just powered on.
    #[must_use]
    pub fn new() -> Self {
        Self {
            chip: Arc::new(Mutex::new(Chip::power_on())),
        }
    }

    fn chip(&self) -> MutexGuard<'_, Chip> {
        // A test that panicked while holding the lock left the registers as they were.
        self.chip
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// One register's value.
    #[must_use]
    pub fn register(&self, register: u8) -> u8 {
        self.chip().registers[usize::from(register)]
    }

    /// All 256 registers.
    #[must_use]
    pub fn registers(&self) -> [u8; 256] {
        self.chip().registers
    }

    /// A channel's (ON, OFF) counts (12 bits each) and whether its full-on or full-off bit is
    /// set.
    #[must_use]
    pub fn channel(&self, channel: u8) -> ChannelState {
        let r = self.chip().registers;
        let base = usize::from(regs::channel_base(channel));
        ChannelState {
            on: u16::from_le_bytes([r[base], r[base + 1] & 0x0F]),
            off: u16::from_le_bytes([r[base + 2], r[base + 3] & 0x0F]),
            full_on: r[base + 1] & regs::FULL_ON != 0,
            full_off: r[base + 3] & regs::FULL_OFF != 0,
        }
    }

    /// The pulse (us) a channel puts out with an oscillator of `osc_hz`, `None` while the chip
    /// sleeps or the channel is fully off or on.
    #[must_use]
    pub fn pulse_us(&self, channel: u8, osc_hz: f64) -> Option<f64> {
        let state = self.channel(channel);
        if self.chip().sleeping() || state.full_off || state.full_on {
            return None;
        }
        let counts = (i32::from(state.off) - i32::from(state.on)).rem_euclid(4096);
        let prescale = self.register(regs::PRE_SCALE);
        Some(regs::pulse_us(counts as u16, osc_hz, prescale))
    }

    /// RESTART writes that came less than 500 us after the wake-up.
    #[must_use]
    pub fn early_restarts(&self) -> u64 {
        self.chip().early_restarts
    }

    /// PRE_SCALE writes ignored because the chip was awake.
    #[must_use]
    pub fn ignored_prescale_writes(&self) -> u64 {
        self.chip().ignored_prescale_writes
    }

    /// Transfers that succeeded.
    #[must_use]
    pub fn transfers(&self) -> u64 {
        self.chip().transfers
    }

    /// The next `count` transfers fail with `errno` (and change nothing).
    pub fn fail_next(&self, count: u64, errno: i32) {
        let mut chip = self.chip();
        chip.failing = count;
        chip.errno = errno;
    }

    /// While `absent`, no chip answers: every transfer fails with `ENXIO`.
    pub fn set_absent(&self, absent: bool) {
        self.chip().absent = absent;
    }
}

/// A channel's registers, decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChannelState {
    /// The count at which the output goes high.
    pub on: u16,
    /// The count at which it goes low.
    pub off: u16,
    /// LEDn_ON_H bit 4.
    pub full_on: bool,
    /// LEDn_OFF_H bit 4.
    pub full_off: bool,
}

impl I2cBus for Pca9685Model {
    fn write_byte(&mut self, register: u8, value: u8) -> Result<(), BusError> {
        let mut chip = self.chip();
        chip.fault(BusOp::WriteByte, register)?;
        chip.store(register, value);
        Ok(())
    }

    fn write_block(&mut self, register: u8, data: &[u8]) -> Result<(), BusError> {
        let mut chip = self.chip();
        if data.is_empty() || data.len() > BLOCK_MAX {
            return Err(BusError {
                op: BusOp::WriteBlock,
                register,
                errno: libc::EINVAL,
            });
        }
        chip.fault(BusOp::WriteBlock, register)?;
        let auto_increment = chip.registers[usize::from(regs::MODE1)] & regs::MODE1_AI != 0;
        let mut at = register;
        for value in data {
            chip.store(at, *value);
            if auto_increment {
                at = at.wrapping_add(1);
            }
        }
        Ok(())
    }

    fn read_byte(&mut self, register: u8) -> Result<u8, BusError> {
        let mut chip = self.chip();
        chip.fault(BusOp::ReadByte, register)?;
        Ok(chip.registers[usize::from(register)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_follows_the_chips_write_rules() {
        let mut chip = Pca9685Model::new();
        assert_eq!(chip.register(regs::MODE1), 0x11);
        assert!(chip.channel(0).full_off);
        // Awake: PRE_SCALE ignored.
        chip.write_byte(regs::MODE1, 0x00).unwrap();
        chip.write_byte(regs::PRE_SCALE, 121).unwrap();
        assert_eq!(chip.register(regs::PRE_SCALE), 0x1E);
        assert_eq!(chip.ignored_prescale_writes(), 1);
        // Asleep: taken, and raised to 3.
        chip.write_byte(regs::MODE1, regs::MODE1_SLEEP).unwrap();
        chip.write_byte(regs::PRE_SCALE, 1).unwrap();
        assert_eq!(chip.register(regs::PRE_SCALE), 3);
        // A restart right after the wake-up is too early.
        chip.write_byte(regs::MODE1, 0x00).unwrap();
        chip.write_byte(regs::MODE1, regs::MODE1_RESTART).unwrap();
        assert_eq!(chip.early_restarts(), 1);
        assert_eq!(chip.register(regs::MODE1), 0x00);
    }

    #[test]
    fn block_writes_spread_only_with_auto_increment() {
        let mut chip = Pca9685Model::new();
        chip.write_byte(regs::MODE1, 0x00).unwrap();
        chip.write_block(regs::channel_base(1), &[1, 2, 3, 4])
            .unwrap();
        // Without AI every byte lands on LED1_ON_L.
        assert_eq!(chip.register(regs::channel_base(1)), 4);
        assert_eq!(chip.register(regs::channel_base(1) + 3), regs::FULL_OFF);
        chip.write_byte(regs::MODE1, regs::MODE1_AI).unwrap();
        chip.write_block(regs::channel_base(1), &[0, 0, 0x33, 0x01])
            .unwrap();
        let state = chip.channel(1);
        assert_eq!((state.on, state.off, state.full_off), (0, 307, false));
        assert!(chip.write_block(0, &[0; 33]).is_err());
    }

    #[test]
    fn injected_faults_change_nothing() {
        let mut chip = Pca9685Model::new();
        chip.fail_next(1, libc::EIO);
        let error = chip.write_byte(regs::MODE2, 0).unwrap_err();
        assert_eq!((error.op, error.errno), (BusOp::WriteByte, libc::EIO));
        assert_eq!(chip.register(regs::MODE2), regs::MODE2_OUTDRV);
        chip.write_byte(regs::MODE2, 0).unwrap();
        chip.set_absent(true);
        assert_eq!(chip.read_byte(0).unwrap_err().errno, libc::ENXIO);
        assert!(error.to_string().contains("register 0x01"), "{error}");
    }

    #[test]
    fn linux_bus_errors_name_the_device() {
        let missing = Path::new("/dev/i2c-does-not-exist");
        match LinuxI2c::open(missing, 0x40) {
            Err(PwmError::Open { path, source }) => {
                assert_eq!(path, missing);
                assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            LinuxI2c::open(missing, 0x80),
            Err(PwmError::Address { address: 0x80 })
        ));
        // Not an I2C adapter: I2C_FUNCS fails (ENOTTY).
        assert!(matches!(
            LinuxI2c::open(Path::new("/dev/null"), 0x40),
            Err(PwmError::Open { .. })
        ));
    }
}
