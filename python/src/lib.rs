//! The `guppy_control` Python module (built by maturin from python/pyproject.toml): thin
//! wrappers over the library crates, no logic of its own. numpy arrays in and out; wrenches
//! are body FLU (Fx, Fy, Fz in N, Tx, Ty, Tz in N m); thrusts in N, one per motor in the
//! coefficient matrix's column order. docs/python.md lists the API.

mod alloc;
mod controller;
mod errors;
mod json;
mod lab;
mod params;
mod sim;
mod thruster;
mod tune;

use pyo3::prelude::*;

/// guppy-control's allocator, T200 curve and parameter validation from Python.
#[pymodule(name = "guppy_control")]
fn guppy_control_module(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(module)?;
    module.add_class::<params::Params>()?;
    module.add_class::<alloc::Allocator>()?;
    module.add_class::<alloc::Allocation>()?;
    module.add_class::<alloc::Allocations>()?;
    module.add_class::<thruster::T200>()?;
    module.add_class::<controller::Controller>()?;
    module.add_class::<controller::Tick>()?;
    module.add_function(wrap_pyfunction!(thruster::pwm_from_throttle_py, module)?)?;
    module.add_class::<sim::Simulator>()?;
    module.add_function(wrap_pyfunction!(sim::open_loop, module)?)?;
    module.add_function(wrap_pyfunction!(sim::run_scenarios, module)?)?;
    module.add_function(wrap_pyfunction!(sim::robust, module)?)?;
    module.add_function(wrap_pyfunction!(lab::analyze, module)?)?;
    module.add_function(wrap_pyfunction!(lab::identify, module)?)?;
    module.add_class::<tune::Tuning>()?;
    module.add_function(wrap_pyfunction!(tune::tune, module)?)?;
    Ok(())
}
