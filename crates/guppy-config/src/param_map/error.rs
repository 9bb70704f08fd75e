//! Why a parameter map could not be read ([`ParamReadError`]) and what in it looks wrong but is
//! accepted ([`ReadWarning`]). Errors and warnings about the values themselves are the control
//! crate's [`ParamError`] and [`ParamWarning`], carried through unchanged.

use std::fmt;

use guppy_control::params::{ParamError, ParamWarning};

/// A parameter map that cannot be read into valid parameters. Every message names the
/// parameter, the offending value and the rule it breaks.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamReadError {
    /// A required parameter is not set.
    #[error("{name} is missing: it is required ({meaning})")]
    Missing {
        /// Parameter name.
        name: &'static str,
        /// What the parameter holds.
        meaning: &'static str,
    },

    /// Neither `motor_positions` nor `motor_coefficients` is set.
    #[error(
        "neither motor_positions nor motor_coefficients is set: exactly one is required \
         (motor_positions: 5 x N, x, y, z, phi, theta per motor; \
         motor_coefficients: 6 x N row-major, one row per axis Fx, Fy, Fz, Tx, Ty, Tz)"
    )]
    MissingGeometry,

    /// Both `motor_positions` and `motor_coefficients` are set.
    #[error(
        "both motor_positions and motor_coefficients are set: give exactly one \
         (the coefficients are computed from the positions)"
    )]
    ConflictingGeometry,

    /// A parameter has the wrong type.
    #[error("{name} = {value} has type {found}: expected {expected}")]
    WrongType {
        /// Parameter name.
        name: String,
        /// The value given, rendered as in YAML.
        value: String,
        /// ROS 2 type name of the value given.
        found: &'static str,
        /// The type expected, in words.
        expected: &'static str,
    },

    /// The values were read but break a rule of the parameters (a length, a range, a sign).
    #[error(transparent)]
    Invalid(#[from] ParamError),
}

/// What kind of [`ParamReadError`]: what callers branch on (every kind is the input's fault).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParamReadErrorKind {
    /// A required parameter is not set.
    Missing,
    /// The motor geometry is missing or given twice.
    Geometry,
    /// A parameter has the wrong type.
    WrongType,
    /// A value breaks a rule of the parameters.
    Invalid,
}

impl ParamReadErrorKind {
    /// Whether the caller's input is at fault: always (the parameters given).
    pub fn is_input(self) -> bool {
        true
    }
}

impl ParamReadError {
    /// Its kind.
    pub fn kind(&self) -> ParamReadErrorKind {
        match self {
            Self::Missing { .. } => ParamReadErrorKind::Missing,
            Self::MissingGeometry | Self::ConflictingGeometry => ParamReadErrorKind::Geometry,
            Self::WrongType { .. } => ParamReadErrorKind::WrongType,
            Self::Invalid(_) => ParamReadErrorKind::Invalid,
        }
    }
}

/// Something accepted but probably wrong. Returned, not logged: the caller decides.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ReadWarning {
    /// A parameter name the controller does not know; it is ignored.
    UnknownParameter {
        /// The name given.
        name: String,
        /// The known name closest to it, when it looks like a typo.
        did_you_mean: Option<&'static str>,
    },

    /// A warning about the parameters' values (see [`ParamWarning`]).
    Params(ParamWarning),
}

impl From<ParamWarning> for ReadWarning {
    fn from(warning: ParamWarning) -> Self {
        Self::Params(warning)
    }
}

impl ReadWarning {
    /// The parameters' warning, when this is one (not an unknown name).
    pub fn params(&self) -> Option<&ParamWarning> {
        match self {
            Self::Params(warning) => Some(warning),
            Self::UnknownParameter { .. } => None,
        }
    }
}

impl fmt::Display for ReadWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownParameter { name, did_you_mean } => {
                write!(f, "unknown parameter {name} is ignored")?;
                if let Some(known) = did_you_mean {
                    write!(f, " (did you mean {known}?)")?;
                }
                Ok(())
            }
            Self::Params(warning) => warning.fmt(f),
        }
    }
}
