//! The PCA9685's registers (NXP PCA9685 datasheet, Rev. 4) and the register math.
//!
//! The PWM period is (prescale + 1) x 4096 oscillator cycles, so one count of the 12-bit
//! counter lasts (prescale + 1) / osc seconds: 4.88 us at 50 Hz from the nominal 25 MHz.

use crate::error::PwmError;

/// MODE1: restart, external clock, auto-increment, sleep, sub-addresses, all-call.
pub const MODE1: u8 = 0x00;
/// MODE2: output drive, output change, invert.
pub const MODE2: u8 = 0x01;
/// LED0_ON_L, the first channel register; channel n's four are at `LED0_ON_L + 4 n`.
pub const LED0_ON_L: u8 = 0x06;
/// PRE_SCALE, writable only while MODE1's SLEEP is set.
pub const PRE_SCALE: u8 = 0xFE;

/// MODE1 bit 7: restart the PWM channels after a wake-up.
pub const MODE1_RESTART: u8 = 0x80;
/// MODE1 bit 6: the external clock input is in use (sticky until reset).
pub const MODE1_EXTCLK: u8 = 0x40;
/// MODE1 bit 5: register auto-increment (for block transfers).
pub const MODE1_AI: u8 = 0x20;
/// MODE1 bit 4: low-power mode, oscillator off.
pub const MODE1_SLEEP: u8 = 0x10;
/// MODE2 bit 2: totem-pole outputs (what an ESC's signal input wants) rather than open drain.
pub const MODE2_OUTDRV: u8 = 0x04;
/// Bit 4 of LEDn_ON_H: the channel fully on.
pub const FULL_ON: u8 = 0x10;
/// Bit 4 of LEDn_OFF_H: the channel fully off.
pub const FULL_OFF: u8 = 0x10;

/// Channels on the chip.
pub const CHANNELS: usize = 16;
/// Counts per PWM period (12 bits).
pub const COUNTS: u32 = 4096;
/// The smallest prescale the chip accepts (writes below are raised to it).
pub const PRESCALE_MIN: u8 = 3;
/// The largest prescale.
pub const PRESCALE_MAX: u8 = 255;
/// The internal oscillator's nominal frequency (Hz); chips differ by several percent.
pub const INTERNAL_OSC_HZ: f64 = 25.0e6;
/// The datasheet's wait after clearing SLEEP before setting RESTART (us).
pub const WAKE_WAIT_US: u64 = 500;
/// The largest oscillator frequency the chip runs from (Hz): the external clock's limit.
pub const OSC_MAX_HZ: f64 = 50.0e6;

/// The address of channel `channel`'s first register (LEDn_ON_L).
#[must_use]
pub fn channel_base(channel: u8) -> u8 {
    LED0_ON_L + 4 * (channel & 0x0F)
}

/// The PWM frequency (Hz) a prescale gives from `osc_hz`: osc / (4096 (prescale + 1)).
#[must_use]
pub fn frequency_hz(osc_hz: f64, prescale: u8) -> f64 {
    osc_hz / (f64::from(COUNTS) * (f64::from(prescale) + 1.0))
}

/// The PWM frequency range (Hz) the prescale reaches from `osc_hz`: (lowest, highest).
#[must_use]
pub fn frequency_range_hz(osc_hz: f64) -> (f64, f64) {
    (
        frequency_hz(osc_hz, PRESCALE_MAX),
        frequency_hz(osc_hz, PRESCALE_MIN),
    )
}

/// The prescale for `frequency_hz` from `osc_hz`: round(osc / (4096 f)) - 1 (the datasheet's
/// formula, rounding half away from zero), refused when it falls outside 3..=255 (the
/// frequency is outside what the chip reaches from that oscillator) or an input is not a
/// positive finite number.
pub fn prescale(osc_hz: f64, frequency_hz: f64) -> Result<u8, PwmError> {
    check_oscillator(osc_hz)?;
    let (min_hz, max_hz) = frequency_range_hz(osc_hz);
    let refuse = || PwmError::Frequency {
        hz: frequency_hz,
        min_hz,
        max_hz,
    };
    if !(frequency_hz.is_finite() && frequency_hz > 0.0) {
        return Err(refuse());
    }
    let value = (osc_hz / (f64::from(COUNTS) * frequency_hz)).round() - 1.0;
    if value < f64::from(PRESCALE_MIN) || value > f64::from(PRESCALE_MAX) {
        return Err(refuse());
    }
    // In 3..=255 after the check above, so the cast is exact.
    Ok(value as u8)
}

/// Refuses an oscillator frequency that is not positive, finite and at most 50 MHz.
pub fn check_oscillator(osc_hz: f64) -> Result<(), PwmError> {
    if osc_hz.is_finite() && osc_hz > 0.0 && osc_hz <= OSC_MAX_HZ {
        Ok(())
    } else {
        Err(PwmError::Oscillator { hz: osc_hz })
    }
}

/// The OFF count of a pulse of `pulse_us` starting at count 0: pulse x osc / (prescale + 1),
/// rounded to the nearest count (half away from zero), clamped to 1..=4095 (a channel with
/// equal ON and OFF counts gives no pulse at all, and 4096 would be always on). NaN gives 1.
#[must_use]
pub fn off_count(pulse_us: f64, osc_hz: f64, prescale: u8) -> u16 {
    // One product and one division, so pulses on the count grid land on it exactly.
    let counts = (pulse_us * osc_hz / ((f64::from(prescale) + 1.0) * 1e6)).round();
    if counts.is_nan() {
        return 1;
    }
    // Clamped to 1..=4095 first, so the cast is exact.
    counts.clamp(1.0, f64::from(COUNTS - 1)) as u16
}

/// The pulse width (us) `off` counts give: the inverse of [`off_count`] without the rounding.
#[must_use]
pub fn pulse_us(off: u16, osc_hz: f64, prescale: u8) -> f64 {
    f64::from(off) * (f64::from(prescale) + 1.0) / osc_hz * 1e6
}

/// The four channel registers (ON_L, ON_H, OFF_L, OFF_H) of a pulse from count 0 to `off`.
#[must_use]
pub fn channel_bytes(off: u16) -> [u8; 4] {
    let [low, high] = off.to_le_bytes();
    [0, 0, low, high & 0x0F]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prescale_at_25_mhz() {
        // 25e6 / (4096 x 50) = 122.07 -> 122 - 1.
        assert_eq!(prescale(25e6, 50.0).unwrap(), 121);
        // 25e6 / (4096 x 400) = 15.26 -> 15 - 1.
        assert_eq!(prescale(25e6, 400.0).unwrap(), 14);
        assert_eq!(prescale(25e6, 1000.0).unwrap(), 5);
        // The ends: prescale 255 (23.84 Hz) and 3 (1525.88 Hz).
        let (min_hz, max_hz) = frequency_range_hz(25e6);
        assert!((min_hz - 23.84).abs() < 0.01, "{min_hz}");
        assert!((max_hz - 1525.88).abs() < 0.01, "{max_hz}");
        assert_eq!(prescale(25e6, max_hz).unwrap(), PRESCALE_MIN);
        assert_eq!(prescale(25e6, min_hz).unwrap(), PRESCALE_MAX);
    }

    #[test]
    fn prescale_rounds_half_up() {
        // 25.088 MHz / (4096 x 50 Hz) = 122.5 exactly: rounds to 123, prescale 122; a
        // frequency a little higher rounds down.
        let osc = 25.088e6;
        assert_eq!(prescale(osc, 50.0).unwrap(), 122);
        assert_eq!(prescale(osc, 50.01).unwrap(), 121);
    }

    #[test]
    fn frequencies_outside_the_prescale_are_refused() {
        // 1800 Hz rounds to 3.39 -> 3 - 1 = 2 < 3; 20 Hz to 305 - 1 > 255.
        for hz in [1800.0, 20.0, 0.0, -50.0, f64::NAN, f64::INFINITY] {
            match prescale(25e6, hz) {
                Err(PwmError::Frequency { min_hz, max_hz, .. }) => {
                    assert!(min_hz < 24.0 && max_hz > 1525.0);
                }
                other => panic!("{hz} Hz: {other:?}"),
            }
        }
        // The rounding reaches a little past the exact ends: 1600 Hz rounds to prescale 3.
        assert_eq!(prescale(25e6, 1600.0).unwrap(), 3);
        assert!(matches!(
            prescale(0.0, 50.0),
            Err(PwmError::Oscillator { .. })
        ));
        assert!(matches!(
            prescale(60e6, 50.0),
            Err(PwmError::Oscillator { .. })
        ));
    }

    #[test]
    fn actual_frequency_from_the_prescale() {
        // Prescale 121 at 25 MHz: 25e6 / (4096 x 122) = 50.03 Hz.
        let f = frequency_hz(25e6, 121);
        assert!((f - 50.028).abs() < 0.001, "{f}");
        // A 27 MHz oscillator (internal one 8 % fast) asked for 50 Hz: 131.8 -> 131.
        assert_eq!(prescale(27e6, 50.0).unwrap(), 131);
    }

    #[test]
    fn counts_round_to_the_nearest() {
        // Prescale 121 at 25 MHz: one count is 122 / 25e6 = 4.88 us.
        // 1500 us: 307.38 -> 307; 1100: 225.41 -> 225; 1900: 389.34 -> 389.
        assert_eq!(off_count(1500.0, 25e6, 121), 307);
        assert_eq!(off_count(1100.0, 25e6, 121), 225);
        assert_eq!(off_count(1900.0, 25e6, 121), 389);
        // Half a count rounds up: at prescale 99 one count is 4 us, 1230 us is 307.5 counts.
        assert_eq!(off_count(1230.0, 25e6, 99), 308);
        assert_eq!(off_count(1229.99, 25e6, 99), 307);
        assert!((pulse_us(308, 25e6, 99) - 1232.0).abs() < 1e-9);
        // Never 0 (no pulse) nor 4096 (always on); NaN is the shortest pulse.
        assert_eq!(off_count(0.0, 25e6, 121), 1);
        assert_eq!(off_count(1e9, 25e6, 121), 4095);
        assert_eq!(off_count(f64::NAN, 25e6, 121), 1);
        // The bytes: ON at 0, OFF little-endian with the full-off bit clear.
        assert_eq!(channel_bytes(307), [0, 0, 0x33, 0x01]);
        assert_eq!(channel_bytes(4095), [0, 0, 0xFF, 0x0F]);
        assert_eq!(channel_base(0), 0x06);
        assert_eq!(channel_base(15), 0x42);
    }
}
