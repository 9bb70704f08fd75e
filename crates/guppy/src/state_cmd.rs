//! `guppy state STATE [--duration S]`: the vehicle state on `/state`, latched, until SIGINT or
//! SIGTERM ([`guppy_node::state_pub`]).

use guppy_control::VehicleState;
use guppy_node::ros_env::RosEnv;
use guppy_node::state_pub::{StateOptions, run_state};

use crate::InputError;

/// Arguments of `guppy state`.
#[derive(clap::Args, Debug)]
pub struct StateArgs {
    /// STARTUP, HOLDING, NAV, TASK, TELEOP, DISABLED or FAULT (any case).
    state: String,
    /// Stop after this many seconds [default: until SIGINT or SIGTERM].
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
}

/// `guppy state`.
pub fn run_state_cmd(args: StateArgs) -> anyhow::Result<()> {
    let state = VehicleState::from_name(&args.state).ok_or_else(|| {
        InputError(format!(
            "{:?} is not a vehicle state: STARTUP, HOLDING, NAV, TASK, TELEOP, DISABLED or FAULT",
            args.state
        ))
    })?;
    let options = StateOptions {
        state,
        run_for: crate::node_cmd::seconds(args.duration, "--duration")?,
        stop: crate::stop_on_signals()?,
    };
    let matched = run_state(&options, &RosEnv::from_env()?)?;
    tracing::info!("{state} on /state; {matched} subscriptions matched at the end");
    Ok(())
}
