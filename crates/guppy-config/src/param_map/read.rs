//! Typed reads from a [`ParamMap`], with type and length errors that name the parameter:
//! [`read_field`] reads any table entry ([`Spec`]) into its field, [`write_fields`] writes a
//! whole table back. Values are only shaped here (types, lengths, integer ranges);
//! [`guppy_control::params::ChassisControllerParams::validate`] judges them.

use guppy_control::params::spec::{Spec, Value};
use guppy_control::params::{ParamError, check_length};

use super::ParamReadError;

use super::{ParamMap, ParamValue};

const EXPECTED_DOUBLE: &str = "double (an integer is accepted)";
const EXPECTED_DOUBLE_LIST: &str = "list of doubles (integers are accepted)";
const EXPECTED_INTEGER: &str = "integer";

fn wrong_type(name: &str, value: &ParamValue, expected: &'static str) -> ParamReadError {
    ParamReadError::WrongType {
        name: name.to_owned(),
        value: value.to_string(),
        found: value.type_name(),
        expected,
    }
}

/// A list of doubles of any length, `None` when it is not set.
pub(crate) fn double_list(map: &ParamMap, name: &str) -> Result<Option<Vec<f64>>, ParamReadError> {
    match map.get(name) {
        None => Ok(None),
        Some(value) => value
            .as_f64_list()
            .map(Some)
            .ok_or_else(|| wrong_type(name, value, EXPECTED_DOUBLE_LIST)),
    }
}

/// A list of doubles that must have exactly `length` entries; `layout` explains why.
pub(crate) fn sized_list(
    map: &ParamMap,
    name: &str,
    length: usize,
    layout: &str,
) -> Result<Option<Vec<f64>>, ParamReadError> {
    let Some(values) = double_list(map, name)? else {
        return Ok(None);
    };
    check_length(name, values.len(), length, layout)?;
    Ok(Some(values))
}

/// A list of motor indices, each 0 to `motors - 1`; empty when not set.
pub(crate) fn motor_indices(
    map: &ParamMap,
    name: &'static str,
    motors: usize,
) -> Result<Vec<usize>, ParamReadError> {
    let Some(value) = map.get(name) else {
        return Ok(Vec::new());
    };
    let indices = value
        .as_i64_list()
        .ok_or_else(|| wrong_type(name, value, "list of integers (motor indices)"))?;
    indices
        .iter()
        .map(|&index| {
            usize::try_from(index)
                .ok()
                .filter(|&i| i < motors)
                .ok_or_else(|| ParamError::Invalid {
                    name,
                    value: index.to_string(),
                    rule: format!(
                        "a motor index must be 0 to {} (there are {motors} motors)",
                        motors - 1
                    ),
                })
        })
        .collect::<Result<_, ParamError>>()
        .map_err(ParamReadError::from)
}

const EXPECTED_STRING: &str = "string";

/// Reads parameter `spec` from `map` into its field of `params`; leaves the field alone when
/// the map does not set it (the field holds its default). `motors` sizes per-motor lists and
/// bounds motor indices. Errors name the parameter, the value and the rule.
pub fn read_field<S>(
    map: &ParamMap,
    spec: &Spec<S>,
    motors: usize,
    params: &mut S,
) -> Result<(), ParamReadError> {
    let name = spec.name;
    let Some(value) = map.get(name) else {
        return Ok(());
    };
    match &spec.value {
        Value::Real { set, .. } => set(
            params,
            value
                .as_f64()
                .ok_or_else(|| wrong_type(name, value, EXPECTED_DOUBLE))?,
        ),
        Value::Integer { set, min, max, .. } => {
            let integer = value
                .as_i64()
                .ok_or_else(|| wrong_type(name, value, EXPECTED_INTEGER))?;
            set(params, spec.check_integer(integer, *min, *max)?);
        }
        Value::Reals { set, length, .. } => {
            let list = value
                .as_f64_list()
                .ok_or_else(|| wrong_type(name, value, EXPECTED_DOUBLE_LIST))?;
            check_length(name, list.len(), length.entries(motors), length.layout())?;
            set(params, &list);
        }
        Value::Choice {
            set,
            choices,
            by_index,
            ..
        } => {
            let choice = match value {
                ParamValue::String(text) => text.clone(),
                ParamValue::Integer(index) if *by_index => usize::try_from(*index)
                    .ok()
                    .and_then(|i| choices.get(i))
                    .map_or_else(|| index.to_string(), |c| (*c).to_owned()),
                _ => return Err(wrong_type(name, value, EXPECTED_STRING)),
            };
            if !set(params, &choice) {
                return Err(invalid(spec, value).into());
            }
        }
        Value::Text { set, .. } => match value {
            ParamValue::String(text)
                if !text.trim().is_empty() && !text.trim().contains(char::is_whitespace) =>
            {
                set(params, text.trim().to_owned())
            }
            ParamValue::String(_) => return Err(invalid(spec, value).into()),
            _ => return Err(wrong_type(name, value, EXPECTED_STRING)),
        },
        Value::MotorIndices { set, .. } => set(params, motor_indices(map, name, motors)?),
    }
    Ok(())
}

/// The error for a value of the right type that is not acceptable (a name that is none of the
/// choices, an empty text): the parameter, the value and its rule.
fn invalid<S>(spec: &Spec<S>, value: &ParamValue) -> ParamError {
    ParamError::Invalid {
        name: spec.name,
        value: value.to_string(),
        rule: format!("must be {}: {}", spec.rule_text(), spec.why),
    }
}

/// Every parameter of `table` with its value in `params`, in the params-file layout.
pub fn write_fields<S>(table: &[Spec<S>], params: &S) -> ParamMap {
    let mut map = ParamMap::new();
    for spec in table {
        let value = match &spec.value {
            Value::Real { get, .. } => ParamValue::Double(get(params)),
            Value::Integer { get, .. } => ParamValue::Integer(get(params)),
            Value::Reals { get, .. } => match get(params) {
                Some(list) => ParamValue::DoubleArray(list),
                None => continue,
            },
            Value::Choice { get, .. } => ParamValue::String(get(params).to_owned()),
            Value::Text { get, .. } => ParamValue::String(get(params)),
            Value::MotorIndices { get, .. } => ParamValue::IntegerArray(
                get(params)
                    .into_iter()
                    .map(|m| i64::try_from(m).unwrap_or(i64::MAX))
                    .collect(),
            ),
        };
        map.insert(spec.name, value);
    }
    map
}
