//! `guppy_control.T200`: the Blue Robotics T200 curve at one supply voltage (guppy-control's
//! thruster module): thrust (N) <-> throttle in [-1, 1] <-> ESC pulse width (us), with
//! pulse = 1500 + 400 x throttle.

use guppy_control::thruster::{T200Curve, pwm_from_throttle};
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyFloat;

use crate::errors;

/// The T200's thrust curve at one supply voltage, from Blue Robotics' bollard data
/// (interpolated between the two nearest measured voltages, made monotone).
#[pyclass(module = "guppy_control", frozen)]
pub struct T200 {
    curve: T200Curve,
}

/// `f` applied to a float (giving a float) or elementwise to an array (giving an array of
/// the same shape).
fn map<'py>(
    value: &Bound<'py, PyAny>,
    name: &str,
    f: impl Fn(f64) -> f64,
) -> PyResult<Bound<'py, PyAny>> {
    let py = value.py();
    if let Ok(x) = value.extract::<f64>() {
        return Ok(PyFloat::new(py, f(x)).into_any());
    }
    let array: PyReadonlyArrayDyn<'py, f64> = value
        .extract()
        .map_err(|_| errors::input(name, value, "a float or an array of floats"))?;
    let mapped = array.as_array().mapv(f);
    Ok(PyArrayDyn::from_owned_array(py, mapped).into_any())
}

#[pymethods]
impl T200 {
    /// The curve at `volts` (V); raises ThrusterError outside the data's 10 to 20 V.
    #[new]
    fn new(volts: f64) -> PyResult<Self> {
        T200Curve::at_voltage(volts)
            .map(|curve| Self { curve })
            .map_err(|e| errors::from_thruster(&e))
    }

    /// Thrust (N) at a throttle in [-1, 1] (clamped; NaN is 0).
    fn thrust_from_throttle<'py>(
        &self,
        throttle: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        map(throttle, "throttle", |t| self.curve.thrust_from_throttle(t))
    }

    /// Throttle in [-1, 1] that produces `thrust` (N); 0 for zero or NaN thrust.
    fn throttle_from_thrust<'py>(&self, thrust: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        map(thrust, "thrust", |f| self.curve.throttle_from_thrust(f))
    }

    /// Thrust (N) at an ESC pulse width (us), clamped to the measured 1100 to 1900 us.
    fn thrust_from_pwm<'py>(&self, pulse_us: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        map(pulse_us, "pulse_us", |p| self.curve.thrust_from_pwm(p))
    }

    /// The pulse width (us) that produces `thrust` (N): 1500 for zero, outside the dead band
    /// for any other thrust, the end of the range beyond reach.
    fn pwm_from_thrust<'py>(&self, thrust: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        map(thrust, "thrust", |f| self.curve.pwm_from_thrust(f))
    }

    /// The supply voltage of this curve (V).
    #[getter]
    fn supply_voltage(&self) -> f64 {
        self.curve.supply_voltage()
    }

    /// Largest forward thrust (N), at full throttle.
    #[getter]
    fn max_forward(&self) -> f64 {
        self.curve.max_forward_n()
    }

    /// Largest reverse thrust (N, negative), at full reverse throttle.
    #[getter]
    fn max_reverse(&self) -> f64 {
        self.curve.max_reverse_n()
    }

    /// The measured zero-thrust interval of pulse widths (us), inclusive.
    #[getter]
    fn dead_band_us(&self) -> (f64, f64) {
        self.curve.dead_band_us()
    }

    fn __repr__(&self) -> String {
        format!("{:?}", self.curve)
    }
}

/// The board's pulse width (us) for a throttle: 1500 + 400 x throttle, throttle clamped to
/// [-1, 1] (NaN is 0).
#[pyfunction(name = "pwm_from_throttle")]
pub fn pwm_from_throttle_py<'py>(throttle: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    map(throttle, "throttle", pwm_from_throttle)
}
