//! `guppy tune (--model MODEL.yaml | --vehicle V) --params FILE --out TUNED.yaml [--robust N |
//! --single-model] [--seeds K] [--budget EVALS]`: the gain search of [`guppy_lab::tune`], set up by
//! [`guppy_lab::tune::plan`].
//! By default its objective is the model and N models drawn around it ([`guppy_lab::robust`],
//! as `guppy sim --robust`), from what `guppy identify` left uncertain when
//! `MODEL.uncertainty.json` is beside the model ([`guppy_lab::robust::uncertainty`]), else
//! from the robustness set's spreads; with `--single-model`, the model alone over K seeds,
//! every scenario judged with a margin ([`guppy_lab::tune::seeds`]). Each evaluation on stderr;
//! on stdout the before/after table over the seeds, the set's pass fraction and worst case per
//! metric before and after, and FILE with only the tuned lines rewritten as TUNED.yaml
//! ([`guppy_config::rewrite`]). Exit status 1 if the tuned gains still fail a scenario on the
//! model.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use guppy_config::DEFAULT_NODE_NAME;
use guppy_config::output_file::OutputFile;
use guppy_control::params::ChassisControllerParams;
use guppy_lab::tune::Tuned;
use guppy_lab::tune::plan::{self, DEFAULT_MODELS, DEFAULT_SEEDS, TuneOptions, TunePlan};
use guppy_lab::tune::seeds::{self, DEFAULT_MARGIN};
use guppy_sim::SimVehicle;

use crate::InputError;

/// Options of `guppy tune`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Simulated-vehicle file to tune on (`guppy identify`'s output, or any `guppy sim
    /// --model` file); default the built-in vehicle of --vehicle.
    #[arg(long, value_name = "MODEL.yaml")]
    model: Option<PathBuf>,
    /// Built-in simulated vehicle to tune on instead: guppy (default) or bluerov2-heavy.
    #[arg(long, value_parser = crate::vehicles::parse, conflicts_with = "model")]
    vehicle: Option<SimVehicle>,
    /// Params file whose gains the search starts from (and whose node settings it runs with).
    #[arg(long, value_name = "FILE")]
    params: PathBuf,
    /// Node whose `ros__parameters` to read and rewrite.
    #[arg(long, default_value = DEFAULT_NODE_NAME)]
    node_name: String,
    /// Where to write FILE with the tuned values (must not be FILE itself).
    #[arg(long, value_name = "TUNED.yaml")]
    out: PathBuf,
    /// Seeds (sensor noise, current variation) of the before/after table, and every
    /// evaluation's with --single-model (the screening before the set search runs the first).
    #[arg(long, value_name = "K", default_value_t = DEFAULT_SEEDS)]
    seeds: u64,
    /// First seed (the others follow it), also the set's seed; default the model's own seed.
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Evaluations at most, the start included (one is every scenario on every model of the
    /// set, or with --single-model on every seed); default 60, with --single-model 200.
    #[arg(long, value_name = "EVALS")]
    budget: Option<usize>,
    /// Each judged metric must be within this fraction of its threshold (0 to 1).
    #[arg(long, value_name = "M", default_value_t = DEFAULT_MARGIN)]
    margin: f64,
    /// Models of the set the search ranks gains by (drawn around the model, seeded by --seed;
    /// from MODEL.uncertainty.json when it is beside --model): ranked by the model passing,
    /// then the models passing every scenario, then the shortfall. One evaluation costs up to
    /// N + 1 runs of every scenario (it stops once it cannot beat the best).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MODELS)]
    robust: u64,
    /// Search on the model alone over the seeds, every metric with the margin (the search
    /// before sets were the default; gains fitted to one model).
    #[arg(long)]
    single_model: bool,
}

impl Args {
    /// The search options of the flags, on every core.
    fn options(&self) -> TuneOptions {
        TuneOptions {
            seeds: self.seeds,
            seed: self.seed,
            budget: self.budget,
            margin: self.margin,
            robust: self.robust,
            single_model: self.single_model,
            ..TuneOptions::default()
        }
    }
}

/// `--out`, checked before the search: writable, and neither the params file nor the model
/// (by device and inode, so a hard link or symlink to either is refused too).
fn output_file(args: &Args) -> anyhow::Result<OutputFile> {
    let mut inputs = vec![args.params.as_path()];
    inputs.extend(args.model.as_deref());
    OutputFile::check(&args.out, &inputs).with_context(|| format!("--out {}", args.out.display()))
}

/// What would otherwise fail after the search: the output's file system has room for the
/// tuned file (the params text with a few numbers changed: room for it twice over), and every
/// parameter the search may change is replaceable where the params file writes it.
fn check_before_the_search(args: &Args, output: &OutputFile, text: &str) -> anyhow::Result<()> {
    output
        .reserve(2 * text.len())
        .with_context(|| format!("--out {}", args.out.display()))?;
    plan::check_replaceable(text, &args.node_name, &args.params.display().to_string())?;
    Ok(())
}

/// Runs `guppy tune`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let options = args.options();
    options.check().map_err(|e| InputError(format!("--{e}")))?;
    let output = output_file(&args)?;
    let started = Instant::now();
    let text = guppy_config::read_yaml_file(&args.params)?;
    let start = crate::vehicles::load(&args.params, &args.node_name)?.params;
    check_before_the_search(&args, &output, &text)?;
    let node = crate::vehicles::load_node_params(&args.params, &args.node_name)?;
    let settings = crate::vehicles::loop_settings(&node, start.motor_count())?;
    let (vehicle_name, model) =
        crate::sim_cmd::vehicle_config(args.model.as_deref(), args.vehicle)?;
    let spread = plan::spread(args.model.as_deref())?;
    let plan = TunePlan::new(start, settings, model, spread, options)
        .map_err(|e| InputError(format!("--{e}")))?;
    eprintln!(
        "tuning {} on {vehicle_name}: {} per evaluation, at most {} evaluations, {} threads",
        args.params.display(),
        plan.objective(),
        options.budget(),
        options.threads,
    );
    let tuned = plan.run(|step| eprintln!("{step}"))?;
    report(&args, &plan, &output, &text, &tuned, started)
}

/// The before/after table, the set's fractions, the file written and the verdict (an error,
/// hence exit status 1, if the tuned gains still fail a threshold).
fn report(
    args: &Args,
    plan: &TunePlan,
    output: &OutputFile,
    text: &str,
    tuned: &Tuned,
    started: Instant,
) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    seeds::write_comparison(&mut out, &tuned.before, &tuned.after, args.margin)?;
    if let Some(set) = &tuned.set {
        writeln!(out)?;
        seeds::write_set_comparison(&mut out, &set.before, &set.after)?;
        let (before, after) = set.fractions();
        writeln!(
            out,
            "robustness: {:.0} % of {} models pass every scenario before, {:.0} % after",
            before * 100.0,
            set.models,
            after * 100.0
        )?;
    }
    write_tuned(args, output, text, &tuned.params, &mut out)?;
    let score = plan.verdict(tuned);
    writeln!(
        out,
        "tuned: every scenario passes on {} of {} seeds, with the margin on {}; {} evaluations, \
         {} model runs, {:.0} s",
        if score.nominal_passes { args.seeds } else { 0 },
        args.seeds,
        score.passed,
        tuned.evaluations,
        tuned.runs,
        started.elapsed().as_secs_f64()
    )?;
    if !score.nominal_passes {
        // Exit status 1: the search, not the input, fell short.
        anyhow::bail!("the tuned gains still fail a threshold (see the table)");
    }
    Ok(())
}

/// Writes the params text with the tuned lines rewritten to `--out`, says which, and prints
/// the `ros2 param set` line of each for a running node.
fn write_tuned(
    args: &Args,
    output: &OutputFile,
    text: &str,
    tuned: &ChassisControllerParams,
    out: &mut impl Write,
) -> anyhow::Result<()> {
    let source = args.params.display().to_string();
    let rewritten = plan::tuned_text(text, &args.node_name, &source, tuned)?;
    output.write(rewritten.text.as_bytes())?;
    let lines: Vec<String> = rewritten
        .lines
        .iter()
        .map(|(name, line)| format!("{name} (line {line})"))
        .collect();
    let changed = if lines.is_empty() {
        "nothing changed".to_owned()
    } else {
        lines.join(", ")
    };
    writeln!(out, "wrote {}: {changed}", args.out.display())?;
    // The same values for a running node (validated there as a whole, applied between ticks).
    for line in plan::param_set_lines(&args.node_name, &rewritten, tuned) {
        writeln!(out, "{line}")?;
    }
    Ok(())
}
