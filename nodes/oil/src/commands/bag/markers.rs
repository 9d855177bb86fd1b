//! `oil bag markers BAG -o PNG`: what a 3D view shows of a bag, drawn from
//! above out of the bag's own messages: the latched `/track/markers` as
//! decoded (lines, checkpoints, gates, cones, labels), the vehicle's path
//! from `/odom`, and every `--every`th frame's ground-truth waypoints from
//! `/waypoints/markers` (and the perception network's from
//! `/perception/waypoints/markers`), placed in `map` with the odometry of
//! their frame — what a Foxglove user sees with `docs/foxglove/oil.json`,
//! without a display.

use anyhow::{bail, Context, Result};
use clap::Args;
use oil_bag::BagReader;
use oil_msgs::nav_msgs::Odometry;
use oil_msgs::topics;
use oil_msgs::visualization_msgs::{marker_action, MarkerArray};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(Args)]
pub struct MarkersArgs {
    /// The bag (recorded with the markers: `oil launch --record`, `oil bag record`).
    file: PathBuf,
    /// The PNG to write.
    #[arg(short = 'o', long, default_value = "markers.png")]
    out: PathBuf,
    /// Draw the waypoints of every this many frames.
    #[arg(long, default_value_t = 60)]
    every: usize,
}

/// What is drawn: the track's markers and, per frame drawn, its waypoints in `map`.
pub struct Scene {
    /// The last `/track/markers` in the bag.
    pub track: MarkerArray,
    /// The vehicle's positions, in order.
    pub path: Vec<(f64, f64)>,
    /// Ground-truth waypoints of the frames drawn, in `map`.
    pub waypoints: Vec<Vec<(f64, f64)>>,
    /// The perception network's, in `map`.
    pub predicted: Vec<Vec<(f64, f64)>>,
}

/// The points of a frame's waypoint markers (their sphere list), moved from the
/// heading frame into `map` with that frame's odometry.
fn placed(m: &MarkerArray, odom: &Odometry) -> Vec<(f64, f64)> {
    let p = odom.pose.pose.position;
    let (_, _, yaw) = odom.pose.pose.orientation.to_euler();
    let (s, c) = yaw.sin_cos();
    m.markers.iter().take(1).flat_map(|k| k.points.iter()).map(|q| (p.x + c * q.x - s * q.y, p.y + s * q.x + c * q.y)).collect()
}

/// Reads the scene out of `file`.
pub fn read_scene(file: &std::path::Path, every: usize) -> Result<Scene> {
    let reader = BagReader::open(file)?;
    let mut track = None;
    let mut odoms: BTreeMap<oil_msgs::builtin_interfaces::Time, Odometry> = BTreeMap::new();
    let (mut truth, mut predicted) = (Vec::new(), Vec::new());
    for item in reader.messages() {
        let (m, _) = item?;
        let decoded = |what: &str| format!("{}: {what}", file.display());
        if m.topic == topics::TRACK_MARKERS.name {
            track = Some(m.decode::<MarkerArray>().with_context(|| decoded(topics::TRACK_MARKERS.name))?);
        } else if m.topic == topics::ODOM.name {
            match m.decode::<Odometry>() {
                Ok(o) => {
                    odoms.insert(o.header.stamp, o);
                }
                Err(e) => tracing::warn!(error = %e, "odometry skipped"),
            }
        } else if m.topic == topics::WAYPOINT_MARKERS.name || m.topic == topics::PERCEPTION_MARKERS.name {
            match m.decode::<MarkerArray>() {
                Ok(a) => (if m.topic == topics::WAYPOINT_MARKERS.name { &mut truth } else { &mut predicted }).push(a),
                Err(e) => tracing::warn!(error = %e, "waypoint markers skipped"),
            }
        }
    }
    let Some(track) = track else {
        bail!("{}: no {} to draw (record the graph with the simulator's markers)", file.display(), topics::TRACK_MARKERS.name)
    };
    let at = |sets: Vec<MarkerArray>| -> Vec<Vec<(f64, f64)>> {
        sets.into_iter()
            .step_by(every.max(1))
            .filter_map(|a| {
                let stamp = a.markers.first()?.header.stamp;
                Some(placed(&a, odoms.get(&stamp)?))
            })
            .collect()
    };
    let path = odoms.values().map(|o| (o.pose.pose.position.x, o.pose.pose.position.y)).collect();
    Ok(Scene { track, path, waypoints: at(truth), predicted: at(predicted) })
}

pub fn run(a: MarkersArgs) -> Result<()> {
    let scene = read_scene(&a.file, a.every)?;
    let drawn = scene.track.markers.iter().filter(|m| m.action == marker_action::ADD).count();
    oil_nodes::out_path::create_parent(&a.out)?;
    crate::plot::plot_markers(&scene, &format!("{} (from the bag's markers)", a.file.display()), &a.out)?;
    println!(
        "{}",
        serde_json::json!({ "out": a.out.display().to_string(), "track_markers": drawn, "frames": scene.waypoints.len(), "predicted_frames": scene.predicted.len(), "odometry": scene.path.len() })
    );
    Ok(())
}
