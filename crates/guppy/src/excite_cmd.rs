//! `guppy excite --params FILE [--axes LIST] [--amplitude LIST] [--step-s S] [--rest-s S]
//! [--chirp-s S] [--duration S]`: the identification run's `/cmd_vel` sequence over ROS 2
//! ([`guppy_node::excite`]), its limits and defaults derived from the params file
//! ([`guppy_design::excitation`]). Enter, SIGINT or SIGTERM stops it with zero commands. It
//! prints the `ros2 param set` lines that raise the node's command shaping for the run.

use std::io::BufRead;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use guppy_control::params::ChassisControllerParams;
use guppy_design::excitation::{Excitation, ExcitationLimits, ExcitationSettings};
use guppy_node::excite::{ExciteOptions, run_excite, shaping_lines};
use guppy_node::ros_env::RosEnv;

use crate::InputError;

/// Arguments of `guppy excite`.
#[derive(clap::Args, Debug)]
pub struct ExciteArgs {
    /// ROS 2 params file of the vehicle (the limits and defaults come from it); give it more
    /// than once to layer files.
    #[arg(long, value_name = "FILE", required = true)]
    params: Vec<PathBuf>,
    /// The params files' node name.
    #[arg(long, default_value = guppy_config::DEFAULT_NODE_NAME)]
    params_node: String,
    /// Axes to excite, comma-separated: surge, sway, heave, roll, pitch, yaw, or all
    /// [default: every axis the thrusters can push along].
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    axes: Vec<String>,
    /// Amplitudes (m/s, rad/s), comma-separated: one number for every selected axis, or
    /// AXIS=VALUE pairs [default: from the params file].
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    amplitude: Vec<String>,
    /// How long each step is held (s), every axis [default: 4 s, shorter where the excursion
    /// limit asks].
    #[arg(long, value_name = "S")]
    step_s: Option<f64>,
    /// Rest at zero between steps and axes (s).
    #[arg(long, value_name = "S")]
    rest_s: Option<f64>,
    /// Each axis's chirp (s); 0 for none.
    #[arg(long, value_name = "S")]
    chirp_s: Option<f64>,
    /// The longest the whole sequence may last (s); a longer one is refused.
    #[arg(long, value_name = "S", default_value_t = guppy_design::excitation::DEFAULT_MAX_DURATION_S)]
    duration: f64,
    /// Publication rate (Hz).
    #[arg(long, value_name = "HZ", default_value_t = 20.0)]
    rate_hz: f64,
    /// The command topic.
    #[arg(long, default_value = guppy_msgs::topics::CMD_VEL_TOPIC)]
    cmd_topic: String,
    /// Seconds to wait for a subscriber (the node) before giving up.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    wait_s: f64,
    /// Print the sequence and exit without publishing.
    #[arg(long)]
    dry_run: bool,
}

/// The excitation the arguments ask for, within the params file's limits.
fn excitation(args: &ExciteArgs) -> anyhow::Result<(Excitation, ChassisControllerParams)> {
    let config = guppy_node::config::load_config(
        &args.params,
        &args.params_node,
        &guppy_config::ParamMap::new(),
    )?;
    crate::output::warn_each("params", &config.warnings);
    let mut limits = ExcitationLimits::for_vehicle(&config.controller);
    limits.duration_s = args.duration;
    let mut settings = ExcitationSettings::for_vehicle(&limits);
    if !args.axes.is_empty() {
        let names: Vec<&str> = args.axes.iter().map(|a| a.trim()).collect();
        settings.select_axes(&names).map_err(input)?;
    }
    let items: Vec<&str> = args.amplitude.iter().map(String::as_str).collect();
    settings.set_amplitudes(&items).map_err(input)?;
    if let Some(step) = args.step_s {
        settings.step_s = [step; 6];
    }
    if let Some(rest) = args.rest_s {
        settings.rest_s = rest;
    }
    if let Some(chirp) = args.chirp_s {
        settings.chirp_s = chirp;
    }
    let excitation = Excitation::new(&settings, &limits).map_err(input)?;
    Ok((excitation, config.controller))
}

fn input(error: impl std::fmt::Display) -> InputError {
    InputError(format!("excitation: {error}"))
}

/// Runs `guppy excite`.
pub fn run_excite_cmd(args: ExciteArgs) -> anyhow::Result<()> {
    let (excitation, params) = excitation(&args)?;
    eprint!("{excitation}{}", shaping_lines(&params));
    if args.dry_run {
        return Ok(());
    }
    let wait = crate::flags::seconds(args.wait_s, "--wait-s", false)?;
    let stop = crate::stop_on_signals()?;
    stop_on_enter(stop.clone());
    let summary = run_excite(
        ExciteOptions {
            node_name: "guppy_excite".to_owned(),
            namespace: "/".to_owned(),
            cmd_topic: args.cmd_topic,
            rate_hz: args.rate_hz,
            excitation,
            wait_for_subscriber: wait,
            stop,
        },
        RosEnv::from_env()?,
    )?;
    eprintln!(
        "excite: {} ({} commands, {:.1} s played), then {} zero commands",
        if summary.completed {
            "sequence complete"
        } else {
            "stopped"
        },
        summary.published,
        summary.played_s,
        summary.zeros
    );
    Ok(())
}

/// A line on stdin (Enter) sets `stop`; the end of stdin (none attached) does not.
fn stop_on_enter(stop: Arc<AtomicBool>) {
    std::thread::spawn(move || {
        let mut line = String::new();
        if matches!(std::io::stdin().lock().read_line(&mut line), Ok(n) if n > 0) {
            stop.store(true, Ordering::Release);
        }
    });
}
