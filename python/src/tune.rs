//! The gain search of `guppy tune` ([`guppy_lab::tune::plan`], the same set-up the command
//! runs) as `guppy_control.tune`: the tuned gains, the before/after table's rows, the set's
//! and the tuned params text as Python objects. The GIL is released while it searches.

use std::path::PathBuf;

use guppy_config::node_params::NodeParams;
use guppy_config::{DEFAULT_NODE_NAME, ParamMapExt, ParamValue, load_params_file, read_yaml_file};
use guppy_control::params::ChassisControllerParams;
use guppy_lab::robust::MetricSummary;
use guppy_lab::tune::plan::{self, DEFAULT_MODELS, DEFAULT_SEEDS, TuneOptions, TunePlan};
use guppy_lab::tune::seeds::{self, ComparisonRow, DEFAULT_MARGIN};
use guppy_lab::tune::{TuneError, Tuned};
use guppy_sim::scenario::LoopSettings;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors;
use crate::sim::sim_config;

/// What `tune` found (the data of `guppy tune`'s output).
#[pyclass(module = "guppy_control", frozen, get_all)]
pub struct Tuning {
    /// Every parameter the search may change, with its tuned value (as written to the file;
    /// the controller's units: gains per m, rad, m/s, rad/s as the parameter's name says).
    pub gains: Py<PyDict>,
    /// The same parameters' values in the params file the search started from.
    pub start_gains: Py<PyDict>,
    /// The params file's text with only the tuned lines rewritten (`guppy tune --out`'s file).
    pub text: String,
    /// Each rewritten parameter with its line in the file (1-based), in file order.
    pub changed: Vec<(String, usize)>,
    /// The `ros2 param set` line of each rewritten parameter, for the node running.
    pub param_set: Vec<String>,
    /// The before/after table over the seeds: one dict per judged metric (scenario, metric,
    /// threshold, with_margin, before, before_verdict, after, after_verdict; values the
    /// metric's worst over the seeds in its unit; verdict "ok", "thin" or "FAIL").
    pub table: Py<PyList>,
    /// With the model set (not single_model): one dict per judged metric (scenario, metric,
    /// threshold, worst_before, pass_before, worst_after, pass_after; pass fractions 0 to 1);
    /// else None.
    pub set_table: Option<Py<PyList>>,
    /// Models in the set (None with single_model).
    pub set_models: Option<u64>,
    /// Fractions of the set passing every scenario, before and after (0 to 1).
    pub set_pass: Option<(f64, f64)>,
    /// Whether the tuned gains pass every scenario on every seed (`guppy tune` exits 1 if not).
    pub passes: bool,
    /// Seeds on which every metric passes with the margin.
    pub passed_with_margin: usize,
    /// The seeds of the table.
    pub seeds: Vec<u64>,
    /// Evaluations the searches made, each start included.
    pub evaluations: usize,
    /// Cases the search ran (each every scenario on one model or seed).
    pub runs: usize,
    /// What one evaluation ran, in words.
    pub objective: String,
    /// Each evaluation's line, as `guppy tune` prints them on stderr.
    pub steps: Vec<String>,
}

#[pymethods]
impl Tuning {
    fn __repr__(&self) -> String {
        format!(
            "Tuning(evaluations={}, passes={}, changed={})",
            self.evaluations,
            if self.passes { "True" } else { "False" },
            self.changed.len()
        )
    }
}

/// Runs `guppy tune`'s search from the gains of params file `params` (node `node_name`,
/// whose node settings the scenarios run with) on the built-in `vehicle` or the model file
/// `model` (the set drawn from `MODEL.uncertainty.json` beside it when there is one). The
/// keywords are the command's flags: `seeds` (1 to 100), `seed` (default the model's),
/// `budget` (evaluations; default 60, with single_model 200), `margin` (0 to 1], `robust`
/// (models in the set, 1 to 1000), `single_model`; `threads` (default every core). Nothing
/// is written: the tuned file's text is `Tuning.text`. The GIL is released while it runs
/// (minutes with the defaults). Raises InputError for an option out of its range,
/// ParamsFileError / ParamsError for the params file, SimulationError for the model.
#[pyfunction]
#[pyo3(signature = (params, vehicle = "guppy", model = None, node_name = DEFAULT_NODE_NAME, seeds = DEFAULT_SEEDS, seed = None, budget = None, margin = DEFAULT_MARGIN, robust = DEFAULT_MODELS, single_model = false, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn tune(
    py: Python<'_>,
    params: PathBuf,
    vehicle: &str,
    model: Option<PathBuf>,
    node_name: &str,
    seeds: u64,
    seed: Option<u64>,
    budget: Option<usize>,
    margin: f64,
    robust: u64,
    single_model: bool,
    threads: Option<usize>,
) -> PyResult<Tuning> {
    let defaults = TuneOptions::default();
    let options = TuneOptions {
        seeds,
        seed,
        budget,
        margin,
        robust,
        single_model,
        threads: threads.unwrap_or(defaults.threads),
    };
    options.check().map_err(|e| option_error(&e))?;
    let source = params.display().to_string();
    let text = read_yaml_file(&params).map_err(|e| errors::from_config(&e))?;
    let loaded = load_params_file(&params, node_name).map_err(|e| errors::from_config(&e))?;
    plan::check_replaceable(&text, node_name, &source).map_err(|e| file_error(&e))?;
    let settings = loop_settings(&loaded.map, &loaded.params)?;
    let spread = plan::spread(model.as_deref()).map_err(|e| {
        let path = model.as_deref().map(guppy_lab::robust::uncertainty_path);
        let path = path.map(|p| p.display().to_string()).unwrap_or_default();
        errors::input("model", path, &chain(&e))
    })?;
    let (_, config) = sim_config(vehicle, model)?;
    let plan = TunePlan::new(loaded.params, settings, config, spread, options)
        .map_err(|e| option_error(&e))?;
    let (tuned, steps) = tuned_or_raise(py.detach(|| {
        let mut steps = Vec::new();
        let tuned = plan.run(|step| steps.push(step.to_string()));
        tuned.map(|tuned| (tuned, steps))
    }))?;
    tuning(py, &plan, &text, node_name, &source, tuned, steps)
}

/// The node's settings from the params file's map, as `guppy tune` reads them.
fn loop_settings(
    map: &guppy_config::ParamMap,
    params: &ChassisControllerParams,
) -> PyResult<LoopSettings> {
    let node = NodeParams::from_param_map(map).map_err(|e| {
        errors::raise::<errors::ParamsError>(e.to_string(), errors::Fields::default())
    })?;
    LoopSettings::from_node(&node, params.motor_count()).map_err(|e| errors::from_sim(&e))
}

/// An error and its sources, as the command line prints them.
fn chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        text.push_str(&format!(": {cause}"));
        source = cause.source();
    }
    text
}

fn option_error(error: &plan::OptionError) -> PyErr {
    errors::input(error.option, &error.value, &error.rule)
}

fn file_error(error: &guppy_config::rewrite::RewriteError) -> PyErr {
    let message = chain(error);
    errors::raise::<errors::ParamsFileError>(
        message.clone(),
        errors::Fields {
            rule: Some(message),
            ..errors::Fields::default()
        },
    )
}

/// The search's simulation error as `SimulationError` (its stage in the message).
fn tuned_or_raise<T>(result: Result<T, TuneError>) -> PyResult<T> {
    result.map_err(|error| {
        let source =
            std::error::Error::source(&error).and_then(|s| s.downcast_ref::<guppy_sim::SimError>());
        match source {
            Some(sim) => errors::raise::<errors::SimulationError>(
                format!("{error}: {sim}"),
                errors::Fields {
                    rule: Some(sim.to_string()),
                    ..errors::Fields::default()
                },
            ),
            None => errors::raise::<errors::SimulationError>(
                error.to_string(),
                errors::Fields::default(),
            ),
        }
    })
}

fn tuning(
    py: Python<'_>,
    plan: &TunePlan,
    text: &str,
    node_name: &str,
    source: &str,
    tuned: Tuned,
    steps: Vec<String>,
) -> PyResult<Tuning> {
    let rewritten =
        plan::tuned_text(text, node_name, source, &tuned.params).map_err(|e| file_error(&e))?;
    let score = plan.verdict(&tuned);
    let rows = seeds::comparison_rows(&tuned.before, &tuned.after, plan.options.margin);
    let set_table = match &tuned.set {
        Some(set) => Some(set_rows(py, &set.before.metrics, &set.after.metrics)?),
        None => None,
    };
    Ok(Tuning {
        gains: gains(py, &tuned.params)?,
        start_gains: gains(py, &plan.start)?,
        param_set: plan::param_set_lines(node_name, &rewritten, &tuned.params),
        text: rewritten.text,
        changed: rewritten.lines,
        table: table(py, &rows)?,
        set_table,
        set_models: tuned.set.as_ref().map(|s| s.models),
        set_pass: tuned.set.as_ref().map(|s| s.fractions()),
        passes: score.nominal_passes,
        passed_with_margin: score.passed,
        seeds: plan.seeds.clone(),
        evaluations: tuned.evaluations,
        runs: tuned.runs,
        objective: plan.objective(),
        steps,
    })
}

/// The tunable parameters of `params` by name: floats, lists of floats for arrays.
fn gains(py: Python<'_>, params: &ChassisControllerParams) -> PyResult<Py<PyDict>> {
    let values = params.to_param_map();
    let out = PyDict::new(py);
    for name in plan::tuned_names() {
        match values.get(name) {
            Some(ParamValue::Double(x)) => out.set_item(name, *x)?,
            Some(ParamValue::DoubleArray(xs)) => out.set_item(name, xs.clone())?,
            Some(ParamValue::Integer(i)) => out.set_item(name, *i)?,
            _ => {}
        }
    }
    Ok(out.unbind())
}

fn table(py: Python<'_>, rows: &[ComparisonRow]) -> PyResult<Py<PyList>> {
    let list = PyList::empty(py);
    for row in rows {
        let d = PyDict::new(py);
        d.set_item("scenario", row.scenario.name())?;
        d.set_item("metric", &row.metric)?;
        d.set_item("threshold", row.threshold.to_string())?;
        d.set_item("with_margin", row.with_margin.to_string())?;
        d.set_item("before", row.before)?;
        d.set_item("before_verdict", row.before_verdict)?;
        d.set_item("after", row.after)?;
        d.set_item("after_verdict", row.after_verdict)?;
        list.append(d)?;
    }
    Ok(list.unbind())
}

fn set_rows(
    py: Python<'_>,
    before: &[MetricSummary],
    after: &[MetricSummary],
) -> PyResult<Py<PyList>> {
    let list = PyList::empty(py);
    for (b, a) in before.iter().zip(after) {
        let d = PyDict::new(py);
        d.set_item("scenario", b.scenario.name())?;
        d.set_item("metric", &b.metric)?;
        d.set_item("threshold", b.threshold.to_string())?;
        d.set_item("worst_before", b.worst)?;
        d.set_item("pass_before", b.pass_fraction)?;
        d.set_item("worst_after", a.worst)?;
        d.set_item("pass_after", a.pass_fraction)?;
        list.append(d)?;
    }
    Ok(list.unbind())
}
