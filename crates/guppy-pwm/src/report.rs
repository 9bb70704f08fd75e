//! `guppy check`'s PWM table: per motor its channel, direction, the pulse (and its count) at
//! the motor's lower and upper thrust bound, neutral, and the ESC's dead band.

use std::fmt::Write as _;

use guppy_control::params::ChassisControllerParams;
use guppy_control::thruster::{T200Curve, ThrottleMap};

use crate::motor::{PwmConfig, PwmTiming};
use crate::regs;

/// The table for `config` (checked: `timing` is its [`PwmConfig::validate`]) with the
/// controller's thrust bounds and thrust-to-throttle map (the T200 curve at the supply
/// voltage, or linear). The dead band is the T200 curve's measured one, when the supply voltage
/// is within the table's (10 to 20 V).
#[must_use]
pub fn pwm_table(
    config: &PwmConfig,
    timing: &PwmTiming,
    controller: &ChassisControllerParams,
) -> String {
    let lower = controller.motor_lower_bounds.as_slice();
    let upper = controller.motor_upper_bounds.as_slice();
    let map = ThrottleMap::new(
        controller.thruster_model,
        controller.supply_voltage,
        lower,
        upper,
    )
    .ok();
    let dead_band = T200Curve::at_voltage(controller.supply_voltage)
        .ok()
        .map(|c| c.dead_band_us());
    let mut text = format!(
        "PWM (PCA9685): {:.3} Hz (prescale {}, oscillator {} Hz), one count {:.2} us, arming {} s",
        timing.frequency_hz,
        timing.prescale,
        config.oscillator_hz,
        timing.count_us,
        config.arming_s
    );
    let band = dead_band.map_or_else(
        || "-".to_owned(),
        |(low, high)| format!("{low:.0}-{high:.0}"),
    );
    text.push_str(
        "\n  motor  channel  direction  lower bound N -> us (count)  upper bound N -> us (count)  \
         neutral us (count)  dead band us",
    );
    for (i, m) in config.motors.iter().enumerate() {
        let pulse = |thrust: f64| {
            let throttle = map.as_ref().map_or(0.0, |map| map.throttle(i, thrust));
            let us = m.pulse_us(throttle);
            let count = regs::off_count(us, config.oscillator_hz, timing.prescale);
            format!("{thrust:8.2} -> {us:6.1} ({count:4})")
        };
        let neutral = regs::off_count(m.neutral_us, config.oscillator_hz, timing.prescale);
        let _ = write!(
            text,
            "\n  {i:5}  {:7}  {:9}  {:>27}  {:>27}  {:>18}  {band}",
            m.channel,
            if m.reversed { "reversed" } else { "normal" },
            pulse(lower.get(i).copied().unwrap_or(0.0)),
            pulse(upper.get(i).copied().unwrap_or(0.0)),
            format!("{:.0} ({neutral})", m.neutral_us),
        );
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motor::MotorPwm;

    #[test]
    fn the_table_shows_each_motors_pulses() {
        let mut controller = ChassisControllerParams::new(
            nalgebra::Matrix6xX::zeros(2),
            nalgebra::DVector::from_element(2, -40.0),
            nalgebra::DVector::from_element(2, 50.0),
        );
        controller.supply_voltage = 16.0;
        let mut config = PwmConfig::default_for(2);
        config.motors[1] = MotorPwm {
            reversed: true,
            ..MotorPwm::on_channel(9)
        };
        let timing = config.validate().unwrap();
        let text = pwm_table(&config, &timing, &controller);
        let rows: Vec<&str> = text.lines().skip(2).collect();
        assert_eq!(rows.len(), 2, "{text}");
        assert!(
            rows[1].contains("reversed") && rows[1].contains("  9  "),
            "{text}"
        );
        assert!(text.contains("prescale 121"), "{text}");
        // The curve at 16 V: -40 N is a reverse pulse, 50 N a forward one; mirrored when
        // reversed, and never beyond the limits.
        let curve = T200Curve::at_voltage(16.0).unwrap();
        let forward = MotorPwm::on_channel(0).pulse_for_thrust(&curve, 50.0);
        assert!(
            rows[0].contains(&format!("{forward:6.1}")),
            "{forward}: {text}"
        );
        let mirrored = 3000.0 - forward;
        assert!(
            rows[1].contains(&format!("{mirrored:6.1}")),
            "{mirrored}: {text}"
        );
        let (low, high) = curve.dead_band_us();
        assert!(text.contains(&format!("{low:.0}-{high:.0}")), "{text}");
    }
}
