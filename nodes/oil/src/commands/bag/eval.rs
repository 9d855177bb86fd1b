//! `oil bag eval`: the paper's metrics for the drive recorded in a bag
//! (mean centre error and lap time for the car; gates and time for the UAV),
//! from its odometry and the track it names on `/track`, and the
//! speed-coloured trajectory plot (UAV: also each gate, where it was crossed
//! and how close to the frame); with `--perception MODEL`, the model's
//! waypoint error on the bag's images instead.

use crate::setup::{find_track, VehicleArgs};
use anyhow::{bail, Context, Result};
use clap::Args;
use oil_bag::BagReader;
use oil_core::VehicleKind;
use oil_msgs::nav_msgs::Odometry;
use oil_msgs::oil_msgs::TrackInfo;
use oil_msgs::topics;
use oil_sim::protocol::{GateOutcome, TrackScore};
use oil_sim::recorded::{score_recording, RecordedSample};
use std::path::PathBuf;

#[derive(Args)]
pub struct EvalArgs {
    file: PathBuf,
    /// Odometry topic of the vehicle.
    #[arg(long, default_value = topics::ODOM.name)]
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
    #[arg(long, default_value = topics::CAMERA_IMAGE.name)]
    image_topic: String,
    /// Ground-truth waypoints topic for --perception.
    #[arg(long, default_value = topics::WAYPOINTS.name)]
    waypoints_topic: String,
}

pub fn run(a: EvalArgs) -> Result<()> {
    if let Some(model) = &a.perception {
        return super::eval_perception::run(&a.file, model, &a.image_topic, &a.waypoints_topic);
    }
    let (info, samples, skipped) = read_recording(&a.file, &a.odom)?;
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
    if let Some(line) = gates_line(&scored.result.gates) {
        println!("{line}");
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
            "gates": scored.result.gates,
        })
    );
    Ok(())
}

/// The bag's first `/track` and every odometry sample on `odom_topic`, with
/// how many odometry messages could not be decoded (skipped with a warning).
fn read_recording(file: &std::path::Path, odom_topic: &str) -> Result<(Option<TrackInfo>, Vec<RecordedSample>, u64)> {
    let reader = BagReader::open(file)?;
    let (mut info, mut samples, mut skipped) = (None::<TrackInfo>, Vec::new(), 0u64);
    for item in reader.messages() {
        let (m, _) = item?;
        if m.topic == topics::TRACK.name && info.is_none() {
            info = Some(m.decode::<TrackInfo>().with_context(|| format!("{}: /track", file.display()))?);
        } else if m.topic == odom_topic {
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
        bail!("{}: no {} messages to score", file.display(), odom_topic);
    }
    Ok((info, samples, skipped))
}

/// For a UAV's gates: the tightest one flown through and every one missed,
/// e.g. `tightest gate: lap 0 gate 3, 0.12 m clear; missed: lap 1 gate 3
/// (0.20 m into the frame or outside), lap 1 gate 5 (not crossed)`. None for a car.
fn gates_line(gates: &[GateOutcome]) -> Option<String> {
    if gates.is_empty() {
        return None;
    }
    // Counted from 0, as in the JSON and in `oil eval --trace`'s files.
    let at = |g: &GateOutcome| format!("lap {} gate {}", g.lap, g.gate);
    let tightest = gates.iter().filter(|g| g.passed).filter_map(|g| Some((g, g.clearance_m?))).min_by(|a, b| a.1.total_cmp(&b.1));
    let missed: Vec<String> = gates
        .iter()
        .filter(|g| !g.passed)
        .map(|g| match g.clearance_m {
            Some(c) => format!("{} ({:.2} m into the frame or outside)", at(g), -c),
            None => format!("{} (not crossed)", at(g)),
        })
        .collect();
    let tightest =
        tightest.map(|(g, c)| format!("tightest gate: {}, {c:.2} m clear", at(g))).unwrap_or_else(|| "no gate flown through".into());
    Some(if missed.is_empty() { tightest } else { format!("{tightest}; missed: {}", missed.join(", ")) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gates_line_names_the_tightest_gate_and_every_miss() {
        let crossed = |lap, gate, clearance: f32| GateOutcome {
            gate,
            lap,
            t: 1.0,
            passed: clearance >= 0.0,
            offset_m: Some([1.0, 0.0]),
            clearance_m: Some(clearance),
            speed: 5.0,
        };
        let gates = [crossed(0, 0, 0.5), crossed(0, 1, 0.12), crossed(1, 0, -0.2), GateOutcome::not_crossed(3, 2, 9.0, 0.0)];
        assert_eq!(
            gates_line(&gates).unwrap(),
            "tightest gate: lap 0 gate 1, 0.12 m clear; missed: lap 1 gate 0 (0.20 m into the frame or outside), lap 1 gate 1 (not crossed)"
        );
        assert_eq!(gates_line(&gates[..2]).unwrap(), "tightest gate: lap 0 gate 1, 0.12 m clear");
        assert!(gates_line(&gates[3..]).unwrap().starts_with("no gate flown through; missed: lap 1 gate 1"));
        assert_eq!(gates_line(&[]), None, "a car has no gates");
    }
}
