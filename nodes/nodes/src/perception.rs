//! `perception`: the perception network as a ROS 2 node. Input:
//! `/camera/image_raw` (sensor_msgs/Image, rgb8 of the model's size); output:
//! the predicted waypoints as nav_msgs/Path on `/perception/waypoints` with
//! the image's stamp, in the same heading frame as the simulator's ground
//! truth on `/waypoints`, and as markers on `/perception/waypoints/markers`
//! (magenta, beside the simulator's green ground truth) — so a teacher or the control node drives from
//! perception with `-r /waypoints:=/perception/waypoints`, and a real camera
//! swaps in with `-r /camera/image_raw:=/front/image`. An image of the wrong
//! size or encoding is dropped with a warning (at most one a second) and the
//! node keeps running. The summary on exit names the layers that ran on our
//! kernels.

use crate::config::NodeConfig;
use crate::params::NodeParams;
use crate::NodeError;
use oil_msgs::nav_msgs::Path;
use oil_msgs::sensor_msgs::Image;
use oil_msgs::topics;
use oil_perception::PerceptionModel;
use oil_ros::executor::drain;
use oil_ros::{convert, Executor, ParameterServices, ParameterTable, RosArgs, RosNode, Throttle, Wake};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The kernels a perception model runs on (`kernels:=`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelChoice {
    /// Our AVX-512 / AVX2 kernels where the CPU has them, tract's for the rest.
    #[default]
    Fastest,
    /// Ours on AVX2 + FMA even where the CPU has AVX-512 (as an AVX2-only CPU runs).
    Avx2,
    /// tract's alone, to rule ours out.
    Tract,
    /// tract's alone on the file's graph as written.
    TractAsWritten,
}

impl From<KernelChoice> for oil_perception::Kernels {
    fn from(k: KernelChoice) -> Self {
        match k {
            KernelChoice::Fastest => oil_perception::Kernels::Fastest,
            KernelChoice::Avx2 => oil_perception::Kernels::Avx2,
            KernelChoice::Tract => oil_perception::Kernels::Tract,
            KernelChoice::TractAsWritten => oil_perception::Kernels::TractAsWritten,
        }
    }
}

/// The node's own parameters.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionParams {
    /// perception.onnx; its input size and vehicle come from the file. Required.
    pub model: Option<String>,
    /// Exit after this long without images, seconds; 0 = never.
    pub max_idle_s: f64,
    /// For a real camera: take bgr8, rgba8, bgra8 and mono8 too, at any
    /// resolution with the model's aspect ratio, scaled to its size. Off:
    /// rgb8 of the model's size only, as the simulator sends.
    pub fit_frames: bool,
    /// Which kernels run the layers.
    pub kernels: KernelChoice,
}

impl NodeParams for PerceptionParams {}

/// The perception network answering images, without DDS.
pub struct PerceptionNode {
    model: PerceptionModel,
    fit_frames: bool,
    published: u64,
    dropped: u64,
    latency_ms: Vec<f64>,
    /// Latencies already in a `/diagnostics` report.
    reported_latencies: usize,
    warnings: Throttle,
}

impl PerceptionNode {
    /// Runs `model`; `fit_frames` as the parameter says.
    pub fn new(model: PerceptionModel, fit_frames: bool) -> PerceptionNode {
        PerceptionNode {
            model,
            fit_frames,
            published: 0,
            dropped: 0,
            latency_ms: Vec::new(),
            reported_latencies: 0,
            warnings: Throttle::per_second(),
        }
    }

    /// Input: an image. Output: the waypoints it shows, stamped like it, or
    /// none when the image does not fit the model.
    pub fn on_image(&mut self, img: &Image) -> Option<Path> {
        let t = Instant::now();
        let predicted = if self.fit_frames { self.model.predict_camera_frame(img) } else { self.model.predict_image(img) };
        match predicted {
            Ok(w) => {
                self.latency_ms.push(t.elapsed().as_secs_f64() * 1e3);
                self.published += 1;
                Some(convert::path(&w, self.model.vehicle(), img.header.stamp))
            }
            Err(e) => {
                self.dropped += 1;
                if self.warnings.ready() {
                    tracing::warn!(error = %e, dropped = self.dropped, "image dropped");
                }
                None
            }
        }
    }

    /// Its counts in the node's `/diagnostics`: dropped images are a problem;
    /// the inference time of the images answered since the last report.
    pub fn report(&mut self, h: &mut oil_ros::Health) {
        h.total("waypoints_published", self.published);
        h.problem_total("dropped_images", self.dropped);
        if self.latency_ms.len() > self.reported_latencies {
            let mut recent = self.latency_ms[self.reported_latencies..].to_vec();
            recent.sort_by(|a, b| a.total_cmp(b));
            h.set("inference p99 [ms]", format!("{:.2}", recent[(recent.len() - 1) * 99 / 100]));
            self.reported_latencies = self.latency_ms.len();
        }
    }

    /// What the node prints on exit.
    pub fn summary(&self, name: &str) -> serde_json::Value {
        let mut latency = self.latency_ms.clone();
        latency.sort_by(|a, b| a.total_cmp(b));
        let p50 = latency.get(latency.len() / 2).copied();
        serde_json::json!({ "node": name, "published": self.published, "dropped": self.dropped, "inference_ms_p50": p50, "on_our_kernels": self.model.direct_layers() })
    }
}

/// Runs perception over DDS until stopped; returns its summary.
/// Its parameters (`table`) are served read only: the model and the frame handling are set when it starts.
pub fn spin(
    mut logic: PerceptionNode,
    params: &PerceptionParams,
    ros: RosArgs,
    mut table: ParameterTable,
) -> Result<serde_json::Value, NodeError> {
    let mut exec = Executor::new(Executor::idle_timeout_s(params.max_idle_s))?;
    let mut node = RosNode::new("perception", ros)?;
    let mut images = node.subscribe_to::<Image>(&topics::CAMERA_IMAGE)?;
    exec.watch(&mut images)?;
    let out = node.publish_on::<Path>(&topics::PERCEPTION_WAYPOINTS)?;
    let markers = node.publish_on(&topics::PERCEPTION_MARKERS)?;
    exec.report_health(&mut node, logic.model.vehicle().as_str())?;
    let mut services = ParameterServices::new(&mut node, &mut exec)?;
    let (image_topic, out_topic) = (node.resolve(topics::CAMERA_IMAGE.name), node.resolve(topics::PERCEPTION_WAYPOINTS.name));
    let model = &logic.model;
    tracing::info!(input = %model.input(), vehicle = %model.vehicle(), fit_frames = logic.fit_frames, kernels = ?params.kernels, on_our_kernels = %model.direct_layers().join(","), "perception running");
    let mut unreadable = 0;
    loop {
        match exec.wait(None)? {
            Wake::Stop => break,
            Wake::Idle => {
                tracing::info!(max_idle_s = params.max_idle_s, "no image; exiting");
                break;
            }
            Wake::Ready | Wake::Deadline => {}
        }
        services.serve(&mut table, &mut |_| Err("perception's parameters are read only".into()));
        // Every image is answered, oldest first: a controller pairs each with its odometry.
        let mut waiting = Vec::new();
        drain(|| images.take(), |(img, _)| waiting.push(img), &mut unreadable);
        if !waiting.is_empty() {
            exec.input_arrived();
        }
        exec.health().received(&image_topic, waiting.len(), Instant::now());
        for img in waiting {
            if let Some(path) = logic.on_image(&img) {
                if let Err(e) = markers.publish(crate::markers::waypoint_markers(&path, "perception", crate::markers::PREDICTED)) {
                    tracing::warn!(error = %e, "waypoint markers not published");
                }
                match out.publish(path) {
                    Ok(()) => exec.health().sent(&out_topic),
                    Err(e) => tracing::warn!(error = %e, "waypoints not published"),
                }
            }
        }
        logic.report(exec.health());
        exec.health().problem_total("unreadable_samples", unreadable);
    }
    let summary = logic.summary(node.name());
    exec.finish(&summary);
    Ok(summary)
}

/// `perception` from its command line: [`PerceptionParams`] (`model`
/// required; with `vehicle` given, the model must be for it).
pub fn main(args: &[String]) -> Result<(), NodeError> {
    let config = NodeConfig::for_node::<PerceptionParams>(args)?;
    let params: PerceptionParams = config.params("perception")?;
    let Some(file) = params.model.as_deref() else {
        return Err(NodeError::Config("parameter model:=FILE (a perception.onnx from `oil perception train`) is required".into()));
    };
    let model = PerceptionModel::from_file_with(std::path::Path::new(file), params.kernels.into())
        .map_err(|e| NodeError::Config(format!("model:={file}: {e}")))?;
    if config.own.contains_key("vehicle") && model.vehicle() != config.vehicle {
        return Err(NodeError::Config(format!(
            "model:={file} is a {} model, the node was told vehicle:={}",
            model.vehicle(),
            config.vehicle
        )));
    }
    let table = config.parameter_table("perception", &params, &|_| false)?;
    spin(PerceptionNode::new(model, params.fit_frames), &params, config.ros_for("perception")?, table)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_core::VehicleKind;
    use oil_msgs::builtin_interfaces::Time;
    use oil_msgs::std_msgs::Header;
    use oil_perception::{InputSize, PerceptionTrainConfig, PerceptionTrainer};

    fn untrained_car_model() -> PerceptionModel {
        let input = InputSize { height: 64, width: 96 };
        let t = PerceptionTrainer::new(input, 10, PerceptionTrainConfig::default()).unwrap();
        PerceptionModel::from_bytes(&t.to_onnx(VehicleKind::Car, "unit test").unwrap()).unwrap()
    }

    #[test]
    fn an_image_of_the_models_size_becomes_waypoints_with_its_stamp_and_a_wrong_size_is_dropped() {
        let mut node = PerceptionNode::new(untrained_car_model(), false);
        let header = Header::new(Time::from_secs_f64(4.5), "camera");
        let path = node.on_image(&Image::rgb8(header.clone(), 96, 64, vec![128; 96 * 64 * 3])).expect("waypoints");
        assert_eq!((path.poses.len(), path.header.stamp.as_secs_f64()), (5, 4.5));
        assert!(node.on_image(&Image::rgb8(header.clone(), 160, 90, vec![0; 160 * 90 * 3])).is_none(), "wrong size");
        let s = node.summary("perception");
        assert_eq!((s["published"].as_u64(), s["dropped"].as_u64()), (Some(1), Some(1)));
    }

    #[test]
    fn kernels_parse_as_the_node_parameter_spells_them() {
        let mut p = oil_params::Params::new("test");
        p.apply_override("kernels:=tract_as_written").unwrap();
        assert_eq!(p.deserialize::<PerceptionParams>().unwrap().kernels, KernelChoice::TractAsWritten);
        let mut p = oil_params::Params::new("test");
        p.apply_override("kernels:=avx2").unwrap();
        assert_eq!(p.deserialize::<PerceptionParams>().unwrap().kernels, KernelChoice::Avx2);
        let mut p = oil_params::Params::new("test");
        p.apply_override("kernels:=fast").unwrap();
        let err = p.deserialize::<PerceptionParams>().unwrap_err().to_string();
        assert!(err.contains("`kernels`") && err.contains("fastest"), "{err}");
    }
}
