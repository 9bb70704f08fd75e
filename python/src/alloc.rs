//! `guppy_control.Allocator`: guppy-control's exact box-QP thrust allocator, warm-started from
//! one solve to the next as the controller and `guppy alloc` run it.

use guppy_control::allocation::{
    Allocation as RustAllocation, AllocationStatus, Allocator as RustAllocator,
};
use nalgebra::Vector6;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors;
use crate::params::Params;

/// The status names `guppy alloc --format json` prints.
pub fn status_name(status: AllocationStatus) -> &'static str {
    match status {
        AllocationStatus::Optimal => "optimal",
        AllocationStatus::MaxIterations => "max_iterations",
        AllocationStatus::NumericalError => "numerical_error",
        AllocationStatus::InvalidInput => "invalid_input",
        AllocationStatus::Idle => "idle",
    }
}

/// The thrust allocator of a parameter set, as the controller runs it (disabled motors held
/// at 0 N). Wrenches are body FLU: Fx, Fy, Fz (N), Tx, Ty, Tz (N m).
#[pyclass(module = "guppy_control")]
pub struct Allocator {
    inner: RustAllocator,
}

/// One allocation. Arrays are built when read.
#[pyclass(module = "guppy_control", frozen)]
pub struct Allocation {
    inner: RustAllocation,
}

/// Allocations of n wrenches solved in order: arrays with one row per wrench.
#[pyclass(module = "guppy_control", frozen, get_all)]
pub struct Allocations {
    /// Motor thrusts, (n, N), N.
    thrust: Py<PyArray2<f64>>,
    /// Wrenches the thrusts produce, (n, 6), N and N m, body FLU.
    achieved: Py<PyArray2<f64>>,
    /// Desired minus achieved, (n, 6), N and N m, body FLU.
    residual: Py<PyArray2<f64>>,
    /// Whether each motor ended on its lower or upper bound, (n, N) bool.
    saturated: Py<PyArray2<bool>>,
    /// Active-set subproblems solved per wrench, (n,).
    iterations: Py<PyArray1<u32>>,
    /// How each solve ended (`optimal`, `max_iterations`, ...), n strs.
    status: Vec<&'static str>,
}

/// A wrench from a 6-vector (a numpy float64 array or any sequence of 6 numbers).
fn wrench_arg(wrench: &Bound<'_, PyAny>) -> PyResult<Vector6<f64>> {
    if let Ok(array) = wrench.extract::<PyReadonlyArray1<'_, f64>>()
        && let Ok(slice) = array.as_slice()
        && slice.len() == 6
    {
        return Ok(Vector6::from_column_slice(slice));
    }
    wrench
        .extract::<[f64; 6]>()
        .map(Vector6::from)
        .map_err(|_| {
            errors::input(
                "wrench",
                wrench,
                "6 numbers: Fx, Fy, Fz (N), Tx, Ty, Tz (N m), body FLU",
            )
        })
}

fn saturated_mask(allocation: &RustAllocation) -> Vec<bool> {
    let mut mask = vec![false; allocation.thrust().len()];
    for motor in allocation.saturated() {
        mask[motor] = true;
    }
    mask
}

#[pymethods]
impl Allocator {
    /// The allocator of `params` (raises AllocationError if the problem cannot be built).
    #[new]
    fn new(params: &Params) -> PyResult<Self> {
        RustAllocator::from_params_as_run(&params.inner)
            .map(|inner| Self { inner })
            .map_err(|e| errors::from_allocation(&e))
    }

    /// Allocates one wrench (body FLU: Fx, Fy, Fz in N, Tx, Ty, Tz in N m), warm-started
    /// from the previous solve. A non-finite entry gives status `invalid_input` and zero
    /// thrust clamped into the bounds.
    fn solve(&mut self, wrench: &Bound<'_, PyAny>) -> PyResult<Allocation> {
        let wrench = wrench_arg(wrench)?;
        Ok(Allocation {
            inner: self.inner.solve(&wrench),
        })
    }

    /// Allocates the rows of an (n, 6) array in order, each warm-started from the one before
    /// (as `guppy alloc` reads its lines). The GIL is released while solving.
    fn solve_many<'py>(
        &mut self,
        py: Python<'py>,
        wrenches: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Allocations> {
        let view = wrenches.as_array();
        if view.ncols() != 6 {
            return Err(errors::input(
                "wrenches",
                format!("an array of shape ({}, {})", view.nrows(), view.ncols()),
                "shape (n, 6): one wrench Fx, Fy, Fz, Tx, Ty, Tz per row",
            ));
        }
        let rows: Vec<Vector6<f64>> = view
            .rows()
            .into_iter()
            .map(|row| Vector6::from_iterator(row.iter().copied()))
            .collect();
        let inner = &mut self.inner;
        let columns = py.detach(|| {
            let mut columns = Columns::with_capacity(rows.len(), inner.motor_count());
            for wrench in &rows {
                columns.push(&inner.solve(wrench));
            }
            columns
        });
        columns.into_py(py, rows.len(), self.inner.motor_count())
    }

    /// Forgets the previous solve's active set: the next solve starts cold.
    fn reset_warm_start(&mut self) {
        self.inner.reset_warm_start();
    }

    /// Number of motors N.
    #[getter]
    fn motor_count(&self) -> usize {
        self.inner.motor_count()
    }

    /// Lower thrust bounds (N), disabled motors at 0.
    #[getter]
    fn lower_bounds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.lower_bounds())
    }

    /// Upper thrust bounds (N), disabled motors at 0.
    #[getter]
    fn upper_bounds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.upper_bounds())
    }
}

/// An (rows, cols) numpy array from row-major `flat`.
fn matrix<'py, T: numpy::Element>(
    py: Python<'py>,
    flat: Vec<T>,
    rows: usize,
    cols: usize,
) -> PyResult<Py<PyArray2<T>>> {
    Ok(PyArray1::from_vec(py, flat).reshape([rows, cols])?.unbind())
}

/// The allocations of a batch, written straight into row-major columns (no per-row
/// allocation, so the batch costs little more than its solves).
struct Columns {
    thrust: Vec<f64>,
    achieved: Vec<f64>,
    residual: Vec<f64>,
    saturated: Vec<bool>,
    iterations: Vec<u32>,
    status: Vec<&'static str>,
}

impl Columns {
    fn with_capacity(rows: usize, motors: usize) -> Self {
        Self {
            thrust: Vec::with_capacity(rows * motors),
            achieved: Vec::with_capacity(rows * 6),
            residual: Vec::with_capacity(rows * 6),
            saturated: Vec::with_capacity(rows * motors),
            iterations: Vec::with_capacity(rows),
            status: Vec::with_capacity(rows),
        }
    }

    fn push(&mut self, allocation: &RustAllocation) {
        let start = self.saturated.len();
        self.thrust.extend_from_slice(allocation.thrust());
        self.achieved
            .extend_from_slice(allocation.achieved.as_slice());
        self.residual
            .extend_from_slice(allocation.residual.as_slice());
        self.saturated
            .resize(start + allocation.thrust().len(), false);
        for motor in allocation.saturated() {
            self.saturated[start + motor] = true;
        }
        self.iterations.push(allocation.iterations);
        self.status.push(status_name(allocation.status));
    }

    fn into_py(self, py: Python<'_>, rows: usize, motors: usize) -> PyResult<Allocations> {
        Ok(Allocations {
            thrust: matrix(py, self.thrust, rows, motors)?,
            achieved: matrix(py, self.achieved, rows, 6)?,
            residual: matrix(py, self.residual, rows, 6)?,
            saturated: matrix(py, self.saturated, rows, motors)?,
            iterations: PyArray1::from_vec(py, self.iterations).unbind(),
            status: self.status,
        })
    }
}

#[pymethods]
impl Allocation {
    /// Motor thrusts (N), one per motor in the coefficient matrix's column order.
    #[getter]
    fn thrust<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.thrust())
    }

    /// The wrench the thrusts produce, A x (N, N m, body FLU).
    #[getter]
    fn achieved<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.achieved.as_slice())
    }

    /// Desired minus achieved wrench (N, N m, body FLU).
    #[getter]
    fn residual<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.residual.as_slice())
    }

    /// Whether each motor ended on its lower or upper bound (bool per motor; a disabled
    /// motor fixed at 0 N is not saturated).
    #[getter]
    fn saturated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, saturated_mask(&self.inner))
    }

    /// Active-set subproblems solved (1 when nothing saturates).
    #[getter]
    fn iterations(&self) -> u32 {
        self.inner.iterations
    }

    /// How the solve ended: `optimal`, `max_iterations`, `numerical_error`,
    /// `invalid_input` or `idle`.
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.inner.status)
    }

    fn __repr__(&self) -> String {
        format!(
            "Allocation(thrust={:?}, status={})",
            self.inner.thrust(),
            status_name(self.inner.status)
        )
    }
}
