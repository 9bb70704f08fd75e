//! Where a tune evaluation's time goes: every scenario timed on one thread, on the nominal
//! model and on each model of a robustness set, with the node's default settings.
//!
//! `cargo run --profile ci -p guppy-lab --example tune_profile -- VEHICLE PARAMS.yaml [MODELS]`
//! (VEHICLE: guppy or bluerov2-heavy; MODELS default 10). Prints per scenario the wall time on
//! the nominal model and the mean, minimum and maximum over the models, then the totals.

use std::time::Instant;

use guppy_lab::robust::Spread;
use guppy_sim::SimVehicle;
use guppy_sim::scenario::{self, LoopSettings, ScenarioKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: tune_profile VEHICLE PARAMS.yaml [MODELS]";
    let vehicle = match args.first().map(String::as_str) {
        Some("guppy") => SimVehicle::Guppy,
        Some("bluerov2-heavy") => SimVehicle::Bluerov2Heavy,
        _ => return Err(usage.into()),
    };
    let path = args.get(1).ok_or(usage)?;
    let models: u64 = args.get(2).map_or(Ok(10), |m| m.parse())?;
    let params =
        guppy_config::load_params_file(std::path::Path::new(path), "control_chassis")?.params;
    let nominal = guppy_sim::load_builtin(vehicle)?.config;
    let settings = LoopSettings::defaults(params.motor_count())?;
    let spread = Spread::default();
    println!(
        "{:<13} {:>10} {:>10} {:>10} {:>10}",
        "scenario", "nominal s", "mean s", "min s", "max s"
    );
    let (mut total_nominal, mut total_models) = (0.0, 0.0);
    for kind in ScenarioKind::ALL {
        let started = Instant::now();
        scenario::run(kind, "nominal", &params, &nominal, &settings)?;
        let on_nominal = started.elapsed().as_secs_f64();
        let mut times = Vec::new();
        for index in 0..models {
            let config = spread.draw(0, index).apply(&nominal);
            let started = Instant::now();
            scenario::run(kind, "model", &params, &config, &settings)?;
            times.push(started.elapsed().as_secs_f64());
        }
        let sum: f64 = times.iter().sum();
        let min = times.iter().copied().fold(f64::INFINITY, f64::min);
        let max = times.iter().copied().fold(0.0, f64::max);
        println!(
            "{:<13} {on_nominal:>10.3} {:>10.3} {min:>10.3} {max:>10.3}",
            kind.name(),
            sum / models.max(1) as f64
        );
        total_nominal += on_nominal;
        total_models += sum;
    }
    println!(
        "total: nominal {total_nominal:.2} s, {models} models {total_models:.2} s ({:.2} s per model), one thread",
        total_models / models.max(1) as f64
    );
    Ok(())
}
