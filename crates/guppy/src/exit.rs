//! The exit status of a failed command: 2 when the input (arguments, files, stdin) is at
//! fault, 1 for any other failure; a closed stdout pipe is a success ([`crate::output`]).

use std::process::ExitCode;

use crate::InputError;

/// The exit status for `error`: 2 if any error of its chain says the input is at fault.
pub fn status(error: &anyhow::Error) -> ExitCode {
    if error.chain().any(input_at_fault) {
        ExitCode::from(2)
    } else {
        ExitCode::FAILURE
    }
}

/// Whether this error (one cause of a chain) says the input is at fault (exit status 2): the
/// binary's own [`InputError`], an error that is always the input's (invalid parameters for
/// the controller or the allocator, a bad throttle line), or a library error whose kind says so.
fn input_at_fault(cause: &(dyn std::error::Error + 'static)) -> bool {
    if cause.is::<InputError>()
        || cause.is::<guppy_control::controller::ControllerError>()
        || cause.is::<guppy_control::allocation::AllocationError>()
        || cause.is::<guppy_drive::BadInput>()
        || cause.is::<guppy_drive::ThrottleLineError>()
        || cause.is::<guppy_bag::BagError>()
        || cause.is::<guppy_lab::identify::IdentifyError>()
        || cause.is::<guppy_lab::analyze::AnalyzeError>()
        || cause.is::<guppy_lab::robust::UncertaintyError>()
        || cause.is::<guppy_config::rewrite::RewriteError>()
    {
        return true;
    }
    kind_is_input(cause).unwrap_or(false)
}

/// What the kind of a library error says about the input, if `error` is one that has a kind.
fn kind_is_input(error: &(dyn std::error::Error + 'static)) -> Option<bool> {
    use guppy_config::{ConfigError, ParamReadError, lines::LineError, replay::ReplayError};
    if let Some(e) = error.downcast_ref::<ConfigError>() {
        return Some(e.kind().is_input());
    }
    if let Some(e) = error.downcast_ref::<ParamReadError>() {
        return Some(e.kind().is_input());
    }
    if let Some(e) = error.downcast_ref::<LineError>() {
        return Some(e.kind().is_input());
    }
    if let Some(e) = error.downcast_ref::<ReplayError>() {
        return Some(e.kind().is_input());
    }
    if let Some(e) = error.downcast_ref::<guppy_config::output_file::OutputFileError>() {
        return Some(e.is_input());
    }
    if let Some(e) = error.downcast_ref::<guppy_node::NodeError>() {
        return Some(e.kind().is_input());
    }
    if let Some(e) = error.downcast_ref::<guppy_sim_node::SimNodeError>() {
        return Some(e.kind().is_input());
    }
    if let Some(e) = error.downcast_ref::<guppy_sim::SimError>() {
        return Some(e.kind().is_input());
    }
    if let Some(e) = error.downcast_ref::<guppy_config::pwm_params::PwmParamsError>() {
        return Some(e.is_input());
    }
    if let Some(e) = error.downcast_ref::<guppy_pwm::PwmError>() {
        return Some(e.is_config_fault());
    }
    let can = error.downcast_ref::<guppy_can::CanError>()?;
    Some(can.kind() == guppy_can::ErrorKind::Config)
}

/// Whether `error` comes from writing to a closed pipe: the reader has what it wanted.
pub fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exit status 2 exactly when some error of the chain says the input is at fault.
    fn blames_input(error: anyhow::Error) -> bool {
        error.context("while testing").chain().any(input_at_fault)
    }

    #[test]
    fn exit_status_follows_the_library_error_kinds() {
        use guppy_config::lines::LineError;
        use guppy_config::replay::ReplayError;
        use guppy_sim::SimError;
        let read_failure = || std::io::Error::other("disk on fire");
        let bad_line = SimError::OpenLoopInput {
            line: 3,
            reason: "x".to_owned(),
        };
        let diverged = SimError::NonFiniteState {
            time_s: 1.0,
            what: "velocity",
        };
        assert!(blames_input(bad_line.into()));
        assert!(!blames_input(diverged.into()));
        let bad_json = ReplayError::Json {
            line: 1,
            message: "expected value".to_owned(),
        };
        assert!(blames_input(bad_json.into()));
        assert!(!blames_input(ReplayError::Write(read_failure()).into()));
        let unread = LineError::Read {
            line: 2,
            error: read_failure(),
        };
        assert!(!blames_input(unread.into()));
        let utf8 = LineError::InvalidUtf8 { line: 2 };
        assert!(blames_input(utf8.into()));
        assert!(blames_input(InputError("--seconds 0".to_owned()).into()));
        assert!(!blames_input(read_failure().into()));
    }
}
