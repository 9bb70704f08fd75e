//! The simulator (guppy-sim): a built-in vehicle or a model file, stepped with given motor
//! forces; the open-loop runs of `guppy sim --open-loop`; the closed-loop scenarios of
//! `guppy sim --json` (the GIL released while they run).

use guppy_config::node_params::NodeParams;
use guppy_config::{DEFAULT_NODE_NAME, ParamMap, read_param_map};
use guppy_sim::scenario::{self, LoopSettings, ScenarioKind};
use guppy_sim::{SimConfig, SimVehicle, Simulator as RustSimulator, load_builtin, load_sim_file};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use std::path::PathBuf;

use crate::errors;
use crate::params::Params;

/// A built-in vehicle by name.
pub fn vehicle(name: &str) -> PyResult<SimVehicle> {
    SimVehicle::from_name(name).ok_or_else(|| {
        errors::input(
            "vehicle",
            name,
            &format!("a built-in vehicle: {}", SimVehicle::names()),
        )
    })
}

/// The simulated vehicle: the model file if given, else the built-in vehicle; and its name.
pub fn sim_config(vehicle_name: &str, model: Option<PathBuf>) -> PyResult<(String, SimConfig)> {
    if let Some(path) = model {
        let loaded = load_sim_file(&path).map_err(|e| errors::from_sim(&e))?;
        return Ok((path.display().to_string(), loaded.config));
    }
    let chosen = vehicle(vehicle_name)?;
    let loaded = load_builtin(chosen).map_err(|e| errors::from_sim(&e))?;
    Ok((chosen.name().to_owned(), loaded.config))
}

/// The state as t-less row: x, y, z (m, world ENU), qx, qy, qz, qw (body FLU to world),
/// u, v, w (m/s), p, q, r (rad/s) (body FLU).
fn state_row(state: &guppy_sim::RigidBodyState) -> [f64; 13] {
    let p = state.position_world_m;
    let q = state.orientation_xyzw();
    let t = state.twist_body;
    [
        p.x, p.y, p.z, q[0], q[1], q[2], q[3], t[0], t[1], t[2], t[3], t[4], t[5],
    ]
}

/// The simulated vehicle (rigid body, thrusters with lag, current, sensors), stepped at its
/// physics rate with the motor forces or throttles given.
#[pyclass(module = "guppy_control")]
pub struct Simulator {
    inner: RustSimulator,
}

#[pymethods]
impl Simulator {
    /// A built-in vehicle (`guppy`, `bluerov2_heavy`) or a model file (`model`, a
    /// `guppy sim --model` file); `seed` over the file's.
    #[new]
    #[pyo3(signature = (vehicle = "guppy", model = None, seed = None))]
    fn new(vehicle: &str, model: Option<PathBuf>, seed: Option<u64>) -> PyResult<Self> {
        let (_, mut config) = sim_config(vehicle, model)?;
        if let Some(seed) = seed {
            config.seed = seed;
        }
        RustSimulator::new(&config)
            .map(|inner| Self { inner })
            .map_err(|e| errors::from_sim(&e))
    }

    /// Commands each motor's force (N, motor order); the thrusters follow with their lag.
    fn set_motor_forces(&mut self, forces: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        let forces = forces.as_array().to_vec();
        self.inner
            .set_motor_forces(&forces)
            .map_err(|e| errors::from_sim(&e))
    }

    /// Sends each motor's throttle in [-1, 1] as the thruster board would receive it.
    fn send_throttles(&mut self, throttles: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        let throttles = throttles.as_array().to_vec();
        self.inner
            .send_throttles(&throttles)
            .map_err(|e| errors::from_sim(&e))
    }

    /// Advances `steps` physics steps (GIL released).
    #[pyo3(signature = (steps = 1))]
    fn step(&mut self, py: Python<'_>, steps: u64) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| (0..steps).try_for_each(|_| inner.step()))
            .map_err(|e| errors::from_sim(&e))
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time_s()
    }

    /// Physics step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt_s()
    }

    /// Number of motors N.
    #[getter]
    fn motor_count(&self) -> usize {
        self.inner.motor_count()
    }

    /// The true state, (13,): x, y, z (m, world ENU), qx, qy, qz, qw (body FLU to world
    /// ENU), u, v, w (m/s), p, q, r (rad/s) in body FLU.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &state_row(self.inner.body()))
    }

    /// The thrust each motor applies now (N), after its lag.
    #[getter]
    fn applied_thrust<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.applied_thrust_n())
    }
}

/// An open-loop run as `guppy sim --open-loop`: forces (n, N) held from each row's time in
/// `times` (s, strictly increasing) to the next; returns (n, 14) rows of t, x, y, z, qx, qy,
/// qz, qw, u, v, w, p, q, r (the state at each row's time, before its forces apply).
#[pyfunction]
#[pyo3(signature = (times, forces, vehicle = "guppy", model = None))]
pub fn open_loop<'py>(
    py: Python<'py>,
    times: PyReadonlyArray1<'py, f64>,
    forces: PyReadonlyArray2<'py, f64>,
    vehicle: &str,
    model: Option<PathBuf>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (_, config) = sim_config(vehicle, model)?;
    // The CLI's own reader checks the schedule (header, times, finite forces, row lengths):
    // written with round-tripping numbers, it is the same schedule.
    let motors = config.vehicle.motor_count();
    let mut text = std::iter::once("t".to_owned())
        .chain((0..motors).map(|m| format!("f{m}")))
        .collect::<Vec<_>>()
        .join(",");
    text.push('\n');
    let forces = forces.as_array();
    for (t, row) in times.as_array().iter().zip(forces.rows()) {
        let cells: Vec<String> = std::iter::once(*t)
            .chain(row.iter().copied())
            .map(|x| format!("{x:?}"))
            .collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    let samples = py
        .detach(|| {
            let schedule = guppy_sim::open_loop::parse_force_csv(&text, motors)?;
            guppy_sim::open_loop::simulate_open_loop(
                &config.vehicle,
                &schedule,
                1.0 / f64::from(config.physics_rate_hz),
            )
        })
        .map_err(|e| errors::from_sim(&e))?;
    let flat: Vec<f64> = samples
        .iter()
        .flat_map(|s| std::iter::once(s.time_s).chain(state_row(&s.state)))
        .collect();
    PyArray1::from_vec(py, flat).reshape([samples.len(), 14])
}

/// The controller's parameters and the node's settings the scenarios run with: `params`, or
/// the vehicle's shipped params file.
fn loop_setup(
    params: Option<&Params>,
    vehicle_name: &str,
) -> PyResult<(guppy_control::params::ChassisControllerParams, LoopSettings)> {
    let (controller, map): (_, ParamMap) = match params {
        Some(p) => (p.inner.clone(), p.map.clone()),
        None => {
            let v = vehicle(vehicle_name)?;
            let loaded = v.params().map_err(|e| errors::from_config(&e))?;
            let map = read_param_map(v.params_text(), DEFAULT_NODE_NAME, v.params_file_name())
                .map_err(|e| errors::from_config(&e))?;
            (loaded.params, map)
        }
    };
    let node = NodeParams::from_param_map(&map).map_err(|e| {
        errors::raise::<errors::ParamsError>(e.to_string(), errors::Fields::default())
    })?;
    let settings = LoopSettings::from_node(&node, controller.motor_count())
        .map_err(|e| errors::from_sim(&e))?;
    Ok((controller, settings))
}

/// The scenarios by name (all of `guppy sim`'s default set when None).
fn kinds(names: Option<Vec<String>>) -> PyResult<Vec<ScenarioKind>> {
    let Some(names) = names else {
        return Ok(ScenarioKind::ALL.to_vec());
    };
    names
        .iter()
        .map(|name| {
            ScenarioKind::from_name(name).ok_or_else(|| {
                let known: Vec<&str> = ScenarioKind::ALL
                    .iter()
                    .chain(&ScenarioKind::OPTIONAL)
                    .map(|k| k.name())
                    .collect();
                errors::input("scenario", name, &format!("one of {}", known.join(", ")))
            })
        })
        .collect()
}

/// The closed-loop scenarios (`guppy sim --json`): the controller of `params` (default: the
/// vehicle's shipped params) against the simulated vehicle (`vehicle`, or the file `model`),
/// `seed` over the vehicle's. Returns the same metrics dict as `guppy sim --json` prints.
/// The GIL is released while the scenarios run.
#[pyfunction]
#[pyo3(signature = (vehicle = "guppy", model = None, params = None, scenarios = None, seed = None))]
pub fn run_scenarios<'py>(
    py: Python<'py>,
    vehicle: &str,
    model: Option<PathBuf>,
    params: Option<PyRef<'py, Params>>,
    scenarios: Option<Vec<String>>,
    seed: Option<u64>,
) -> PyResult<Bound<'py, PyAny>> {
    let kinds = kinds(scenarios)?;
    let (name, mut config) = sim_config(vehicle, model)?;
    if let Some(seed) = seed {
        config.seed = seed;
    }
    let (controller, settings) = loop_setup(params.as_deref(), vehicle)?;
    let results = py
        .detach(|| {
            kinds
                .iter()
                .map(|&kind| scenario::run(kind, &name, &controller, &config, &settings))
                .collect::<Result<Vec<_>, _>>()
        })
        .map_err(|e| errors::from_sim(&e))?;
    crate::json::to_py(py, &guppy_lab::report::metrics_json(&results))
}

/// The robustness set (`guppy sim --robust N --json`): the scenarios on `models` models
/// perturbed around the vehicle (mass, added mass, inertia, damping, thruster lag, odometry
/// latency, CoB height, current), `threads` workers (default: every core). Returns the
/// summary dict `guppy sim --robust --json` prints: per metric the worst case and the pass
/// fraction. The GIL is released while the models run.
#[pyfunction]
#[pyo3(signature = (models, vehicle = "guppy", model = None, params = None, scenarios = None, seed = None, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn robust<'py>(
    py: Python<'py>,
    models: u64,
    vehicle: &str,
    model: Option<PathBuf>,
    params: Option<PyRef<'py, Params>>,
    scenarios: Option<Vec<String>>,
    seed: Option<u64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let kinds = kinds(scenarios)?;
    let (name, mut config) = sim_config(vehicle, model)?;
    if let Some(seed) = seed {
        config.seed = seed;
    }
    let (controller, settings) = loop_setup(params.as_deref(), vehicle)?;
    let run = guppy_lab::robust::RobustRun {
        params: &controller,
        nominal: &config,
        settings: &settings,
        kinds: &kinds,
        spread: guppy_lab::robust::Spread::default(),
        seed: config.seed,
        threads: threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
            .max(1),
    };
    let result = py
        .detach(|| run.run(models))
        .map_err(|e| errors::from_sim(&e))?;
    crate::json::to_py(py, &guppy_lab::robust::summary_json(&result, &name))
}
