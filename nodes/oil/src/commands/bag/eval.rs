//! `oil bag eval`: the paper's metrics for the drive recorded in a bag
//! (mean centre error and lap time for the car; gates and time for the UAV),
//! from its odometry and the track it names on `/track`, and the
//! speed-coloured trajectory plot; with `--perception MODEL`, the model's
//! waypoint error on the bag's images instead.

use crate::setup::{find_track, VehicleArgs};
use anyhow::{bail, Context, Result};
use clap::Args;
use oil_bag::BagReader;
use oil_core::VehicleKind;
use oil_msgs::nav_msgs::Odometry;
use oil_msgs::oil_msgs::TrackInfo;
use oil_sim::protocol::TrackScore;
use oil_sim::recorded::{score_recording, RecordedSample};
use std::path::PathBuf;

#[derive(Args)]
pub struct EvalArgs {
    file: PathBuf,
    /// Odometry topic of the vehicle.
    #[arg(long, default_value = "/odom")]
    odom: String,
    /// Track name (default: the one the bag's /track names).
    #[arg(long)]
    track: Option<String>,
    /// Track file to score on instead of a committed track.
    #[arg(long)]
    track_file: Option<PathBuf>,
    /// Vehicle (default: the one the bag's /track names).
    #[arg(long)]
    vehicle: Option<VehicleKind>,
    /// ROS 2 parameter file for the protocol and the UAV's size (default: embedded).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Write the speed-coloured trajectory plot here (PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Instead: run this perception model (perception.onnx) over the bag's
    /// images and report its waypoint error against the recorded ground truth.
    #[arg(long)]
    perception: Option<PathBuf>,
    /// Camera topic for --perception.
    #[arg(long, default_value = "/camera/image_raw")]
    image_topic: String,
    /// Ground-truth waypoints topic for --perception.
    #[arg(long, default_value = "/waypoints")]
    waypoints_topic: String,
}

pub fn run(a: EvalArgs) -> Result<()> {
    if let Some(model) = &a.perception {
        return super::eval_perception::run(&a.file, model, &a.image_topic, &a.waypoints_topic);
    }
    let reader = BagReader::open(&a.file)?;
    let (mut info, mut samples, mut skipped) = (None::<TrackInfo>, Vec::new(), 0u64);
    for item in reader.messages() {
        let (m, _) = item?;
        if m.topic == "/track" && info.is_none() {
            info = Some(m.decode::<TrackInfo>().with_context(|| format!("{}: /track", a.file.display()))?);
        } else if m.topic == a.odom {
            let odom = match m.decode::<Odometry>() {
                Ok(o) => o,
                Err(e) => {
                    skipped += 1;
                    tracing::warn!(error = %e, "odometry message skipped");
                    continue;
                }
            };
            let p = &odom.pose.pose.position;
            let v = &odom.twist.twist.linear;
            samples.push(RecordedSample {
                t: odom.header.stamp.as_secs_f64(),
                position: [p.x as f32, p.y as f32, p.z as f32],
                speed: (v.x * v.x + v.y * v.y + v.z * v.z).sqrt() as f32,
            });
        }
    }
    if samples.is_empty() {
        bail!("{}: no {} messages to score", a.file.display(), a.odom);
    }
    let vehicle = match (a.vehicle, &info) {
        (Some(v), _) => v,
        (None, Some(i)) => i.vehicle.parse().map_err(|e| anyhow::anyhow!("/track names vehicle `{}`: {e}", i.vehicle))?,
        (None, None) => bail!("{}: no /track message; say --vehicle and --track", a.file.display()),
    };
    let name = a.track.clone().or_else(|| info.as_ref().map(|i| i.name.clone()));
    if name.is_none() && a.track_file.is_none() {
        bail!("{}: no /track message; say --track or --track-file", a.file.display());
    }
    let track = find_track(vehicle, name.as_deref(), a.track_file.as_deref())?;
    let setup = VehicleArgs { vehicle, params: a.params.clone(), overrides: Vec::new() }.setup()?;
    let scored = score_recording(&track, &setup.protocol, setup.sim.uav.radius_m, &samples)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.file.display()))?;
    let score = &scored.result.score;
    match score {
        TrackScore::Car { name, error_m, time_s, resets } => {
            println!("track {name}: error {error_m:.3} m, time {time_s:.2} s, resets {resets}, late checkpoints {}", scored.late)
        }
        TrackScore::Uav { name, gates_passed, gates_total, time_s, resets } => {
            println!("track {name}: gates {gates_passed}/{gates_total}, time {time_s:.2} s, resets {resets}, late gates {}", scored.late)
        }
    }
    if !scored.completed {
        println!("the recording ends before the run is complete ({:.0} m driven): the time is the recording's length", scored.distance_m);
    }
    if let Some(plot) = &a.plot {
        crate::plot::plot_trajectory(&track, &scored.result, &format!("{} ({})", a.file.display(), track.name()), plot)?;
        println!("plot: {}", plot.display());
    }
    println!(
        "{}",
        serde_json::json!({
            "file": a.file.display().to_string(),
            "score": score,
            "completed": scored.completed,
            "late": scored.late,
            "distance_m": scored.distance_m,
            "samples": samples.len(),
            "skipped": skipped,
        })
    );
    Ok(())
}
