//! The Python exceptions: one `guppy_control.Error` base, a subclass per kind of Rust error,
//! each instance carrying the Rust error's fields as attributes (`parameter`, `value`, `rule`:
//! which parameter, which value, which rule; `None` where the error has no such field).

use guppy_config::{ConfigError, ParamReadError};
use guppy_control::allocation::AllocationError as RustAllocationError;
use guppy_control::params::ParamError;
use guppy_control::thruster::ThrusterError as RustThrusterError;
use pyo3::PyTypeInfo;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyType;

pyo3::create_exception!(
    guppy_control,
    Error,
    PyException,
    "Every error of guppy_control. Attributes: parameter, value, rule (str or None)."
);
pyo3::create_exception!(
    guppy_control,
    ParamsError,
    Error,
    "The parameters were read but break a rule (a length, a range, a sign, a type)."
);
pyo3::create_exception!(
    guppy_control,
    ParamsFileError,
    Error,
    "A params file that cannot be read or parsed (I/O, YAML, no entry for the node)."
);
pyo3::create_exception!(
    guppy_control,
    AllocationError,
    Error,
    "An allocation problem that cannot be built (bounds, motor count, non-finite data)."
);
pyo3::create_exception!(
    guppy_control,
    ThrusterError,
    Error,
    "A T200 curve that cannot be built (supply voltage outside the data)."
);
pyo3::create_exception!(
    guppy_control,
    SimulationError,
    Error,
    "A simulated vehicle that cannot be built or run (its file, a motor count, a non-finite state)."
);
pyo3::create_exception!(
    guppy_control,
    InputError,
    Error,
    "An argument from Python of the wrong shape or value (e.g. a wrench that is not 6 numbers)."
);

/// The fields every exception carries.
#[derive(Default)]
pub struct Fields {
    /// Parameter (or argument) name, with `[index]` for a list entry.
    pub parameter: Option<String>,
    /// The offending value, rendered as in the Rust error (floats round-trip).
    pub value: Option<String>,
    /// The rule it breaks.
    pub rule: Option<String>,
}

impl Fields {
    fn new(parameter: impl Into<String>, value: impl ToString, rule: impl Into<String>) -> Self {
        Self {
            parameter: Some(parameter.into()),
            value: Some(value.to_string()),
            rule: Some(rule.into()),
        }
    }
}

/// An exception of class `T` with `message` and `fields` set as attributes.
pub fn raise<T: PyTypeInfo>(message: String, fields: Fields) -> PyErr {
    Python::attach(|py| {
        let error = PyErr::from_type(T::type_object(py), message);
        let value = error.value(py);
        // Setting attributes on a fresh exception instance cannot fail but for memory.
        let _ = value.setattr("parameter", fields.parameter);
        let _ = value.setattr("value", fields.value);
        let _ = value.setattr("rule", fields.rule);
        error
    })
}

/// `name[index]` for a list entry, `name` otherwise.
fn indexed(name: &str, index: Option<usize>) -> String {
    index.map_or_else(|| name.to_owned(), |i| format!("{name}[{i}]"))
}

/// The fields of a parameter rule violation.
pub fn param_fields(error: &ParamError) -> Fields {
    let message = error.to_string();
    match error {
        ParamError::WrongLength {
            name,
            found,
            expected,
            layout,
        } => Fields::new(
            name.as_str(),
            found,
            format!("{expected} entries: {layout}"),
        ),
        ParamError::MotorCount { name, count } => Fields::new(*name, count, message),
        ParamError::NonFinite { name, index, value } => Fields::new(
            indexed(name, *index),
            format!("{value:?}"),
            "every number must be finite",
        ),
        ParamError::Invalid { name, value, rule } => Fields::new(*name, value, rule.as_str()),
        ParamError::Negative {
            name,
            index,
            value,
            rule,
        }
        | ParamError::OutOfLimits {
            name,
            index,
            value,
            rule,
        } => Fields::new(indexed(name, *index), format!("{value:?}"), rule.as_str()),
        ParamError::OutOfRange { name, value, rule } => Fields::new(*name, value, rule.as_str()),
        ParamError::BoundsCrossed { motor, lower, .. } => Fields::new(
            format!("motor_lower_bounds[{motor}]"),
            format!("{lower:?}"),
            message,
        ),
        ParamError::InconsistentGeometry { motor, found, .. } => Fields::new(
            format!("motor_coefficients[{motor}]"),
            format!("{found:?}"),
            message,
        ),
        ParamError::NotSymmetric { name, upper, .. } => {
            Fields::new(*name, format!("{upper:?}"), message)
        }
        ParamError::NotPositiveSemidefinite { name, smallest, .. } => {
            Fields::new(*name, format!("{smallest:?}"), message)
        }
        ParamError::HessianNotPositiveDefinite {
            thrust_regularization,
            ..
        } => Fields::new(
            "thrust_regularization",
            format!("{thrust_regularization:?}"),
            message,
        ),
        _ => Fields {
            rule: Some(message),
            ..Fields::default()
        },
    }
}

/// The fields of a parameter map that cannot be read.
pub fn read_fields(error: &ParamReadError) -> Fields {
    match error {
        ParamReadError::Missing { name, meaning } => Fields {
            parameter: Some((*name).to_owned()),
            value: None,
            rule: Some(format!("it is required ({meaning})")),
        },
        ParamReadError::WrongType {
            name,
            value,
            expected,
            ..
        } => Fields::new(name.as_str(), value, format!("expected {expected}")),
        ParamReadError::Invalid(error) => param_fields(error),
        other => Fields {
            parameter: Some("motor_positions".to_owned()),
            value: None,
            rule: Some(other.to_string()),
        },
    }
}

/// A parameter map that cannot be read, as a `ParamsError`.
pub fn from_read(error: &ParamReadError) -> PyErr {
    raise::<ParamsError>(error.to_string(), read_fields(error))
}

/// A params file that cannot be used: `ParamsError` when its parameters break a rule,
/// `ParamsFileError` otherwise.
pub fn from_config(error: &ConfigError) -> PyErr {
    match error {
        ConfigError::Params { error: inner, .. } => {
            raise::<ParamsError>(error.to_string(), read_fields(inner))
        }
        ConfigError::Read { path, .. } => raise::<ParamsFileError>(
            error.to_string(),
            Fields::new("path", path.display(), "the file must be readable"),
        ),
        _ => raise::<ParamsFileError>(
            error.to_string(),
            Fields {
                rule: Some(error.to_string()),
                ..Fields::default()
            },
        ),
    }
}

/// An allocator that cannot be built.
pub fn from_allocation(error: &RustAllocationError) -> PyErr {
    let message = error.to_string();
    let fields = match error {
        RustAllocationError::MotorCount { count } => {
            Fields::new("motor_count", count, message.clone())
        }
        RustAllocationError::BoundLength { which, found, .. } => {
            Fields::new(format!("{which} bounds"), found, message.clone())
        }
        RustAllocationError::InvalidBounds { motor, lower, .. } => Fields::new(
            format!("lower bounds[{motor}]"),
            format!("{lower:?}"),
            message.clone(),
        ),
        RustAllocationError::NotPositiveDefinite { regularization } => Fields::new(
            "thrust_regularization",
            format!("{regularization:?}"),
            message.clone(),
        ),
        _ => Fields {
            rule: Some(message.clone()),
            ..Fields::default()
        },
    };
    raise::<AllocationError>(message, fields)
}

/// A T200 curve that cannot be built.
pub fn from_thruster(error: &RustThrusterError) -> PyErr {
    let message = error.to_string();
    let fields = match error {
        RustThrusterError::VoltageOutOfRange { volts, min, max } => Fields::new(
            "supply_voltage",
            format!("{volts:?}"),
            format!("the T200 data cover {min} to {max} V"),
        ),
        _ => Fields {
            rule: Some(message.clone()),
            ..Fields::default()
        },
    };
    raise::<ThrusterError>(message, fields)
}

/// A simulator that cannot be built or run: its file's errors as from_config gives them,
/// the others a `SimulationError`.
pub fn from_sim(error: &guppy_sim::SimError) -> PyErr {
    use guppy_sim::SimError;
    let message = error.to_string();
    let fields = match error {
        SimError::Config(e) => return from_config(e),
        SimError::Thruster(e) => return from_thruster(e),
        SimError::MissingParameter { name, what, .. } => Fields {
            parameter: Some((*name).to_owned()),
            value: None,
            rule: Some(format!("it is required ({what})")),
        },
        SimError::ParameterType {
            name,
            value,
            expected,
            ..
        } => Fields::new(name.as_str(), value, format!("expected {expected}")),
        SimError::InvalidParameter { name, value, rule } => {
            Fields::new(name.as_str(), value, rule.as_str())
        }
        SimError::MotorCount {
            what,
            expected,
            found,
        } => Fields::new(*what, found, format!("{expected} values, one per motor")),
        SimError::NoSuchMotor { motor, count } => {
            Fields::new("motor", motor, format!("a motor index below {count}"))
        }
        SimError::NonFiniteInput { what, value } => {
            Fields::new(what.as_str(), format!("{value:?}"), "must be finite")
        }
        SimError::OpenLoopInput { line, reason } => {
            Fields::new(format!("line {line}"), line, reason.as_str())
        }
        _ => Fields {
            rule: Some(message.clone()),
            ..Fields::default()
        },
    };
    raise::<SimulationError>(message, fields)
}

/// A Python argument of the wrong shape or value.
pub fn input(parameter: &str, value: impl ToString, rule: &str) -> PyErr {
    let value = value.to_string();
    raise::<InputError>(
        format!("{parameter} = {value} is invalid: {rule}"),
        Fields::new(parameter, value, rule),
    )
}

/// Adds the exception classes to the module.
pub fn register(module: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = module.py();
    let classes: [(&str, Bound<'_, PyType>); 7] = [
        ("Error", py.get_type::<Error>()),
        ("ParamsError", py.get_type::<ParamsError>()),
        ("ParamsFileError", py.get_type::<ParamsFileError>()),
        ("AllocationError", py.get_type::<AllocationError>()),
        ("ThrusterError", py.get_type::<ThrusterError>()),
        ("SimulationError", py.get_type::<SimulationError>()),
        ("InputError", py.get_type::<InputError>()),
    ];
    for (name, class) in classes {
        module.add(name, class)?;
    }
    Ok(())
}
