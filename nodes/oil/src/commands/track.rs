//! `oil track generate` and `oil track info`.

use crate::setup::{load_track_file, load_tracks};
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use oil_core::VehicleKind;
use oil_sim::track::generate;
use oil_sim::Track;
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum TrackCommand {
    /// Generate a closed track from a seed and write it as YAML.
    Generate(GenerateArgs),
    /// Print a track's length, checkpoints or gates, and tightest turn.
    Info {
        /// Only this vehicle's tracks: the committed test tracks for it, or
        /// (with --track) an error for a file of the other vehicle. Default:
        /// each file's own vehicle, or the car's test tracks without --track.
        #[arg(long)]
        vehicle: Option<VehicleKind>,
        /// Track file (repeatable; default: the committed test tracks).
        #[arg(long = "track")]
        tracks: Vec<PathBuf>,
    },
}

#[derive(Args)]
pub struct GenerateArgs {
    #[arg(long)]
    vehicle: VehicleKind,
    #[arg(long)]
    seed: u64,
    /// Output file (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Track name (default: <vehicle>_seed<S>).
    #[arg(long)]
    name: Option<String>,
}

pub fn run(cmd: TrackCommand) -> Result<()> {
    match cmd {
        TrackCommand::Generate(a) => {
            let name = a.name.unwrap_or_else(|| generate::default_name(a.vehicle, a.seed));
            let text = generate::track(a.vehicle, &name, a.seed)?.to_yaml();
            match a.out {
                Some(p) => {
                    oil_nodes::out_path::create_parent(&p)?;
                    std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?
                }
                None => print!("{text}"),
            }
        }
        TrackCommand::Info { vehicle, tracks } => {
            let loaded = match vehicle {
                Some(vehicle) => load_tracks(vehicle, &tracks, oil_nodes::tracks::Split::Test)?,
                None if tracks.is_empty() => load_tracks(VehicleKind::Car, &[], oil_nodes::tracks::Split::Test)?,
                None => tracks.iter().map(|f| Ok(load_track_file(f, None)?)).collect::<Result<_>>()?,
            };
            for t in loaded {
                match &t {
                    Track::Car(c) => println!(
                        "{}: car, lap {:.0} m, width {} m, {} checkpoints, tightest radius {:.1} m",
                        c.name,
                        c.length(),
                        c.width_m,
                        c.checkpoints().len(),
                        c.min_radius()
                    ),
                    Track::Uav(u) => println!("{}: uav, lap {:.0} m, {} gates, {} cones", u.name, u.length(), u.gates.len(), u.cones.len()),
                }
            }
        }
    }
    Ok(())
}
