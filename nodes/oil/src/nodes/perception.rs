//! `oil node perception`: the perception network as a ROS 2 node. Subscribes
//! to `/camera/image_raw` (sensor_msgs/Image, rgb8 of the model's size) and
//! publishes the predicted waypoints as nav_msgs/Path on
//! `/perception/waypoints` with the image's stamp, in the same heading frame
//! as the simulator's ground truth on `/waypoints` — so a teacher or the
//! control node drives from perception with `-r /waypoints:=/perception/waypoints`,
//! and a real camera swaps in with `-r /camera/image_raw:=/front/image`.
//!
//! Own parameters: `model` (perception.onnx; its input size and vehicle come
//! from the file), `max_idle_s` (exit after this long without images; 0 =
//! never), `fit_frames` (for a real camera: take bgr8, rgba8, bgra8 and
//! mono8 too, at any resolution with the model's aspect ratio, scaled to its
//! size; default false: rgb8 of the model's size only, as the simulator
//! sends), `kernels` (`fastest`, the default: our AVX-512 / AVX2 kernels
//! where the CPU has them; `tract` or `tract_as_written`: tract's alone, to
//! rule ours out). An image of the wrong size or encoding is dropped with a
//! warning (at most one a second) and the node keeps running. The summary
//! on exit names the layers that ran on our kernels.

use super::{shutdown_flag, stopping, NodeSetup};
use anyhow::{bail, Context, Result};
use oil_msgs::nav_msgs::Path;
use oil_msgs::sensor_msgs::Image;
use oil_msgs::topics;
use oil_perception::{Kernels, PerceptionModel};
use oil_ros::{convert, RosNode};
use std::time::{Duration, Instant};

const OWN: &[&str] = &["model", "max_idle_s", "fit_frames", "kernels"];

pub fn run(args: &[String]) -> Result<()> {
    let ns = NodeSetup::new(args, OWN)?;
    let Some(file) = ns.own.get("model") else {
        bail!("parameter model:=FILE (a perception.onnx from `oil train-perception`) is required")
    };
    let kernels = ns.get("kernels", "fastest".to_string())?;
    let kernels = Kernels::parse(&kernels).with_context(|| format!("parameter kernels:={kernels}"))?;
    let model = PerceptionModel::from_file_with(std::path::Path::new(file), kernels).with_context(|| format!("model:={file}"))?;
    if ns.own.contains_key("vehicle") && model.vehicle() != ns.setup.vehicle {
        bail!("model:={file} is a {} model, the node was told vehicle:={}", model.vehicle(), ns.setup.vehicle);
    }
    let max_idle: f64 = ns.get("max_idle_s", 0.0)?;
    let fit_frames: bool = ns.get("fit_frames", false)?;
    let stop = shutdown_flag()?;
    let mut node = RosNode::new("perception", ns.ros.clone())?;
    let images = node.subscribe_to::<Image>(&topics::CAMERA_IMAGE)?;
    let out = node.publish_on::<Path>(&topics::PERCEPTION_WAYPOINTS)?;
    let ours = model.direct_layers().join(",");
    tracing::info!(input = %model.input(), vehicle = %model.vehicle(), fit_frames, ?kernels, on_our_kernels = %ours, "perception running");
    let (mut last_input, mut last_warning) = (Instant::now(), None::<Instant>);
    let (mut published, mut dropped) = (0u64, 0u64);
    let mut latency_ms = Vec::new();
    while !stopping(&stop) {
        let img = match images.take() {
            Ok(Some((img, _))) => img,
            Ok(None) => {
                if max_idle > 0.0 && last_input.elapsed().as_secs_f64() > max_idle {
                    tracing::info!("no image for {max_idle} s; exiting");
                    break;
                }
                std::thread::sleep(Duration::from_micros(200));
                continue;
            }
            Err(e) => {
                tracing::warn!(error = %e, "image sample dropped: could not be read");
                continue;
            }
        };
        last_input = Instant::now();
        let t = Instant::now();
        let predicted = if fit_frames { model.predict_camera_frame(&img) } else { model.predict_image(&img) };
        match predicted {
            Ok(w) => {
                latency_ms.push(t.elapsed().as_secs_f64() * 1e3);
                if let Err(e) = out.publish(convert::path(&w, model.vehicle(), img.header.stamp)) {
                    tracing::warn!(error = %e, "waypoints not published");
                } else {
                    published += 1;
                }
            }
            Err(e) => {
                dropped += 1;
                if last_warning.is_none_or(|w| w.elapsed() > Duration::from_secs(1)) {
                    tracing::warn!(error = %e, dropped, "image dropped");
                    last_warning = Some(Instant::now());
                }
            }
        }
    }
    latency_ms.sort_by(|a, b| a.total_cmp(b));
    let p50 = latency_ms.get(latency_ms.len() / 2).copied();
    println!(
        "{}",
        serde_json::json!({ "node": node.name(), "published": published, "dropped": dropped, "inference_ms_p50": p50, "on_our_kernels": model.direct_layers() })
    );
    Ok(())
}
