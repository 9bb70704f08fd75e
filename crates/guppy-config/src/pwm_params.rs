//! The PCA9685 output's settings (guppy-pwm's [`PWM`] table) read from a params file's
//! parameter map, as the node's are ([`crate::node_params`]): the node, `guppy pwm` and
//! `guppy check` all read them here.

use std::path::Path;

use guppy_pwm::params::{PWM, PwmParams};
use guppy_pwm::{PwmConfig, PwmError};

use crate::{ParamMap, ParamReadError, ReadWarning};

/// Why the PWM settings of a params file could not be used (the input's fault, every one).
#[derive(Debug, thiserror::Error)]
pub enum PwmParamsError {
    /// The file could not be read, or its controller parameters are invalid.
    #[error(transparent)]
    File(#[from] crate::ConfigError),
    /// A PWM parameter has the wrong type or breaks its rule.
    #[error("{source_name}")]
    Param {
        /// The file.
        source_name: String,
        /// What is wrong.
        #[source]
        error: ParamReadError,
    },
    /// The settings do not fit the motors (more than 16, a channel list of another length).
    #[error("{source_name}")]
    Pwm {
        /// The file.
        source_name: String,
        /// What is wrong.
        #[source]
        error: PwmError,
    },
}

impl PwmParamsError {
    /// Whether the input is at fault: always, but for a file that could not be read.
    #[must_use]
    pub fn is_input(&self) -> bool {
        match self {
            PwmParamsError::File(e) => e.kind().is_input(),
            PwmParamsError::Param { .. } | PwmParamsError::Pwm { .. } => true,
        }
    }
}

/// The PWM settings (guppy-pwm's [`PWM`] table) of node `node_name` in the params file at
/// `path`, for its controller's motors: the parameters read, checked, and made a
/// [`PwmConfig`].
pub fn load_pwm_params(
    path: &Path,
    node_name: &str,
) -> Result<(PwmParams, PwmConfig), PwmParamsError> {
    let loaded = crate::load_params_file(path, node_name)?;
    let source_name = path.display().to_string();
    pwm_settings(&loaded.map, loaded.params.motor_count(), &source_name)
}

/// The PWM settings in `map` (a params file's parameters, named `source_name` in errors) for
/// `motors` motors: read, checked, and made a [`PwmConfig`].
pub fn pwm_settings(
    map: &ParamMap,
    motors: usize,
    source_name: &str,
) -> Result<(PwmParams, PwmConfig), PwmParamsError> {
    let param_error = |error: ParamReadError| PwmParamsError::Param {
        source_name: source_name.to_owned(),
        error,
    };
    let mut params = PwmParams::default();
    for spec in PWM {
        crate::read_field(map, spec, motors, &mut params).map_err(param_error)?;
    }
    params
        .validate()
        .map_err(|e| param_error(ParamReadError::Invalid(e)))?;
    let config = params.config(motors).map_err(|error| PwmParamsError::Pwm {
        source_name: source_name.to_owned(),
        error,
    })?;
    Ok((params, config))
}

/// `warnings` without the unknown-parameter warnings for the PWM table's names (they are read
/// from the same block as the controller's).
#[must_use]
pub fn without_pwm_parameters(warnings: Vec<ReadWarning>) -> Vec<ReadWarning> {
    warnings
        .into_iter()
        .filter(|w| {
            !matches!(w, ReadWarning::UnknownParameter { name, .. }
                if PWM.iter().any(|s| s.name == name))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vehicle;

    /// Guppy's parameters with `extra` lines added to its `ros__parameters`.
    fn settings(extra: &str) -> Result<(PwmParams, PwmConfig), PwmParamsError> {
        let text = Vehicle::Guppy.params_text().replacen(
            "  ros__parameters:\n",
            &format!("  ros__parameters:\n{extra}"),
            1,
        );
        let map = crate::read_param_map(&text, crate::DEFAULT_NODE_NAME, "test.yaml")
            .expect("the built-in file");
        pwm_settings(&map, 8, "test.yaml")
    }

    #[test]
    fn the_params_files_pwm_settings_are_read() {
        let (params, config) = settings(
            "    thruster_output: pca9685\n    pwm_channels: [7, 6, 5, 4, 3, 2, 1, 0]\n    \
             pwm_reversed: [1, 6]\n    pwm_address: 65\n    pwm_frequency_hz: 100.0\n    \
             pwm_arming_s: 1.5\n",
        )
        .expect("valid settings");
        assert_eq!(params.address, 65);
        assert_eq!(config.motors.len(), 8);
        assert_eq!(config.motors[0].channel, 7);
        assert!(config.motors[1].reversed && config.motors[6].reversed);
        assert!(!config.motors[0].reversed);
        assert_eq!(config.frequency_hz, 100.0);
        assert_eq!(config.arming_s, 1.5);
    }

    #[test]
    fn bad_pwm_settings_name_the_parameter() {
        for (extra, name) in [
            (
                "    pwm_channels: [0, 1, 2, 3, 4, 5, 6, 6]\n",
                "pwm_channels",
            ),
            ("    pwm_channels: [0, 1, 2]\n", "pwm_channels"),
            (
                "    pwm_channels: [0, 1, 2, 3, 4, 5, 6, 16]\n",
                "pwm_channels",
            ),
            ("    pwm_max_us: 2600.0\n", "pwm_max_us"),
            (
                "    pwm_frequency_hz: 400.0\n    pwm_max_us: 2500.0\n",
                "pwm_frequency_hz",
            ),
            ("    pwm_reversed: [9]\n", "pwm_reversed"),
            ("    thruster_output: pwm\n", "thruster_output"),
        ] {
            let error = settings(extra).expect_err("refused");
            assert!(error.is_input(), "{extra}: {error}");
            let text = std::error::Error::source(&error)
                .map_or_else(|| error.to_string(), |cause| format!("{error}: {cause}"));
            assert!(text.contains(name), "{extra}: {text}");
        }
    }
}
