//! [`NodeError`]: every way the node can fail to start or run.

/// Why the node could not start or stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NodeError {
    /// A node parameter is invalid.
    #[error("{name} = {value} is invalid: {rule}")]
    Parameter {
        /// Parameter name.
        name: String,
        /// The value given.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// The params files could not be read or validated.
    #[error("{message}")]
    Config {
        /// What is wrong, naming the file and parameter.
        message: String,
    },
    /// A ROS environment variable is invalid.
    #[error("{name}={value} is invalid: {rule}")]
    Environment {
        /// Variable name.
        name: &'static str,
        /// Its value.
        value: String,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// The CAN interface could not be opened or configured.
    #[error("CAN interface {iface}: {message} (run with --no-can to drive no thrusters)")]
    Can {
        /// Interface name.
        iface: String,
        /// What went wrong.
        message: String,
    },
    /// The PCA9685 output's settings (`thruster_output`, `pwm_*`) are invalid.
    #[error(transparent)]
    PwmSettings(#[from] guppy_config::pwm_params::PwmParamsError),
    /// The PCA9685 could not be started (missing bus, no chip answering, bad settings).
    #[error("PCA9685 output (run with --no-can to drive no thrusters)")]
    Pwm(#[source] guppy_pwm::PwmError),
    /// DDS / ROS 2 set-up failed.
    #[error("ROS 2 / DDS: {0}")]
    Ros(String),
    /// The controller could not be built.
    #[error("controller: {0}")]
    Controller(#[from] guppy_control::controller::ControllerError),
    /// A thread could not be started or ended abnormally.
    #[error("{0}")]
    Thread(String),
    /// Nobody subscribed the topic in time (`guppy excite` without a running node).
    #[error(
        "no subscriber on {topic} within {waited_s} s: is the control_chassis node running on \
         this ROS_DOMAIN_ID?"
    )]
    NoSubscriber {
        /// The topic.
        topic: String,
        /// How long it waited (s).
        waited_s: f64,
    },
}

/// What kind of [`NodeError`]: what callers branch on (one kind per variant).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum NodeErrorKind {
    /// A node parameter is invalid.
    Parameter,
    /// The params files could not be read or validated.
    Config,
    /// A ROS environment variable is invalid.
    Environment,
    /// The CAN interface could not be opened or configured.
    Can,
    /// The PCA9685 output's settings are invalid.
    PwmSettings,
    /// The PCA9685 could not be started.
    Pwm,
    /// DDS / ROS 2 set-up failed.
    Ros,
    /// The controller could not be built.
    Controller,
    /// A thread could not be started or ended abnormally.
    Thread,
    /// Nobody subscribed a topic in time.
    NoSubscriber,
}

impl NodeErrorKind {
    /// Whether the user's input (arguments, files, environment, the CAN interface or the I2C
    /// bus and chip named) is at fault.
    pub fn is_input(self) -> bool {
        matches!(
            self,
            Self::Parameter
                | Self::Config
                | Self::Environment
                | Self::Can
                | Self::PwmSettings
                | Self::Pwm
        )
    }
}

impl NodeError {
    /// Its kind.
    pub fn kind(&self) -> NodeErrorKind {
        match self {
            Self::Parameter { .. } => NodeErrorKind::Parameter,
            Self::Config { .. } => NodeErrorKind::Config,
            Self::Environment { .. } => NodeErrorKind::Environment,
            Self::Can { .. } => NodeErrorKind::Can,
            Self::PwmSettings(_) => NodeErrorKind::PwmSettings,
            Self::Pwm(_) => NodeErrorKind::Pwm,
            Self::Ros(_) => NodeErrorKind::Ros,
            Self::Controller(_) => NodeErrorKind::Controller,
            Self::Thread(_) => NodeErrorKind::Thread,
            Self::NoSubscriber { .. } => NodeErrorKind::NoSubscriber,
        }
    }
}

/// A ROS 2 error as a [`NodeError`].
pub fn ros<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> NodeError + '_ {
    move |error| NodeError::Ros(format!("{what}: {error:?}"))
}
