//! `oil bag eval FILE --perception MODEL`: a perception model run over the
//! camera images recorded in a bag, each compared with the ground-truth
//! waypoints recorded with the same stamp — how a user tries a new model on
//! a recorded drive (or on a dataset from `oil dataset`).

use anyhow::{bail, Result};
use oil_bag::BagReader;
use oil_core::NUM_WAYPOINTS;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::Path;
use oil_msgs::sensor_msgs::Image;
use oil_perception::labels::waypoint_errors;
use oil_perception::PerceptionModel;
use std::collections::HashMap;
use std::path::Path as FsPath;

/// Pairs not matched after this many messages are given up (a lost message).
const MAX_PENDING: usize = 64;

pub fn run(file: &FsPath, model: &FsPath, image_topic: &str, waypoints_topic: &str) -> Result<()> {
    let model = PerceptionModel::from_file(model)?;
    let reader = BagReader::open(file)?;
    let (mut images, mut truths) = (HashMap::<Time, Image>::new(), HashMap::<Time, Path>::new());
    let mut tally = PairTally { model: &model, per_index: [0.0; NUM_WAYPOINTS], pairs: 0, refused: 0, first_refusal: None };
    for item in reader.messages() {
        let (m, _) = item?;
        if m.topic == image_topic {
            let img: Image = m.decode()?;
            match truths.remove(&img.header.stamp) {
                Some(t) => tally.score(&img, &t),
                None => {
                    images.insert(img.header.stamp, img);
                }
            }
        } else if m.topic == waypoints_topic {
            let p: Path = m.decode()?;
            match images.remove(&p.header.stamp) {
                Some(img) => tally.score(&img, &p),
                None => {
                    truths.insert(p.header.stamp, p);
                }
            }
        }
        if images.len() > MAX_PENDING {
            images.clear();
        }
        if truths.len() > MAX_PENDING {
            truths.clear();
        }
    }
    let PairTally { per_index, pairs, refused, first_refusal, .. } = tally;
    if pairs == 0 {
        match first_refusal {
            Some(why) => bail!("{}: the model refused all {refused} images: {why}", file.display()),
            None => bail!("{}: no {image_topic} image with {waypoints_topic} waypoints of the same stamp", file.display()),
        }
    }
    let per_index: Vec<f64> = per_index.iter().map(|e| e / pairs as f64).collect();
    let mean = per_index.iter().sum::<f64>() / NUM_WAYPOINTS as f64;
    println!("{} images of {} scored against its ground-truth waypoints: mean error {mean:.3} m", pairs, file.display());
    for (k, e) in per_index.iter().enumerate() {
        println!("  waypoint {}: {e:.3} m", k + 1);
    }
    println!(
        "{}",
        serde_json::json!({ "file": file.display().to_string(), "pairs": pairs, "refused": refused, "mean_error_m": mean, "per_waypoint_m": per_index })
    );
    Ok(())
}

/// The model's waypoint errors over (image, ground truth) pairs of one stamp.
struct PairTally<'a> {
    model: &'a PerceptionModel,
    per_index: [f64; NUM_WAYPOINTS],
    pairs: usize,
    /// Images the model refused (wrong size, encoding ...), and why the first was.
    refused: usize,
    first_refusal: Option<String>,
}

impl PairTally<'_> {
    /// Scores one pair; ground truth that is not five waypoints is passed over.
    fn score(&mut self, img: &Image, truth: &Path) {
        let Some(gt) = oil_perception::dataset::waypoints_of(truth) else { return };
        match self.model.predict_image(img) {
            Ok(w) => {
                for (acc, e) in self.per_index.iter_mut().zip(waypoint_errors(self.model.vehicle(), &w, &gt)) {
                    *acc += e;
                }
                self.pairs += 1;
            }
            Err(e) => {
                self.refused += 1;
                self.first_refusal.get_or_insert_with(|| e.to_string());
            }
        }
    }
}
