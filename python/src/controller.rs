//! `guppy_control.Controller`: guppy-control's chassis controller, one tick per call, every
//! term returned as `guppy replay` prints it.

use guppy_config::replay::HOLD_NORM_TOLERANCE;
use guppy_control::controller::{ChassisController, ControllerError, Inputs, Odometry, Outputs};
use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::errors;
use crate::params::Params;

/// The chassis controller of a parameter set: velocity PIDs, drag, restoring and
/// acceleration feed-forward, station keeping, allocation, thrust to throttle.
#[pyclass(module = "guppy_control")]
pub struct Controller {
    inner: ChassisController,
}

/// Everything one tick produced. Wrench terms in N and N m, body FLU.
#[pyclass(module = "guppy_control", frozen, get_all)]
pub struct Tick {
    /// Velocity reference each axis followed (m/s, rad/s, body FLU), (6,).
    reference: Py<PyArray1<f64>>,
    /// Velocity PID term, (6,).
    velocity: Py<PyArray1<f64>>,
    /// Drag feed-forward term, (6,).
    drag: Py<PyArray1<f64>>,
    /// Restoring-force compensation term, (6,).
    restoring: Py<PyArray1<f64>>,
    /// Acceleration feed-forward term, (6,).
    acceleration: Py<PyArray1<f64>>,
    /// Station-keeping term, (6,).
    hold: Py<PyArray1<f64>>,
    /// The desired wrench: the sum of the terms, (6,).
    wrench: Py<PyArray1<f64>>,
    /// Motor thrusts (N), (N,).
    thrust: Py<PyArray1<f64>>,
    /// Motor throttles in [-1, 1], (N,).
    throttle: Py<PyArray1<f64>>,
    /// The wrench the thrusts produce, (6,).
    achieved: Py<PyArray1<f64>>,
    /// Whether each motor is on a bound, (N,) bool.
    saturated: Py<PyArray1<bool>>,
    /// Which axes hold pose, (6,) bool.
    locked: Py<PyArray1<bool>>,
    /// Pose error on the holding axes, body axes (m, rad), (6,).
    hold_error: Py<PyArray1<f64>>,
    /// Why this tick gave zero thrust (an input rejected), or None.
    fault: Option<String>,
    /// Whether the controller drove the thrusters (enabled and no fault).
    active: bool,
    /// The allocation's status (`optimal`, ..., `idle`).
    status: &'static str,
}

fn vector<'py>(py: Python<'py>, v: &Vector6<f64>) -> Py<PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice()).unbind()
}

fn tick_of(py: Python<'_>, o: &Outputs) -> Tick {
    let mut saturated = vec![false; o.thrust().len()];
    for motor in o.allocation.saturated() {
        saturated[motor] = true;
    }
    Tick {
        reference: vector(py, &o.reference),
        velocity: vector(py, &o.velocity),
        drag: vector(py, &o.drag),
        restoring: vector(py, &o.restoring),
        acceleration: vector(py, &o.acceleration),
        hold: vector(py, &o.hold),
        wrench: vector(py, &o.wrench),
        thrust: PyArray1::from_slice(py, o.thrust()).unbind(),
        throttle: PyArray1::from_slice(py, o.throttle()).unbind(),
        achieved: vector(py, &o.allocation.achieved),
        saturated: PyArray1::from_vec(py, saturated).unbind(),
        locked: PyArray1::from_slice(py, &o.locked).unbind(),
        hold_error: vector(py, &o.hold_error),
        fault: o.fault.map(|f| f.to_string()),
        active: o.active,
        status: crate::alloc::status_name(o.allocation.status),
    }
}

/// ROS (x, y, z, w) to nalgebra's quaternion.
fn quaternion([x, y, z, w]: [f64; 4]) -> Quaternion<f64> {
    Quaternion::new(w, x, y, z)
}

/// A `SetHoldPose` request: type 0..3, position (m, odometry frame ENU), orientation (x, y,
/// z, w), with the norm tolerance `guppy replay` applies.
fn hold_command(kind: u8, position: [f64; 3], orientation: [f64; 4]) -> PyResult<HoldCommand> {
    let kind = HoldType::from_u8(kind).ok_or_else(|| {
        errors::input(
            "hold type",
            kind,
            "0 (reset), 1 (global), 2 (local) or 3 (relative)",
        )
    })?;
    let q = quaternion(orientation);
    let norm = q.norm();
    if !(norm.is_finite() && (norm - 1.0).abs() <= HOLD_NORM_TOLERANCE) {
        return Err(errors::input(
            "hold orientation",
            format!("{norm:?}"),
            &format!("its norm must be within {HOLD_NORM_TOLERANCE} of 1"),
        ));
    }
    Ok(HoldCommand {
        kind,
        pose: Pose {
            position: Vector3::from(position),
            orientation: UnitQuaternion::new_normalize(q),
        },
    })
}

fn controller_error(error: &ControllerError) -> PyErr {
    match error {
        ControllerError::Allocation(e) => errors::from_allocation(e),
        ControllerError::Thruster(e) => errors::from_thruster(e),
        ControllerError::MotorIndex { index, count } => errors::raise::<errors::ParamsError>(
            error.to_string(),
            errors::Fields {
                parameter: Some("disabled_motors".to_owned()),
                value: Some(index.to_string()),
                rule: Some(format!("a motor index below {count}")),
            },
        ),
        _ => errors::raise::<errors::Error>(error.to_string(), errors::Fields::default()),
    }
}

#[pymethods]
impl Controller {
    /// The controller of `params`.
    #[new]
    fn new(params: &Params) -> PyResult<Self> {
        ChassisController::new(&params.inner)
            .map(|inner| Self { inner })
            .map_err(|e| controller_error(&e))
    }

    /// One control tick of `dt` seconds. `cmd_vel` and `twist`: body FLU (m/s, rad/s);
    /// `position` (m) and `orientation` (x, y, z, w) in the odometry frame (ENU);
    /// `hold`: an optional `(type, position, orientation)` SetHoldPose request applied at
    /// this tick. An input the controller rejects is a `fault`, not an exception.
    #[pyo3(signature = (dt, cmd_vel, position, orientation, twist, enabled = true, hold = None))]
    #[allow(clippy::too_many_arguments)]
    fn tick(
        &mut self,
        py: Python<'_>,
        dt: f64,
        cmd_vel: [f64; 6],
        position: [f64; 3],
        orientation: [f64; 4],
        twist: [f64; 6],
        enabled: bool,
        hold: Option<(u8, [f64; 3], [f64; 4])>,
    ) -> PyResult<Tick> {
        let hold_command = hold
            .map(|(kind, position, orientation)| hold_command(kind, position, orientation))
            .transpose()?;
        let inputs = Inputs {
            command: Vector6::from(cmd_vel),
            odometry: Odometry {
                position: Vector3::from(position),
                orientation: quaternion(orientation),
                twist: Vector6::from(twist),
            },
            enabled,
            hold_command,
        };
        let outputs = self.inner.tick(&inputs, dt);
        Ok(tick_of(py, &outputs))
    }

    /// Number of motors N.
    #[getter]
    fn motor_count(&self) -> usize {
        self.inner.motor_count()
    }
}
