//! `guppy identify REC.mcap --params FILE --out MODEL.yaml [--report DIR] [--prior MODEL.yaml]`:
//! the simulator's vehicle model fitted to a recording ([`guppy_lab::identify`]); parsing and
//! dispatch only.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use guppy_config::DEFAULT_NODE_NAME;
use guppy_config::output_file::OutputFile;
use guppy_lab::identify::{self, IdentifyOptions, Setup};

/// Options of `guppy identify`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording (MCAP, ROS 2 CDR): odometry and /sim/motor_forces/m_i.
    #[arg(value_name = "REC.mcap")]
    recording: PathBuf,
    /// Controller params file: motor geometry and the rigid mass (robot_mass).
    #[arg(long, value_name = "FILE")]
    params: PathBuf,
    /// Node whose `ros__parameters` to read.
    #[arg(long, default_value = DEFAULT_NODE_NAME)]
    node_name: String,
    /// Where to write the identified simulated-vehicle file (`guppy sim --model` reads it).
    #[arg(long, value_name = "MODEL.yaml")]
    out: PathBuf,
    /// Directory for the fit report (identify.md, identify.json).
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// Prior simulated-vehicle file: kept for what the recording does not excite, and the
    /// source of everything not identified (odometry noise, current, rigid inertia split).
    /// Default: built from the params (a uniform cube's inertia, no added mass or damping).
    #[arg(long, value_name = "MODEL.yaml")]
    prior: Option<PathBuf>,
    /// Odometry topic (nav_msgs/Odometry).
    #[arg(long, default_value = guppy_msgs::topics::DEFAULT_ODOM_TOPIC)]
    odom_topic: String,
    /// Fraction of the record held out for the prediction test (every n-th of 20 blocks,
    /// n = 1 / FRACTION).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.25)]
    holdout: f64,
}

/// Runs `guppy identify`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut inputs = vec![args.recording.as_path(), args.params.as_path()];
    inputs.extend(args.prior.as_deref());
    let output = OutputFile::check(&args.out, &inputs)
        .with_context(|| format!("--out {}", args.out.display()))?;
    let loaded = crate::vehicles::load(&args.params, &args.node_name)?;
    let params = &loaded.params;
    let prior = match &args.prior {
        Some(path) => {
            let loaded = guppy_sim::load_sim_file(path)?;
            crate::output::warn_each(&path.display().to_string(), &loaded.warnings);
            loaded.config
        }
        None => identify::prior_from_params(params)
            .with_context(|| format!("prior from {}", args.params.display()))?,
    };
    let recording = guppy_bag::read_recording(&args.recording)?;
    let source = args.recording.display().to_string();
    crate::output::warn_each(&source, recording.skipped_lines());
    if let Some(damage) = &recording.damage {
        tracing::warn!("{source}: the file ends early ({damage}); using what came before");
    }
    let data = identify::from_recording(
        &recording,
        &args.odom_topic,
        guppy_msgs::topics::MOTOR_FORCE_PREFIX,
        params.motor_count(),
    )?;
    let setup = Setup {
        motor_coefficients: params.motor_coefficients.clone(),
        mass_kg: params.robot_mass,
        prior,
    };
    let options = IdentifyOptions {
        holdout_fraction: args.holdout,
        ..IdentifyOptions::default()
    };
    let identified = identify::identify(&data, &setup, &options)?;
    let title = format!("guppy identify {source}");
    let comment = vec![
        format!("Identified by guppy identify from {source}"),
        format!("with the params {}.", args.params.display()),
        "See the fit report for each figure's uncertainty and source; each figure's 1-sigma"
            .to_owned(),
        "is in the .uncertainty.json beside this file (guppy tune draws its models from it)."
            .to_owned(),
    ];
    let model = identify::model_yaml(&identified.config, &comment);
    output.write(model.as_bytes())?;
    let sigma_path = guppy_lab::robust::uncertainty_path(&args.out);
    let sigma = serde_json::to_string_pretty(&identify::uncertainty(&identified))?;
    std::fs::write(&sigma_path, sigma)
        .with_context(|| format!("cannot write {}", sigma_path.display()))?;
    let markdown = identify::report_markdown(&identified, &title);
    if let Some(dir) = &args.report {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let json = serde_json::to_string_pretty(&identify::report_json(&identified))?;
        for (name, text) in [("identify.md", &markdown), ("identify.json", &json)] {
            let path = dir.join(name);
            std::fs::write(&path, text)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    let mut stdout = std::io::stdout().lock();
    write!(stdout, "{markdown}").map_err(crate::output::write_error)?;
    writeln!(
        stdout,
        "\nmodel written to {}, each figure's 1-sigma to {}",
        args.out.display(),
        sigma_path.display()
    )
    .map_err(crate::output::write_error)?;
    Ok(())
}
