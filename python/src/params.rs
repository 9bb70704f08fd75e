//! `guppy_control.Params`: validated controller parameters, read by guppy-config exactly as
//! the node and the command line read them.

use guppy_config::{
    DEFAULT_NODE_NAME, ParamMap, ParamMapExt, ParamValue, ReadWarning, Vehicle, load_params_file,
    node_params, pwm_params,
};
use guppy_control::params::ChassisControllerParams;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};

use crate::errors;

/// Validated chassis controller parameters (a params file's `ros__parameters`).
#[pyclass(module = "guppy_control", frozen)]
pub struct Params {
    pub(crate) inner: ChassisControllerParams,
    /// Every parameter given (the node's own too: the scenarios' watchdogs come from them).
    pub(crate) map: ParamMap,
    /// Where they came from, in the command line's words (`guppy analyze` names it).
    pub(crate) source: String,
    warnings: Vec<String>,
}

impl Params {
    fn new(
        inner: ChassisControllerParams,
        map: ParamMap,
        source: String,
        warnings: Vec<ReadWarning>,
    ) -> Self {
        // The node's own and the PWM output's parameters share the file; they are not
        // unknown to the node, so not warned about (as `guppy check` does).
        let warnings = pwm_params::without_pwm_parameters(warnings)
            .into_iter()
            .filter(|w| {
                !matches!(w, ReadWarning::UnknownParameter { name, .. }
                    if node_params::node_spec(name).is_some())
            })
            .map(|w| w.to_string())
            .collect();
        Self {
            inner,
            map,
            source,
            warnings,
        }
    }
}

#[pymethods]
impl Params {
    /// Reads and validates a ROS 2 params YAML file for node `node_name`.
    ///
    /// Raises ParamsFileError (unreadable, not YAML, no entry for the node) or ParamsError (a
    /// parameter breaks a rule).
    #[staticmethod]
    #[pyo3(signature = (path, node_name = DEFAULT_NODE_NAME))]
    fn from_file(path: std::path::PathBuf, node_name: &str) -> PyResult<Self> {
        let loaded = load_params_file(&path, node_name).map_err(|e| errors::from_config(&e))?;
        let source = format!("params file {}", path.display());
        Ok(Self::new(
            loaded.params,
            loaded.map,
            source,
            loaded.warnings,
        ))
    }

    /// Validates a dict of parameters as under `ros__parameters` (nested dicts flatten to
    /// dotted names; lists become arrays; int where a double is expected is accepted).
    #[staticmethod]
    fn from_dict(parameters: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut map = ParamMap::new();
        add_dict(&mut map, "", parameters)?;
        let (params, warnings) =
            ChassisControllerParams::from_param_map(&map).map_err(|e| errors::from_read(&e))?;
        Ok(Self::new(
            params,
            map,
            "the params given".to_owned(),
            warnings,
        ))
    }

    /// The parameters of a built-in vehicle (`guppy`, `bluerov2_heavy`, ...).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        let vehicle = Vehicle::from_name(name).ok_or_else(|| {
            errors::input(
                "name",
                name,
                &format!("a built-in vehicle: {}", Vehicle::names()),
            )
        })?;
        let loaded = vehicle.params().map_err(|e| errors::from_config(&e))?;
        let source = format!(
            "the built-in {} params ({})",
            vehicle.name(),
            vehicle.params_file_name()
        );
        Ok(Self::new(
            loaded.params,
            loaded.map,
            source,
            loaded.warnings,
        ))
    }

    /// What is accepted but suspicious (unknown names, unreachable wrench directions).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// Number of motors N.
    #[getter]
    fn motor_count(&self) -> usize {
        self.inner.motor_count()
    }

    /// Supply voltage of the T200 curve (V).
    #[getter]
    fn supply_voltage(&self) -> f64 {
        self.inner.supply_voltage
    }

    /// Controller period (s).
    #[getter]
    fn dt(&self) -> f64 {
        f64::from(self.inner.dt_us) * 1e-6
    }

    /// The motors held at 0 N (0-based indices).
    #[getter]
    fn disabled_motors(&self) -> Vec<usize> {
        self.inner.disabled_motors.clone()
    }

    /// The motor coefficient matrix A, (6, N): column j is the body wrench (N, N m, FLU) of
    /// 1 N on motor j.
    #[getter]
    fn motor_coefficients<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = &self.inner.motor_coefficients;
        let rows: Vec<Vec<f64>> = (0..6).map(|r| a.row(r).iter().copied().collect()).collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// The allocation's axis weight matrix W, (6, 6).
    #[getter]
    fn axis_weight_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = &self.inner.axis_weight_matrix;
        let rows: Vec<Vec<f64>> = (0..6).map(|r| w.row(r).iter().copied().collect()).collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// The allocation's thrust regularisation lambda (the objective is
    /// (A x - s)' W (A x - s) + lambda |x|^2).
    #[getter]
    fn thrust_regularization(&self) -> f64 {
        self.inner.thrust_regularization
    }

    fn __repr__(&self) -> String {
        format!(
            "Params(motors={}, supply_voltage={} V, dt={} us)",
            self.inner.motor_count(),
            self.inner.supply_voltage,
            self.inner.dt_us
        )
    }
}

/// Adds every entry of `dict` to `map`, names prefixed with `prefix`.
fn add_dict(map: &mut ParamMap, prefix: &str, dict: &Bound<'_, PyDict>) -> PyResult<()> {
    for (key, value) in dict.iter() {
        let key: String = key.extract().map_err(|_| {
            errors::input(
                &format!("{prefix}<key>"),
                key.repr().map_or_else(|_| String::new(), |r| r.to_string()),
                "parameter names must be str",
            )
        })?;
        let name = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        if let Ok(nested) = value.cast::<PyDict>() {
            add_dict(map, &name, nested)?;
        } else {
            let converted = param_value(&name, &value)?;
            map.insert(name, converted);
        }
    }
    Ok(())
}

/// One scalar of a parameter value.
enum Scalar {
    Bool(bool),
    Integer(i64),
    Double(f64),
    Text(String),
}

fn scalar(name: &str, value: &Bound<'_, PyAny>) -> PyResult<Scalar> {
    if value.is_instance_of::<PyBool>() {
        return Ok(Scalar::Bool(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        return value
            .extract()
            .map(Scalar::Integer)
            .map_err(|_| errors::input(name, value, "an integer must fit in 64 bits"));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(Scalar::Text(value.extract()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(Scalar::Double(value.extract()?));
    }
    // numpy scalars: integers by __index__, floats by __float__.
    if let Ok(integer) = value.extract::<i64>() {
        return Ok(Scalar::Integer(integer));
    }
    value.extract().map(Scalar::Double).map_err(|_| {
        errors::input(
            name,
            value,
            "a parameter is a bool, int, float, str or a list of one of them",
        )
    })
}

fn param_value(name: &str, value: &Bound<'_, PyAny>) -> PyResult<ParamValue> {
    let is_list = !value.is_instance_of::<PyString>() && value.hasattr("__len__")?;
    if !is_list {
        return Ok(match scalar(name, value)? {
            Scalar::Bool(b) => b.into(),
            Scalar::Integer(i) => i.into(),
            Scalar::Double(d) => d.into(),
            Scalar::Text(s) => s.into(),
        });
    }
    let items = value
        .try_iter()?
        .map(|item| scalar(name, &item?))
        .collect::<PyResult<Vec<_>>>()?;
    list_value(name, value, items)
}

/// A list of one kind as its array type; integers and floats mixed as a double array.
fn list_value(name: &str, value: &Bound<'_, PyAny>, items: Vec<Scalar>) -> PyResult<ParamValue> {
    let mixed = || errors::input(name, value, "a list holds one kind: bools, numbers or strs");
    if items.is_empty() {
        return Err(errors::input(
            name,
            value,
            "a list parameter must not be empty",
        ));
    }
    match &items[0] {
        Scalar::Bool(_) => items
            .iter()
            .map(|s| {
                if let Scalar::Bool(b) = s {
                    Ok(*b)
                } else {
                    Err(mixed())
                }
            })
            .collect::<PyResult<Vec<bool>>>()
            .map(ParamValue::from),
        Scalar::Text(_) => items
            .into_iter()
            .map(|s| {
                if let Scalar::Text(t) = s {
                    Ok(t)
                } else {
                    Err(mixed())
                }
            })
            .collect::<PyResult<Vec<String>>>()
            .map(ParamValue::from),
        Scalar::Integer(_) | Scalar::Double(_) => {
            if items.iter().all(|s| matches!(s, Scalar::Integer(_))) {
                return Ok(items
                    .iter()
                    .map(|s| if let Scalar::Integer(i) = s { *i } else { 0 })
                    .collect::<Vec<i64>>()
                    .into());
            }
            items
                .iter()
                .map(|s| match s {
                    Scalar::Integer(i) => Ok(*i as f64),
                    Scalar::Double(d) => Ok(*d),
                    _ => Err(mixed()),
                })
                .collect::<PyResult<Vec<f64>>>()
                .map(ParamValue::from)
        }
    }
}
