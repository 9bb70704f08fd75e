//! Monte Carlo robustness: every scenario on models perturbed around a vehicle's file, as the
//! real vehicle differs from the file. Each model is drawn from a seed, so a run is repeatable;
//! models run in parallel on every core.
//!
//! What is perturbed ([`Spread`], defaults in brackets): the mass and the displaced volume
//! together [x0.7-1.3] (the vehicle's inertia and its net buoyancy scale, its density is kept),
//! the added mass [x0.7-1.3], the rigid-body inertia [x0.5-2.5, on top of the mass factor], the linear and quadratic damping
//! [x0.5-2], the thruster lag [0.05-0.2 s], the odometry latency [0-60 ms], the centre of
//! buoyancy's height [+-2 cm] and a constant current of random horizontal direction
//! [0-0.2 m/s]. Scale factors are drawn log-uniformly (x0.5 as likely as x2), the rest uniformly.

mod summary;
pub mod uncertainty;

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use guppy_control::params::ChassisControllerParams;
use nalgebra::Vector3;

use guppy_sim::rng::SplitMix64;
use guppy_sim::scenario::{self, LoopSettings, Metric, ScenarioKind, ScenarioResult, Threshold};
use guppy_sim::{SimConfig, SimError};

pub use summary::{REPORTED_MODELS, print_summary, rerun_worst, summary_json, write_worst};
pub use uncertainty::{Uncertainty, UncertaintyError, uncertainty_path};

/// A closed range `[low, high]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower end.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

const fn range(low: f64, high: f64) -> Range {
    Range { low, high }
}

impl Range {
    fn uniform(self, rng: &mut SplitMix64) -> f64 {
        self.low + (self.high - self.low) * rng.next_f64_open0()
    }

    fn log_uniform(self, rng: &mut SplitMix64) -> f64 {
        (self.low.ln() + (self.high.ln() - self.low.ln()) * rng.next_f64_open0()).exp()
    }
}

/// How far the models stray from the vehicle's file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    /// Factor on mass and volume together.
    pub mass_scale: Range,
    /// Factor on the added mass.
    pub added_mass_scale: Range,
    /// Factor on the rigid-body inertia about the centre of gravity.
    pub inertia_scale: Range,
    /// Factor on the linear and the quadratic damping.
    pub damping_scale: Range,
    /// Thruster time constant (s).
    pub thruster_lag_s: Range,
    /// Odometry latency (s).
    pub odometry_latency_s: Range,
    /// Offset of the centre of buoyancy along body z (m).
    pub cob_height_offset_m: Range,
    /// Speed of a constant current in a random horizontal direction (m/s).
    pub current_m_s: Range,
}

impl Default for Spread {
    fn default() -> Self {
        Self {
            mass_scale: range(0.7, 1.3),
            added_mass_scale: range(0.7, 1.3),
            inertia_scale: range(0.5, 2.5),
            damping_scale: range(0.5, 2.0),
            thruster_lag_s: range(0.05, 0.2),
            odometry_latency_s: range(0.0, 0.06),
            cob_height_offset_m: range(-0.02, 0.02),
            current_m_s: range(0.0, 0.2),
        }
    }
}

/// One model's draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    /// Factor on mass and volume.
    pub mass_scale: f64,
    /// Factor on the added mass.
    pub added_mass_scale: f64,
    /// Factor on the rigid-body inertia.
    pub inertia_scale: f64,
    /// Factor on the damping.
    pub damping_scale: f64,
    /// Thruster time constant (s).
    pub thruster_lag_s: f64,
    /// Odometry latency (s).
    pub odometry_latency_s: f64,
    /// Centre-of-buoyancy offset along body z (m).
    pub cob_height_offset_m: f64,
    /// Current, world ENU (m/s).
    pub current_world_m_s: Vector3<f64>,
}

impl Spread {
    /// The draw of model `index` of the set seeded `seed`.
    pub fn draw(&self, seed: u64, index: u64) -> Perturbation {
        let mut rng = SplitMix64::for_stream(seed, index);
        let heading = std::f64::consts::TAU * rng.next_f64_open0();
        let speed = self.current_m_s.uniform(&mut rng);
        Perturbation {
            mass_scale: self.mass_scale.log_uniform(&mut rng),
            added_mass_scale: self.added_mass_scale.log_uniform(&mut rng),
            inertia_scale: self.inertia_scale.log_uniform(&mut rng),
            damping_scale: self.damping_scale.log_uniform(&mut rng),
            thruster_lag_s: self.thruster_lag_s.uniform(&mut rng),
            odometry_latency_s: self.odometry_latency_s.uniform(&mut rng),
            cob_height_offset_m: self.cob_height_offset_m.uniform(&mut rng),
            current_world_m_s: Vector3::new(speed * heading.cos(), speed * heading.sin(), 0.0),
        }
    }
}

impl Perturbation {
    /// `nominal` as this draw makes it (its noise seed kept).
    pub fn apply(&self, nominal: &SimConfig) -> SimConfig {
        let mut config = nominal.clone();
        let v = &mut config.vehicle;
        v.mass_kg *= self.mass_scale;
        v.volume_m3 *= self.mass_scale;
        v.inertia_cg_kg_m2 *= self.inertia_scale * self.mass_scale;
        v.added_mass *= self.added_mass_scale;
        v.linear_damping *= self.damping_scale;
        v.quadratic_damping *= self.damping_scale;
        v.center_of_buoyancy_m.z += self.cob_height_offset_m;
        config.thrusters.time_constant_s = self.thruster_lag_s;
        config.odometry.latency_s = self.odometry_latency_s;
        config.current.velocity_world_m_s += self.current_world_m_s;
        config
    }
}

/// One model's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelOutcome {
    /// Its index in the set.
    pub index: u64,
    /// Its draw.
    pub perturbation: Perturbation,
    /// Every scenario's result (traces dropped).
    pub results: Vec<ScenarioResult>,
}

impl ModelOutcome {
    /// Judged metrics that missed their threshold.
    pub fn failures(&self) -> usize {
        self.results
            .iter()
            .flat_map(|r| &r.metrics)
            .filter(|m| !m.passes())
            .count()
    }
}

/// Per judged metric, over every model.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricSummary {
    /// The scenario.
    pub scenario: ScenarioKind,
    /// The metric's name.
    pub metric: String,
    /// Its threshold.
    pub threshold: Threshold,
    /// The worst value over the models (farthest on the failing side).
    pub worst: f64,
    /// Fraction of the models on which it passed.
    pub pass_fraction: f64,
}

/// The whole set.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustReport {
    /// Each model, in index order.
    pub models: Vec<ModelOutcome>,
    /// Each judged metric.
    pub metrics: Vec<MetricSummary>,
}

impl RobustReport {
    /// Fraction of the models on which every scenario passed.
    pub fn pass_fraction(&self) -> f64 {
        let passed = self.models.iter().filter(|m| m.failures() == 0).count();
        passed as f64 / self.models.len().max(1) as f64
    }

    /// The `count` models with the most failed metrics (ties: lower index first).
    pub fn worst_models(&self, count: usize) -> Vec<&ModelOutcome> {
        let mut models: Vec<&ModelOutcome> = self.models.iter().collect();
        models.sort_by_key(|m| (std::cmp::Reverse(m.failures()), m.index));
        models.truncate(count);
        models
    }
}

/// What to run: the controller, the vehicle, the node's settings, the scenarios.
#[derive(Clone, Copy, Debug)]
pub struct RobustRun<'a> {
    /// The controller's parameters.
    pub params: &'a ChassisControllerParams,
    /// The nominal vehicle.
    pub nominal: &'a SimConfig,
    /// The node's settings.
    pub settings: &'a LoopSettings,
    /// The scenarios, in order.
    pub kinds: &'a [ScenarioKind],
    /// How far the models stray.
    pub spread: Spread,
    /// Seed of the set.
    pub seed: u64,
    /// Worker threads (at least 1).
    pub threads: usize,
}

impl RobustRun<'_> {
    /// Every scenario on model `index`, traces kept.
    pub fn run_model(&self, index: u64) -> Result<ModelOutcome, SimError> {
        let perturbation = self.spread.draw(self.seed, index);
        let config = perturbation.apply(self.nominal);
        let results = self
            .kinds
            .iter()
            .map(|&kind| {
                let name = format!("model {index}");
                scenario::run(kind, &name, self.params, &config, self.settings)
                    .map(unjudged_on_perturbed_models)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ModelOutcome {
            index,
            perturbation,
            results,
        })
    }

    /// `models` models, in parallel; the first error stops the run.
    pub fn run(&self, models: u64) -> Result<RobustReport, SimError> {
        let models = parallel_map(models as usize, self.threads, |index| {
            let mut outcome = self.run_model(index as u64)?;
            outcome.results.iter_mut().for_each(|r| r.traces.clear());
            Ok(outcome)
        })?;
        let runs: Vec<&[ScenarioResult]> = models.iter().map(|m| m.results.as_slice()).collect();
        let metrics = summarise(&runs);
        Ok(RobustReport { models, metrics })
    }
}

/// The metrics judged on the nominal model only, reported on the perturbed ones: the
/// feed-forward surge speed of `imu-depth` (it measures the drag model against the plant,
/// which the perturbations change on purpose).
fn unjudged_on_perturbed_models(mut result: ScenarioResult) -> ScenarioResult {
    for metric in &mut result.metrics {
        if metric.name == guppy_sim::sensor_scenarios::FEED_FORWARD_METRIC {
            metric.threshold = None;
        }
    }
    result
}

/// `job(0)` .. `job(count - 1)` on `threads` worker threads (at least 1), each taking the next
/// index when it is free; the results in index order. The first error stops the workers from
/// taking more and is returned.
pub fn parallel_map<T: Send>(
    count: usize,
    threads: usize,
    job: impl Fn(usize) -> Result<T, SimError> + Sync,
) -> Result<Vec<T>, SimError> {
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, T)>> = Mutex::new(Vec::with_capacity(count));
    let failed: Mutex<Option<SimError>> = Mutex::new(None);
    let work = || {
        loop {
            let index = next.fetch_add(1, Ordering::Relaxed);
            let stop = failed.lock().map_or(true, |f| f.is_some());
            if index >= count || stop {
                return;
            }
            match job(index) {
                Ok(value) => {
                    if let Ok(mut done) = done.lock() {
                        done.push((index, value));
                    }
                }
                Err(error) => {
                    if let Ok(mut failed) = failed.lock() {
                        failed.get_or_insert(error);
                    }
                    return;
                }
            }
        }
    };
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(work);
        }
    });
    if let Some(error) = failed.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(error);
    }
    let mut done = done.into_inner().unwrap_or_else(|e| e.into_inner());
    done.sort_by_key(|(index, _)| *index);
    Ok(done.into_iter().map(|(_, value)| value).collect())
}

/// How far `value` is on the failing side of `threshold` (larger is worse).
fn badness(threshold: Threshold, value: f64) -> f64 {
    if value.is_nan() {
        return f64::INFINITY;
    }
    match threshold {
        Threshold::AtMost(_) => value,
        Threshold::AtLeast(_) => -value,
        Threshold::Between(min, max) => (value - (min + max) / 2.0).abs(),
    }
}

/// Per judged metric of `runs` (each run: the same scenarios in the same order, as on every
/// model of a set or every seed of one model), the worst value and the fraction passing.
pub fn summarise(runs: &[&[ScenarioResult]]) -> Vec<MetricSummary> {
    let Some(first) = runs.first() else {
        return Vec::new();
    };
    let mut summaries = Vec::new();
    for (k, result) in first.iter().enumerate() {
        for (j, metric) in result.metrics.iter().enumerate() {
            let Some(threshold) = metric.threshold else {
                continue;
            };
            let values: Vec<&Metric> = runs.iter().map(|r| &r[k].metrics[j]).collect();
            let worst = values
                .iter()
                .map(|m| m.value)
                .max_by(|a, b| badness(threshold, *a).total_cmp(&badness(threshold, *b)))
                .unwrap_or(f64::NAN);
            let passed = values.iter().filter(|m| m.passes()).count();
            summaries.push(MetricSummary {
                scenario: result.kind,
                metric: metric.name.clone(),
                threshold,
                worst,
                pass_fraction: passed as f64 / runs.len() as f64,
            });
        }
    }
    summaries
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_stay_in_their_ranges_and_repeat_from_the_seed() {
        let spread = Spread::default();
        let within = |r: Range, v: f64| (r.low..=r.high).contains(&v);
        for index in 0..1000 {
            let p = spread.draw(7, index);
            assert_eq!(p, spread.draw(7, index), "model {index} repeats");
            assert!(within(spread.mass_scale, p.mass_scale));
            assert!(within(spread.added_mass_scale, p.added_mass_scale));
            assert!(within(spread.inertia_scale, p.inertia_scale));
            assert!(within(spread.damping_scale, p.damping_scale));
            assert!(within(spread.thruster_lag_s, p.thruster_lag_s));
            assert!(within(spread.odometry_latency_s, p.odometry_latency_s));
            assert!(within(spread.cob_height_offset_m, p.cob_height_offset_m));
            let speed = p.current_world_m_s.norm();
            assert!(within(spread.current_m_s, speed) || speed < 1e-12);
            assert_eq!(p.current_world_m_s.z, 0.0);
        }
        assert_ne!(
            spread.draw(7, 0),
            spread.draw(8, 0),
            "another seed, another set"
        );
    }

    #[test]
    fn a_draw_changes_the_model_as_documented() {
        let nominal = guppy_sim::load_builtin(guppy_sim::SimVehicle::Guppy)
            .expect("built-in vehicle")
            .config;
        let p = Perturbation {
            mass_scale: 1.2,
            added_mass_scale: 0.8,
            inertia_scale: 2.0,
            damping_scale: 0.5,
            thruster_lag_s: 0.15,
            odometry_latency_s: 0.04,
            cob_height_offset_m: -0.01,
            current_world_m_s: Vector3::new(0.1, 0.0, 0.0),
        };
        let c = p.apply(&nominal);
        let (v, n) = (&c.vehicle, &nominal.vehicle);
        assert!((v.mass_kg - 1.2 * n.mass_kg).abs() < 1e-12);
        assert!((v.volume_m3 - 1.2 * n.volume_m3).abs() < 1e-12);
        let net = |m: &guppy_sim::VehicleModel| m.buoyancy_n() - m.weight_n();
        assert!((net(v) - 1.2 * net(n)).abs() < 1e-9, "density kept");
        assert!((v.inertia_cg_kg_m2 - n.inertia_cg_kg_m2 * 2.4).norm() < 1e-12);
        assert!((v.added_mass - n.added_mass * 0.8).norm() < 1e-12);
        assert!((v.quadratic_damping - n.quadratic_damping * 0.5).norm() < 1e-12);
        assert!((v.center_of_buoyancy_m.z - (n.center_of_buoyancy_m.z - 0.01)).abs() < 1e-12);
        assert_eq!(c.thrusters.time_constant_s, 0.15);
        assert_eq!(c.odometry.latency_s, 0.04);
        assert_eq!(
            c.current.velocity_world_m_s.x,
            nominal.current.velocity_world_m_s.x + 0.1
        );
        c.validate().expect("a perturbed model is still valid");
    }
}
