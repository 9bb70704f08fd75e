//! # guppy-lab
//!
//! The offline tools of guppy-control, on recordings and on sets of simulated vehicles: none of
//! this runs on the vehicle (`guppy node` and `guppy sim-node` do not link it).
//!
//! - [`analyze`]: the scenarios' metrics on a recording (`guppy analyze`): hold segments,
//!   steps, saturation and odometry gaps.
//! - [`identify`]: the vehicle model fitted to a recording (`guppy identify`), its model file
//!   and report.
//! - [`robust`]: the scenarios on a set of perturbed vehicle models (`guppy sim --robust`), its
//!   summary, JSON and worst models' reports.
//! - [`tune`]: the gain search (`guppy tune`) on one model over several seeds or on the
//!   robustness set, and its before/after table.
//! - [`margins`]: the loops' gain and phase margins on a vehicle file's nominal model.
//! - [`report`]: the scenarios' table, metrics JSON, CSV traces and HTML report with SVG plots.
//! - [`record`]: the scenario runs as an MCAP ROS 2 recording (`guppy sim --record`), written
//!   with [`guppy_bag::write`].
//!
//! The simulator, closed loop and scenarios they run are guppy-sim's; the recordings are read
//! by guppy-bag.

pub mod analyze;
pub mod identify;
pub mod margins;
pub mod record;
pub mod report;
pub mod robust;
pub mod tune;
