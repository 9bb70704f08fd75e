//! `guppy sim`: the simulator from the command line.
//!
//! - `guppy sim [--vehicle NAME] [--scenario NAME] [--seed N] [--report DIR] [--json]
//!   [--record FILE.mcap]`: the closed-loop scenarios of [`guppy_sim::scenario`], the controller
//!   against the simulated vehicle; a table (or the metrics JSON), the report, exit status 0
//!   only if every threshold holds. `--pwm-output pca9685` drives the simulated ESCs from a
//!   PCA9685 (quantised pulses) whatever the vehicle file says.
//! - `guppy sim --vehicle NAME --open-loop FILE.csv`: per-motor forces in, true states out
//!   (see [`guppy_sim::open_loop`] for both CSV formats); `-` reads stdin.
//!
//! `guppy bench sim [--vehicle NAME]` ([`bench`]) times the simulator alone.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use guppy_sim::scenario::ScenarioKind;
use guppy_sim::{PwmOutput, SimConfig, SimVehicle, load_sim_file};

use crate::InputError;

/// Options of `guppy sim`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Built-in simulated vehicle: guppy (default) or bluerov2-heavy.
    #[arg(long, value_parser = crate::vehicles::parse)]
    pub(crate) vehicle: Option<SimVehicle>,
    /// Simulated-vehicle file (ROS 2 params YAML, node guppy_sim) instead of a built-in one.
    #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
    pub(crate) model: Option<PathBuf>,
    /// Open loop: forces from FILE.csv (header t,f0,...,f{N-1}; N per motor, held from each
    /// row's t to the next; `-` for stdin); states to stdout as t,x,y,z,qx,qy,qz,qw,u,v,w,p,q,r.
    #[arg(long, value_name = "FILE.csv")]
    open_loop: Option<PathBuf>,
    /// Controller params file for the closed-loop scenarios (default: the vehicle's shipped
    /// params, config/guppy.yaml or config/bluerov2_heavy.yaml).
    #[arg(long, value_name = "FILE")]
    pub(crate) params: Option<PathBuf>,
    /// Run only this scenario (hold, steps, release, square, tilt, saturation, thruster-out,
    /// dropout, states, estop; or, only when named, excite, the identification run, and
    /// thruster-fail, each thruster failing in turn unknown to the controller).
    #[arg(long, value_name = "NAME", value_parser = parse_scenario)]
    pub(crate) scenario: Option<ScenarioKind>,
    /// Seed of the simulation's randomness (sensor noise, current variation).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Directory for the report (index.html with SVG plots, metrics.json).
    #[arg(long, value_name = "DIR", default_value = "report")]
    pub(crate) report: PathBuf,
    /// Print the metrics JSON on stdout instead of the table.
    #[arg(long)]
    pub(crate) json: bool,
    /// Monte Carlo: run the scenarios on N models perturbed around the vehicle's file (mass,
    /// added mass, inertia, damping, thruster lag, odometry latency, CoB height, current) and
    /// report per metric the worst case and the pass fraction.
    #[arg(long, value_name = "N", conflicts_with_all = ["open_loop", "record"])]
    pub(crate) robust: Option<u64>,
    /// Also record the runs as a ROS 2 bag in MCAP (odometry, cmd_vel, motor forces, wrenches;
    /// CDR with the message definitions).
    #[arg(long, value_name = "FILE.mcap", conflicts_with = "open_loop")]
    pub(crate) record: Option<PathBuf>,
    /// What puts out the simulated ESCs' pulses, over the vehicle file's thrusters.pwm_output:
    /// board (the thruster board's exact pulses) or pca9685 (rounded to the chip's 12-bit
    /// counts, updated at its frequency; thrusters.pca9685_* from the vehicle file).
    #[arg(long, value_name = "OUTPUT", value_parser = parse_pwm_output, conflicts_with = "open_loop")]
    pub(crate) pwm_output: Option<PwmOutput>,
}

/// `--pwm-output NAME`.
fn parse_pwm_output(name: &str) -> Result<PwmOutput, String> {
    PwmOutput::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = PwmOutput::ALL.iter().map(|o| o.name()).collect();
        format!("unknown PWM output {name:?}: one of {}", names.join(", "))
    })
}

/// `--scenario NAME`.
fn parse_scenario(name: &str) -> Result<ScenarioKind, String> {
    ScenarioKind::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = ScenarioKind::ALL
            .iter()
            .chain(&ScenarioKind::OPTIONAL)
            .map(|k| k.name())
            .collect();
        format!("unknown scenario {name:?}: one of {}", names.join(", "))
    })
}

/// Runs `guppy sim`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(input) = &args.open_loop {
        let (name, config) = vehicle_config(args.model.as_deref(), args.vehicle)?;
        return open_loop(&name, &config, input);
    }
    crate::scenarios_cmd::run(&args)
}

/// Arguments of `guppy bench sim`.
#[derive(clap::Args, Debug)]
pub struct SimBenchArgs {
    /// Built-in simulated vehicle: guppy or bluerov2-heavy [default: both].
    #[arg(long, value_parser = crate::vehicles::parse)]
    vehicle: Option<SimVehicle>,
    /// Simulated-vehicle file instead of a built-in one.
    #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
    model: Option<PathBuf>,
    /// Simulated seconds per vehicle.
    #[arg(long, value_name = "S", default_value_t = 120.0)]
    seconds: f64,
}

/// `guppy bench sim`: how many times faster than real time the full simulator (1 kHz RK4,
/// thruster chain, current variation, noisy odometry) runs, per vehicle.
pub fn bench(args: SimBenchArgs) -> anyhow::Result<()> {
    crate::flags::seconds(args.seconds, "--seconds", false)?;
    let chosen = match (&args.model, args.vehicle) {
        (None, None) => SimVehicle::ALL.map(Some).to_vec(),
        (_, vehicle) => vec![vehicle],
    };
    let vehicles = chosen
        .into_iter()
        .map(|vehicle| vehicle_config(args.model.as_deref(), vehicle))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut out = std::io::stdout().lock();
    guppy_sim::bench::write_bench_header(&mut out)?;
    for (name, config) in &vehicles {
        let result = guppy_sim::bench::bench_simulator(config, args.seconds)
            .with_context(|| format!("simulator benchmark of {name}"))?;
        guppy_sim::bench::write_bench_row(&mut out, name, &result)?;
    }
    Ok(())
}

/// `--open-loop FILE` (`-` for stdin): the force CSV through the simulator, states to stdout.
fn open_loop(vehicle_name: &str, config: &SimConfig, input: &Path) -> anyhow::Result<()> {
    let (reader, source): (Box<dyn std::io::BufRead>, String) = if input == Path::new("-") {
        (Box::new(std::io::stdin().lock()), "<stdin>".to_owned())
    } else {
        let file = std::fs::File::open(input)
            .map_err(|e| InputError(format!("cannot read {}: {e}", input.display())))?;
        let reader = Box::new(std::io::BufReader::new(file));
        (reader, input.display().to_string())
    };
    // A bad line is a SimError of the input kind: exit status 2.
    let samples = guppy_sim::open_loop::run_open_loop(config, reader)
        .with_context(|| format!("{source} (vehicle {vehicle_name})"))?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    guppy_sim::open_loop::write_open_loop_csv(&samples, &mut out)?;
    out.flush()?;
    Ok(())
}

/// The simulated vehicle and its name: the model file if given, else the built-in vehicle
/// (default guppy). A model file's warnings are logged.
pub(crate) fn vehicle_config(
    model: Option<&Path>,
    vehicle: Option<SimVehicle>,
) -> anyhow::Result<(String, SimConfig)> {
    if let Some(path) = model {
        let loaded = load_sim_file(path)?;
        crate::output::warn_each(&path.display().to_string(), &loaded.warnings);
        return Ok((path.display().to_string(), loaded.config));
    }
    let vehicle = vehicle.unwrap_or(SimVehicle::Guppy);
    let loaded = guppy_sim::load_builtin(vehicle)
        .with_context(|| format!("built-in simulated vehicle {}", vehicle.name()))?;
    Ok((vehicle.name().to_owned(), loaded.config))
}
