//! `guppy pwm`: the bench tool beside `guppy t200` for thrusters on a PCA9685 over Linux I2C:
//! throttle lines from stdin, each applied as it arrives after the ESC arming time
//! ([`guppy_drive::pwm`] has the loop, [`guppy_pwm`] the driver). The end of stdin,
//! `--duration`, SIGINT or SIGTERM end the run with neutral on every used channel (exit 0);
//! a bad line with neutral and exit status 2; a missing bus or a chip that does not answer
//! is a configuration fault (exit status 2). The counters go to stderr at the end.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use guppy_drive::DriveInputs;
use guppy_drive::pwm::{PwmEvent, drive_pwm_to_end};
use guppy_drive::spawn_reader;
use guppy_pwm::{Pca9685Output, PwmConfig};

/// Arguments of `guppy pwm`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The I2C bus the PCA9685 is on (/dev/i2c-1, ...).
    #[arg(long = "i2c", value_name = "DEVICE")]
    device: PathBuf,
    /// The chip's 7-bit address, hex (0x40) or decimal [default: pwm_address, or 0x40].
    #[arg(long, value_name = "ADDR", value_parser = parse_address)]
    address: Option<u16>,
    /// The PWM settings (pwm_channels, pwm_reversed, pwm_min_us, ..., docs/pwm.md) and the
    /// motor count from this params file; without it motor i is on channel i, 1100-1900 us,
    /// 50 Hz.
    #[arg(long, value_name = "FILE", conflicts_with = "motors")]
    params: Option<PathBuf>,
    /// Node whose `ros__parameters` to read, with --params.
    #[arg(long, default_value = guppy_config::DEFAULT_NODE_NAME)]
    node_name: String,
    /// Motors without --params (one throttle per motor on each line).
    #[arg(long, value_name = "N", default_value_t = 8)]
    motors: usize,
    /// Seconds of neutral on every channel after start before any other pulse (ESC arming)
    /// [default: pwm_arming_s, or 2].
    #[arg(long, value_name = "S")]
    arming: Option<f64>,
    /// Stop after this many seconds (holding the last stdin line); default: when stdin ends.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Also print the final counters as one JSON line on stderr.
    #[arg(long)]
    stats_json: bool,
}

fn parse_address(text: &str) -> Result<u16, String> {
    let parsed = match text.strip_prefix("0x").or_else(|| text.strip_prefix("0X")) {
        Some(hex) => u16::from_str_radix(hex, 16),
        None => text.parse(),
    };
    parsed.map_err(|_| format!("--address {text:?} is not a number (0x40 or 64)"))
}

/// The settings and the params file's address: from `--params`, or motor i on channel i.
fn settings(args: &Args) -> anyhow::Result<(PwmConfig, Option<u16>)> {
    if let Some(path) = &args.params {
        let (params, config) = guppy_config::pwm_params::load_pwm_params(path, &args.node_name)?;
        return Ok((config, Some(params.address)));
    }
    if !(1..=guppy_pwm::regs::CHANNELS).contains(&args.motors) {
        return Err(crate::InputError(format!(
            "--motors {}: the PCA9685 has 16 channels (1 to 16 motors)",
            args.motors
        ))
        .into());
    }
    Ok((PwmConfig::default_for(args.motors), None))
}

/// Runs `guppy pwm`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let duration = args
        .duration
        .map(|s| crate::flags::seconds(s, "--duration", true))
        .transpose()?;
    let (mut config, file_address) = settings(&args)?;
    if let Some(arming) = args.arming {
        config.arming_s = arming;
    }
    let address = args.address.or(file_address).unwrap_or(0x40);
    // Bad settings are the caller's input (exit 2), found before the bus is touched.
    let timing = config.validate()?;
    let stop = crate::stop_on_signals_twice_exits()?;
    let motors = config.motors.len();
    let opened = Instant::now();
    let arming_s = config.arming_s;
    let mut out = Pca9685Output::open(&args.device, address, config, 0)?;
    let device = args.device.display().to_string();
    tracing::info!(
        "pwm: {motors} motors on {device} at {:#04x}, {:.3} Hz (prescale {}), arming {} s",
        address,
        timing.frequency_hz,
        timing.prescale,
        arming_s
    );
    // The shared line reader: 1 MiB per line at most, invalid UTF-8 named by its line.
    let open_stdin = || guppy_config::lines::Lines::new(std::io::stdin().lock());
    let rx = spawn_reader(open_stdin, motors).context("starting the stdin reader")?;
    let inputs = DriveInputs {
        rx: &rx,
        stop: &stop,
        duration,
        opened,
    };
    let (outcome, summary) = drive_pwm_to_end(&device, &mut out, &inputs, log_event);
    crate::output::summary_to_stderr(&summary, args.stats_json)?;
    drop(out);
    outcome.map(|_| ()).map_err(anyhow::Error::new)
}

fn log_event(event: PwmEvent) {
    if event.is_warning() {
        tracing::warn!("pwm: {event}");
    } else {
        tracing::info!("pwm: {event}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_parse() {
        assert_eq!(parse_address("0x40"), Ok(0x40));
        assert_eq!(parse_address("65"), Ok(65));
        assert!(parse_address("0xZZ").is_err());
    }
}
