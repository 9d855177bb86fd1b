//! `oil render`: one camera frame at a point of a track, for inspection.

use crate::image_io::write_png;
use crate::setup::{load_tracks, VehicleArgs};
use anyhow::{bail, Result};
use clap::Args;
use oil_sim::render::SceneRenderer;
use oil_sim::Simulator;
use std::path::PathBuf;

#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// Track file (default: the first committed test track).
    #[arg(long)]
    track: Option<PathBuf>,
    /// Distance along the track, metres.
    #[arg(long, default_value_t = 0.0)]
    at: f64,
    /// Lateral offset from the centre, metres (positive: left).
    #[arg(long, default_value_t = 0.0)]
    offset: f32,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: RenderArgs) -> Result<()> {
    let setup = a.vehicle.setup()?;
    let files: Vec<PathBuf> = a.track.into_iter().collect();
    let tracks = load_tracks(setup.vehicle, &files, oil_nodes::tracks::Split::Test)?;
    let Some(track) = tracks.first() else { bail!("no track") };
    let mut sim = Simulator::new(track, setup.sim.clone());
    sim.place(a.at, a.offset, 0.0);
    let renderer = SceneRenderer::for_simulator(&sim, setup.sim.camera.clone());
    let img = renderer.render(&sim);
    write_png(&img, &a.out)?;
    let obs = sim.observe();
    println!("{}: {}x{} frame at s = {:.1} m written to {}", track.name(), img.width, img.height, a.at, a.out.display());
    for (k, w) in obs.waypoints.0.iter().enumerate() {
        println!("  waypoint {k}: x {:.2} m, y {:.2} m, z {:.2} m", w.x, w.y, w.z);
    }
    Ok(())
}
