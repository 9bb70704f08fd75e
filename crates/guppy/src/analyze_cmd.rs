//! `guppy analyze REC.mcap [--params FILE | --vehicle NAME] [--report DIR] [--json]`: the
//! scenarios' metrics on a recording ([`guppy_lab::analyze`]); parsing and dispatch only.

use std::io::Write;
use std::path::PathBuf;

use guppy_config::DEFAULT_NODE_NAME;
use guppy_lab::analyze::{self, AnalyzeSettings};

use crate::vehicles::Vehicle;

/// Options of `guppy analyze`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording (MCAP, ROS 2 CDR), as `ros2 bag record -s mcap` or `guppy sim --record`
    /// writes it.
    #[arg(value_name = "REC.mcap")]
    recording: PathBuf,
    /// Controller params file: the pose-lock deadband and the motor bounds.
    #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
    params: Option<PathBuf>,
    /// Node whose `ros__parameters` to read.
    #[arg(long, default_value = DEFAULT_NODE_NAME)]
    node_name: String,
    /// Built-in vehicle whose shipped params to use when no --params is given (default guppy).
    #[arg(long, value_parser = crate::vehicles::parse)]
    vehicle: Option<Vehicle>,
    /// Directory for the report (index.html with SVG plots, metrics.json, CSV per section).
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// Print the metrics JSON on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Odometry topic (nav_msgs/Odometry).
    #[arg(long, default_value = guppy_msgs::topics::DEFAULT_ODOM_TOPIC)]
    odom_topic: String,
}

/// The deadband and bounds: the params file, else the built-in vehicle's shipped params.
fn settings(args: &Args) -> anyhow::Result<AnalyzeSettings> {
    if let Some(path) = &args.params {
        let loaded = crate::vehicles::load(path, &args.node_name)?;
        let source = format!("params file {}", path.display());
        return Ok(AnalyzeSettings::from_params(&loaded.params, &source));
    }
    let vehicle = args.vehicle.unwrap_or(Vehicle::Guppy);
    let loaded = vehicle.params()?;
    let source = format!(
        "the built-in {} params ({})",
        vehicle.name(),
        vehicle.params_file_name()
    );
    Ok(AnalyzeSettings::from_params(&loaded.params, &source))
}

/// Runs `guppy analyze`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let settings = settings(&args)?;
    let recording = guppy_bag::read_recording(&args.recording)?;
    let source = args.recording.display().to_string();
    crate::output::warn_each(&source, recording.skipped_lines());
    if let Some(damage) = &recording.damage {
        tracing::warn!("{source}: the file ends early ({damage}); using what came before");
    }
    let analysis = analyze::analyze(&recording, &args.odom_topic, &settings)?;
    let sections = analysis.sections();
    if let Some(dir) = &args.report {
        analysis.write_report(dir, &sections, &source)?;
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &analysis.json(&sections))?;
        writeln!(out).map_err(crate::output::write_error)?;
    } else {
        analysis
            .print_table(&mut out, &sections)
            .map_err(crate::output::write_error)?;
        if let Some(dir) = &args.report {
            writeln!(out, "report: {}", dir.join("index.html").display())
                .map_err(crate::output::write_error)?;
        }
    }
    Ok(())
}
