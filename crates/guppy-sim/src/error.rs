//! [`SimError`]: why a simulation could not be set up or continued.

use guppy_config::ConfigError;
use guppy_control::thruster::ThrusterError;

/// Everything that can go wrong in guppy-sim. Configuration errors name the parameter, the value
/// and the rule it broke; run-time errors name the simulated time.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The simulated-vehicle file could not be read or parsed.
    #[error(transparent)]
    Config(#[from] ConfigError),

    /// A required parameter is missing.
    #[error("{source_name}: parameter {name} is required ({what})")]
    MissingParameter {
        /// File or source name.
        source_name: String,
        /// Parameter name.
        name: &'static str,
        /// What it is, with its unit.
        what: &'static str,
    },

    /// A parameter has the wrong ROS 2 type or list length.
    #[error("{source_name}: parameter {name} = {value}: expected {expected}")]
    ParameterType {
        /// File or source name.
        source_name: String,
        /// Parameter name.
        name: String,
        /// The value as given.
        value: String,
        /// What was expected (type and length).
        expected: String,
    },

    /// A parameter value breaks a rule.
    #[error("{name} = {value}: {rule}")]
    InvalidParameter {
        /// Parameter (or model field) name.
        name: String,
        /// The value as given.
        value: String,
        /// The rule it broke.
        rule: String,
    },

    /// The T200 curve could not be built for the simulated supply voltage.
    #[error("thrusters.supply_voltage_v: {0}")]
    Thruster(#[from] ThrusterError),

    /// An input slice has the wrong number of motors.
    #[error("{what}: {found} values given, the vehicle has {expected} motors")]
    MotorCount {
        /// Which input.
        what: &'static str,
        /// Motors of the vehicle.
        expected: usize,
        /// Values given.
        found: usize,
    },

    /// A motor index beyond the vehicle's motors.
    #[error("motor {motor} does not exist: the vehicle has {count} motors (0 to {})", count.saturating_sub(1))]
    NoSuchMotor {
        /// The index given.
        motor: usize,
        /// Motors of the vehicle.
        count: usize,
    },

    /// A non-finite input (NaN or infinite throttle, force, time).
    #[error("{what} is not finite ({value})")]
    NonFiniteInput {
        /// Which input.
        what: String,
        /// The value.
        value: f64,
    },

    /// The integration produced a non-finite state; the state was left as it was before the
    /// step (not propagated).
    #[error(
        "the simulation became non-finite at t = {time_s} s ({what}); the state before this \
         step was kept"
    )]
    NonFiniteState {
        /// Simulated time at the start of the failed step (s).
        time_s: f64,
        /// Which part of the state went non-finite.
        what: &'static str,
    },

    /// A line of an open-loop input CSV is unusable.
    #[error("line {line}: {reason}")]
    OpenLoopInput {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
}

/// What kind of [`SimError`]: what callers branch on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SimErrorKind {
    /// The simulated-vehicle file could not be read or parsed.
    Config(guppy_config::ConfigErrorKind),
    /// A parameter is missing, of the wrong type or breaks a rule (the thruster curve's
    /// supply voltage included).
    Parameter,
    /// A run-time input (a motor count or index, a non-finite value, an open-loop line).
    Input,
    /// The integration produced a non-finite state.
    NonFiniteState,
}

impl SimErrorKind {
    /// Whether the caller's input (a file, a parameter, an input line or value) is at fault,
    /// rather than the simulation itself (a non-finite state).
    pub fn is_input(self) -> bool {
        self != Self::NonFiniteState
    }
}

impl SimError {
    /// Its kind.
    pub fn kind(&self) -> SimErrorKind {
        match self {
            Self::Config(e) => SimErrorKind::Config(e.kind()),
            Self::MissingParameter { .. }
            | Self::ParameterType { .. }
            | Self::InvalidParameter { .. }
            | Self::Thruster(_) => SimErrorKind::Parameter,
            Self::MotorCount { .. }
            | Self::NoSuchMotor { .. }
            | Self::NonFiniteInput { .. }
            | Self::OpenLoopInput { .. } => SimErrorKind::Input,
            Self::NonFiniteState { .. } => SimErrorKind::NonFiniteState,
        }
    }
}
