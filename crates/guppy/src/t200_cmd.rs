//! `guppy t200`: a thruster bench driver: throttle lines from stdin, the latest one sent over
//! SocketCAN at `--tx-hz` through the same `T200Interface` the node uses
//! ([`guppy_drive`] has the loop and the line format). A bad line stops the run with
//! zeros and exit status 2; SIGINT or SIGTERM stop it with zeros (exit 0). The counters go to
//! stderr at the end.

use anyhow::Context;
use guppy_can::{
    BusVerdict, EstopPolarity, MonoTime, StandardId, T200Config, T200Interface,
    default_throttle_ids, parse_standard_id,
};
use guppy_control::VehicleState;
use guppy_drive::{DriveEvent, DriveInputs, drive_to_end, spawn_reader};
use std::time::Instant;

/// Arguments of `guppy t200`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// SocketCAN interface (can0, vcan0, ...).
    #[arg(long = "can", value_name = "IFACE")]
    iface: String,
    /// Throttle frame ids in motor order, comma separated, hex (0x411) or decimal
    /// [default: 0x411,0x412,...,0x418].
    #[arg(long, value_name = "IDS", value_delimiter = ',', value_parser = parse_id)]
    ids: Option<Vec<StandardId>>,
    /// Throttle rounds per second (one frame per motor per round).
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    tx_hz: f64,
    /// Bus bit rate in bit/s, for the bus budget (50 % warns, 90 % is refused).
    #[arg(long, value_name = "BIT/S", default_value_t = 500_000)]
    bitrate: u32,
    /// Stop after this many seconds (holding the last stdin line); default: when stdin ends.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Send zeros while the board's heartbeat (0x010) is missing, and until the first one.
    #[arg(long)]
    require_heartbeat: bool,
    /// Heartbeat timeout in seconds, with --require-heartbeat.
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    heartbeat_timeout: f64,
    /// Do not stop output while the board reports its e-stop (0x01B) engaged.
    #[arg(long)]
    ignore_estop: bool,
    /// How the e-stop frame's payload reads.
    #[arg(long, value_enum, default_value = "nonzero-engaged")]
    estop_polarity: PolarityArg,
    /// Also send this controller state on 0x201 (the board drives motors only in holding, nav,
    /// task or teleop); DISABLED is sent while output is disabled and at the end.
    #[arg(long, value_name = "STATE", value_parser = parse_state)]
    board_state: Option<VehicleState>,
    /// Board state frames per second, with --board-state.
    #[arg(long, value_name = "HZ", default_value_t = 10.0)]
    state_hz: f64,
    /// Rounds of zeros sent at start and at the end.
    #[arg(long, value_name = "N", default_value_t = 3)]
    zero_rounds: u32,
    /// Also print the final counters as one JSON line on stderr.
    #[arg(long)]
    stats_json: bool,
}

/// `--estop-polarity` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum PolarityArg {
    /// Any non-zero data byte means engaged.
    NonzeroEngaged,
    /// All-zero data means engaged.
    ZeroEngaged,
}

fn parse_state(text: &str) -> Result<VehicleState, String> {
    VehicleState::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = VehicleState::ALL.iter().map(|s| s.name()).collect();
        format!("{text:?} is not a state: one of {}", names.join(", "))
    })
}

fn parse_id(text: &str) -> Result<StandardId, String> {
    parse_standard_id("--ids", text).map_err(|e| e.to_string())
}

fn config_from(args: &Args) -> anyhow::Result<T200Config> {
    let heartbeat_timeout = if args.require_heartbeat {
        Some(crate::flags::seconds(
            args.heartbeat_timeout,
            "--heartbeat-timeout",
            false,
        )?)
    } else {
        None
    };
    crate::flags::rate_hz(args.tx_hz, "--tx-hz")?;
    if args.board_state.is_some() {
        crate::flags::rate_hz(args.state_hz, "--state-hz")?;
    }
    Ok(T200Config {
        ids: args.ids.clone().unwrap_or_else(default_throttle_ids),
        tx_hz: args.tx_hz,
        bitrate: args.bitrate,
        zero_rounds: args.zero_rounds,
        board_state_hz: args.board_state.map(|_| args.state_hz),
        estop: !args.ignore_estop,
        estop_polarity: match args.estop_polarity {
            PolarityArg::NonzeroEngaged => EstopPolarity::NonZeroEngaged,
            PolarityArg::ZeroEngaged => EstopPolarity::ZeroEngaged,
        },
        heartbeat_timeout,
        ..T200Config::default()
    })
}

/// Runs `guppy t200`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = config_from(&args)?;
    let duration = args
        .duration
        .map(|s| crate::flags::seconds(s, "--duration", true))
        .transpose()?;
    // Bad settings and a refused bus budget are the caller's input (exit 2), found before the
    // interface is touched.
    let load = config.validate()?;
    if load.verdict() == BusVerdict::Warn {
        tracing::warn!("CAN bus budget above 50 %: {load}");
    }
    let stop = crate::stop_on_signals_twice_exits()?;
    let motors = config.ids.len();
    let ids = guppy_drive::ids_text(&config.ids);
    let opened = Instant::now();
    let mut iface = T200Interface::open(&args.iface, config, MonoTime::ZERO)?;
    if let Some(state) = args.board_state {
        iface.set_board_state(state);
    }
    let (iface_name, hz) = (&args.iface, args.tx_hz);
    tracing::info!("t200: {motors} motors on {iface_name} (ids {ids}), {hz} Hz; bus budget {load}");
    // The shared line reader: 1 MiB per line at most, invalid UTF-8 named by its line.
    let open_stdin = || guppy_config::lines::Lines::new(std::io::stdin().lock());
    let rx = spawn_reader(open_stdin, motors).context("starting the stdin reader")?;
    let inputs = DriveInputs {
        rx: &rx,
        stop: &stop,
        duration,
        opened,
    };
    let (outcome, summary) = drive_to_end(iface_name, &mut iface, &inputs, log_event);
    crate::output::summary_to_stderr(&summary, args.stats_json)?;
    drop(iface);
    // A bad line is guppy_can's BadInput: the input's fault, exit status 2.
    outcome.map(|_| ()).map_err(anyhow::Error::new)
}

fn log_event(event: DriveEvent) {
    if event.is_warning() {
        tracing::warn!("t200: {event}");
    } else {
        tracing::info!("t200: {event}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_parse() {
        assert_eq!(parse_id("0x411").map(|id| id.as_raw()), Ok(0x411));
        assert!(parse_id("0x900").is_err());
    }
}
