//! `guppy excite --params FILE [--axes LIST] [--amplitude LIST] [--step-s S] [--rest-s S]
//! [--chirp-s S] [--duration S]`: the identification run's `/cmd_vel` sequence over ROS 2
//! ([`guppy_node::excite`]), its limits and defaults derived from the params file
//! ([`guppy_control::excitation`]). Enter, SIGINT or SIGTERM stops it with zero commands. It
//! prints the `ros2 param set` lines that raise the node's command shaping for the run.

use std::io::BufRead;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use guppy_control::excitation::{
    AXIS_LABELS, Excitation, ExcitationLimits, ExcitationSettings, SegmentKind, axis_index,
    identification_params,
};
use guppy_control::params::{ChassisControllerParams, names};
use guppy_node::excite::{ExciteOptions, run_excite};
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
    #[arg(long, value_name = "S", default_value_t = guppy_control::excitation::DEFAULT_MAX_DURATION_S)]
    duration: f64,
    /// Publication rate (Hz).
    #[arg(long, value_name = "HZ", default_value_t = 20.0)]
    rate_hz: f64,
    /// The command topic.
    #[arg(long, default_value = "/cmd_vel")]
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
    apply_amplitudes(&mut settings, &args.amplitude)?;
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

/// `--amplitude`: one number for every axis, or AXIS=VALUE pairs.
fn apply_amplitudes(settings: &mut ExcitationSettings, items: &[String]) -> anyhow::Result<()> {
    for item in items {
        let item = item.trim();
        let (axes, text): (Vec<usize>, &str) = match item.split_once('=') {
            Some((name, value)) => {
                let k = axis_index(name.trim()).ok_or_else(|| {
                    InputError(format!(
                        "--amplitude {item}: unknown axis {name:?} (one of {})",
                        AXIS_LABELS.join(", ")
                    ))
                })?;
                (vec![k], value.trim())
            }
            None => ((0..6).collect(), item),
        };
        let value: f64 = text.parse().map_err(|_| {
            InputError(format!(
                "--amplitude {item}: {text:?} is not a number (m/s or rad/s)"
            ))
        })?;
        for k in axes {
            settings.amplitude[k] = value;
        }
    }
    Ok(())
}

/// A one-line-per-segment account of the sequence, for stderr.
fn describe(excitation: &Excitation) -> String {
    let mut text = format!(
        "excitation: {:.1} s; nominal excursion per axis (m, m, m, rad, rad, rad): {:?}\n",
        excitation.duration_s(),
        excitation
            .excursion()
            .map(|e| (e * 1000.0).round() / 1000.0)
    );
    for segment in excitation.segments() {
        let what = match segment.kind {
            SegmentKind::Step { level } => format!("step {level:+.3}"),
            SegmentKind::Chirp {
                amplitude,
                start_hz,
                end_hz,
            } => format!("chirp {amplitude:.3}, {start_hz} to {end_hz} Hz"),
        };
        text.push_str(&format!(
            "  {:7.1} s  {:5}  {:5.1} s  {what}\n",
            segment.start_s, AXIS_LABELS[segment.axis], segment.duration_s
        ));
    }
    text
}

/// The `ros2 param set` lines that raise the node's command shaping for the run
/// ([`identification_params`]) and those that put the file's limits back afterwards.
fn shaping_lines(params: &ChassisControllerParams) -> String {
    let run = identification_params(params);
    let list = |v: &nalgebra::Vector6<f64>| {
        let items: Vec<String> = v.iter().map(|x| format!("{:.3}", x)).collect();
        format!("\"[{}]\"", items.join(", "))
    };
    let set = |p: &ChassisControllerParams| {
        format!(
            "  ros2 param set /control_chassis {} {}\n  ros2 param set /control_chassis {} {}\n",
            names::VELOCITY_ACCELERATION_LIMIT,
            list(&p.velocity_acceleration_limit),
            names::VELOCITY_JERK_LIMIT,
            list(&p.velocity_jerk_limit)
        )
    };
    format!(
        "command shaping: the file's limits would cut the chirps far below their amplitude \
         (docs/identify.md); for the run raise them to the thrusters' maximum on the node:\n{}\
         and afterwards put them back:\n{}",
        set(&run),
        set(params)
    )
}

/// Runs `guppy excite`.
pub fn run_excite_cmd(args: ExciteArgs) -> anyhow::Result<()> {
    let (excitation, params) = excitation(&args)?;
    eprint!("{}", describe(&excitation));
    eprint!("{}", shaping_lines(&params));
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
