//! `oil node simulator`: the simulator node of `oil-nodes`
//! ([`oil_nodes::simulator`]) on the committed tracks: `track` names one
//! (default the first test track) or `track_file` gives one; a reset may
//! name any committed track of the vehicle.
//!
//! Own parameters: `vehicle` and [`SimulatorParams`]: `mode` (lockstep,
//! realtime), `track` or `track_file`, `max_steps` (0 = until
//! SIGINT/SIGTERM), `camera`, `watchdog_s`, `episode_gap_s` (default 1; more
//! than oil_ros's SKIP_AHEAD_S).

use super::NodeSetup;
use crate::defaults::Split;
use crate::setup::{find_track, load_tracks};
use anyhow::Result;
use oil_nodes::simulator::{self, SimulatorNode};
pub use oil_nodes::simulator_params::{SimMode, SimulatorParams};

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::for_node::<SimulatorParams>(args)?;
    let params: SimulatorParams = ns.config.params("simulator")?;
    let vehicle = ns.setup.vehicle;
    let track = find_track(vehicle, params.track.as_deref(), params.track_file.as_deref().map(std::path::Path::new))?;
    let mut tracks = load_tracks(vehicle, &[], Split::Test)?;
    tracks.extend(load_tracks(vehicle, &[], Split::Train)?);
    let logic = SimulatorNode::new(track, tracks, ns.setup.sim.clone(), params.episode_gap_s)?;
    simulator::spin(logic, &params, ns.config.ros.clone())?;
    Ok(())
}
