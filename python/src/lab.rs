//! The offline tools on recordings (guppy-lab): `analyze` (the scenarios' metrics on a
//! recording, `guppy analyze --json`) and `identify` (the simulator's vehicle model fitted to
//! a recording, `guppy identify`), as Python objects. The GIL is released while they run.

use guppy_lab::analyze::{self as lab_analyze, AnalyzeSettings};
use guppy_lab::identify::{self as lab_identify, IdentifyOptions, Setup};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

use crate::errors;
use crate::params::Params;

/// Any of the tools' errors (a recording that cannot be read, too little data), with its
/// message.
fn lab_error(error: &dyn std::error::Error) -> PyErr {
    errors::raise::<errors::Error>(
        error.to_string(),
        errors::Fields {
            rule: Some(error.to_string()),
            ..errors::Fields::default()
        },
    )
}

fn read(path: &PathBuf) -> PyResult<guppy_bag::Recording> {
    guppy_bag::read_recording(path).map_err(|e| lab_error(&e))
}

/// The scenarios' metrics on a recording (MCAP, as `ros2 bag record -s mcap` or
/// `guppy sim --record` writes it), with the pose-lock deadband and motor bounds of `params`
/// (default: the built-in guppy's): the dict `guppy analyze --json` prints.
#[pyfunction]
#[pyo3(signature = (path, params = None, odom_topic = guppy_msgs::topics::DEFAULT_ODOM_TOPIC))]
pub fn analyze<'py>(
    py: Python<'py>,
    path: PathBuf,
    params: Option<PyRef<'py, Params>>,
    odom_topic: &str,
) -> PyResult<Bound<'py, PyAny>> {
    // The deadband and bounds: `params`, else the built-in guppy's (as `guppy analyze`).
    let settings = match &params {
        Some(p) => AnalyzeSettings::from_params(&p.inner, &p.source),
        None => {
            let v = guppy_config::Vehicle::Guppy;
            let loaded = v.params().map_err(|e| errors::from_config(&e))?;
            let source = format!(
                "the built-in {} params ({})",
                v.name(),
                v.params_file_name()
            );
            AnalyzeSettings::from_params(&loaded.params, &source)
        }
    };
    let json = py.detach(|| -> PyResult<serde_json::Value> {
        let recording = read(&path)?;
        let analysis =
            lab_analyze::analyze(&recording, odom_topic, &settings).map_err(|e| lab_error(&e))?;
        Ok(analysis.json(&analysis.sections()))
    })?;
    crate::json::to_py(py, &json)
}

/// The simulator's vehicle model fitted to a recording (odometry and
/// /sim/motor_forces/m_i) with the motor geometry and rigid mass of `params`; `prior` a
/// simulated-vehicle file (default: built from the params). Returns a dict: `report` (the
/// fit, as `guppy identify --report`'s identify.json), `model` (the YAML text
/// `guppy identify --out` writes, without its comment) and `uncertainty` (each figure's
/// 1-sigma, as the .uncertainty.json beside it).
#[pyfunction]
#[pyo3(signature = (path, params, prior = None, holdout = 0.25, odom_topic = guppy_msgs::topics::DEFAULT_ODOM_TOPIC))]
pub fn identify<'py>(
    py: Python<'py>,
    path: PathBuf,
    params: PyRef<'py, Params>,
    prior: Option<PathBuf>,
    holdout: f64,
    odom_topic: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let params = &params.inner;
    let prior = match prior {
        Some(file) => {
            guppy_sim::load_sim_file(&file)
                .map_err(|e| errors::from_sim(&e))?
                .config
        }
        None => lab_identify::prior_from_params(params).map_err(|e| lab_error(&e))?,
    };
    let setup = Setup {
        motor_coefficients: params.motor_coefficients.clone(),
        mass_kg: params.robot_mass,
        prior,
    };
    let options = IdentifyOptions {
        holdout_fraction: holdout,
        ..IdentifyOptions::default()
    };
    let motors = params.motor_count();
    let (report, model, sigma) = py.detach(|| -> PyResult<_> {
        let recording = read(&path)?;
        let data = lab_identify::from_recording(
            &recording,
            odom_topic,
            guppy_msgs::topics::MOTOR_FORCE_PREFIX,
            motors,
        )
        .map_err(|e| lab_error(&e))?;
        let identified =
            lab_identify::identify(&data, &setup, &options).map_err(|e| lab_error(&e))?;
        let sigma = serde_json::to_value(lab_identify::uncertainty(&identified))
            .map_err(|e| lab_error(&e))?;
        Ok((
            lab_identify::report_json(&identified),
            lab_identify::model_yaml(&identified.config, &[]),
            sigma,
        ))
    })?;
    let out = PyDict::new(py);
    out.set_item("report", crate::json::to_py(py, &report)?)?;
    out.set_item("model", model)?;
    out.set_item("uncertainty", crate::json::to_py(py, &sigma)?)?;
    Ok(out)
}
