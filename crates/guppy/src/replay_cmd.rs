//! `guppy replay`: run the controller offline over recorded inputs, one JSON line per tick
//! (the format and the loop are [`guppy_config::replay`]).

use std::path::Path;

use anyhow::Context;
use guppy_control::controller::ChassisController;

/// Replays stdin through the controller of the params file `params` (node `node_name`) to
/// stdout.
pub fn run(params: &Path, node_name: &str) -> anyhow::Result<()> {
    let loaded = crate::vehicles::load(params, node_name)?;
    let mut controller =
        ChassisController::new(&loaded.params).with_context(|| params.display().to_string())?;
    let stdin = std::io::stdin().lock();
    let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
    // A malformed line is a ReplayError of kind BadLine: exit status 2 (main).
    guppy_config::replay::replay(&mut controller, stdin, &mut stdout)?;
    Ok(())
}
