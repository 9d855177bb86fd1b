//! The perception network from an ONNX file, run with tract-onnx (an
//! optimised plan for one image): camera image in, waypoints out. The input
//! size and the vehicle come from the file (input shape, number of outputs);
//! an image of another size or encoding is refused, saying why. On a CPU
//! with AVX-512 or AVX2 and FMA the layers run on our kernels inside
//! tract's plan ([`crate::direct_ops`]); elsewhere, on a wide image, the
//! first convolution is handed to tract one colour channel at a time
//! ([`crate::first_conv`]), which it runs without im2col.

use crate::architecture::{outputs, InputSize};
use crate::direct_conv::Isa;
use crate::labels::{image_input, waypoints};
use crate::PerceptionError;
use oil_core::{VehicleKind, Waypoints};
use oil_msgs::sensor_msgs::Image;
use prost::Message;
use std::path::Path;
use std::sync::{Arc, Mutex};
use tract_onnx::pb;
use tract_onnx::prelude::*;

/// Which kernels a loaded model's layers run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernels {
    /// Ours where the CPU has AVX-512 or AVX2 ([`crate::direct_ops`]: the
    /// convolutions whose tiles fill enough lanes and the fully connected
    /// layers), tract's for the rest; without either, as [`Kernels::Tract`].
    /// The default.
    Fastest,
    /// Ours on AVX2 + FMA even where the CPU has AVX-512 (what an
    /// AVX2-only CPU runs: `oil bench perception` times both); without AVX2
    /// and FMA, as [`Kernels::Tract`].
    Avx2,
    /// tract's only, the first convolution of a wide image one colour
    /// channel at a time ([`crate::first_conv`]).
    Tract,
    /// tract's only, on the file's graph as written.
    TractAsWritten,
}

impl Kernels {
    /// The names `parse` takes, in order.
    pub const NAMES: [&'static str; 4] = ["fastest", "avx2", "tract", "tract_as_written"];

    /// `fastest`, `avx2`, `tract` or `tract_as_written`.
    pub fn parse(s: &str) -> Result<Kernels, PerceptionError> {
        match s {
            "fastest" => Ok(Kernels::Fastest),
            "avx2" => Ok(Kernels::Avx2),
            "tract" => Ok(Kernels::Tract),
            "tract_as_written" => Ok(Kernels::TractAsWritten),
            other => Err(PerceptionError::Onnx(format!("kernels `{other}`: one of {}", Kernels::NAMES.join(", ")))),
        }
    }
}

/// A loaded perception model.
#[derive(Clone)]
pub struct PerceptionModel {
    vehicle: VehicleKind,
    input: InputSize,
    plan: Arc<TypedRunnableModel>,
    /// Run states kept between images (a fresh one per image cost 0.02-0.05
    /// ms at 90x160, 1-3% of the image); one per thread running at once.
    states: Arc<Mutex<Vec<TypedSimpleState>>>,
    first_conv_per_channel: bool,
    direct_layers: Vec<String>,
    isa: Option<Isa>,
}

fn dim(v: &pb::ValueInfoProto, i: usize) -> Option<i64> {
    use pb::tensor_shape_proto::dimension::Value;
    let pb::type_proto::Value::TensorType(t) = v.r#type.as_ref()?.value.as_ref()?;
    match t.shape.as_ref()?.dim.get(i)?.value.as_ref()? {
        Value::DimValue(d) => Some(*d),
        Value::DimParam(_) => None,
    }
}

/// The vehicle (from the number of outputs) and input size a model file declares.
fn header(proto: &pb::ModelProto) -> Result<(VehicleKind, InputSize), PerceptionError> {
    let graph = proto.graph.as_ref().ok_or_else(|| PerceptionError::Onnx("no graph".into()))?;
    let (input, output) = match (graph.input.first(), graph.output.first()) {
        (Some(i), Some(o)) => (i, o),
        _ => return Err(PerceptionError::Onnx("the graph has no input or output".into())),
    };
    let (c, h, w) = (dim(input, 1), dim(input, 2), dim(input, 3));
    let Some((3, h, w)) = c.zip(h).zip(w).map(|((c, h), w)| (c, h as usize, w as usize)) else {
        return Err(PerceptionError::Onnx(format!("input `{}` is not [N, 3, H, W] with fixed H and W", input.name)));
    };
    let n_out = dim(output, 1).unwrap_or(0) as usize;
    let vehicle = VehicleKind::ALL.into_iter().find(|v| outputs(*v) == n_out).ok_or_else(|| {
        PerceptionError::Onnx(format!(
            "{n_out} outputs: a car model has {}, a UAV model {}",
            outputs(VehicleKind::Car),
            outputs(VehicleKind::Uav)
        ))
    })?;
    Ok((vehicle, InputSize { height: h, width: w }))
}

impl PerceptionModel {
    /// Loads an ONNX file.
    pub fn from_file(path: &Path) -> Result<PerceptionModel, PerceptionError> {
        PerceptionModel::from_file_with(path, Kernels::Fastest)
    }

    /// Loads an ONNX file with its layers on `kernels`.
    pub fn from_file_with(path: &Path, kernels: Kernels) -> Result<PerceptionModel, PerceptionError> {
        let bytes = std::fs::read(path).map_err(|e| PerceptionError::Onnx(format!("{}: {e}", path.display())))?;
        PerceptionModel::from_bytes_with(&bytes, kernels).map_err(|e| PerceptionError::Onnx(format!("{}: {e}", path.display())))
    }

    /// Loads ONNX bytes: input [N, 3, H, W], output [N, 10] (car) or [N, 15] (UAV).
    pub fn from_bytes(bytes: &[u8]) -> Result<PerceptionModel, PerceptionError> {
        PerceptionModel::from_bytes_with(bytes, Kernels::Fastest)
    }

    /// Loads ONNX bytes as written, on tract's kernels alone (the baseline
    /// `oil bench perception` measures the rewrites against).
    pub fn from_bytes_as_written(bytes: &[u8]) -> Result<PerceptionModel, PerceptionError> {
        PerceptionModel::from_bytes_with(bytes, Kernels::TractAsWritten)
    }

    /// Loads ONNX bytes with its layers on `kernels`.
    pub fn from_bytes_with(bytes: &[u8], kernels: Kernels) -> Result<PerceptionModel, PerceptionError> {
        PerceptionModel::load(bytes, kernels)
    }

    /// The vehicle and input size of an ONNX file, read from its graph
    /// without building tract's plan (a dataset sizes its views by it).
    pub fn file_header(path: &Path) -> Result<(VehicleKind, InputSize), PerceptionError> {
        let bytes = std::fs::read(path).map_err(|e| PerceptionError::Onnx(format!("{}: {e}", path.display())))?;
        let proto = pb::ModelProto::decode(bytes.as_slice())
            .map_err(|e| PerceptionError::Onnx(format!("{}: not an ONNX model: {e}", path.display())))?;
        header(&proto).map_err(|e| PerceptionError::Onnx(format!("{}: {e}", path.display())))
    }

    /// Loads `bytes`; a panic inside tract on a malformed model (oil-fuzz
    /// found some, in its ONNX reader) is this model's error, not the node's end.
    fn load(bytes: &[u8], kernels: Kernels) -> Result<PerceptionModel, PerceptionError> {
        oil_core::guard::catch_panic("loading the ONNX model", || PerceptionModel::load_unguarded(bytes, kernels))
            .map_err(PerceptionError::Onnx)?
    }

    fn load_unguarded(bytes: &[u8], kernels: Kernels) -> Result<PerceptionModel, PerceptionError> {
        let mut proto = pb::ModelProto::decode(bytes).map_err(|e| PerceptionError::Onnx(format!("not an ONNX model: {e}")))?;
        let (vehicle, input) = header(&proto)?;
        let (h, w) = (input.height, input.width);
        let isa = match kernels {
            Kernels::Fastest => Isa::detect(),
            Kernels::Avx2 => Some(Isa::Avx2).filter(|isa| isa.available()),
            Kernels::Tract | Kernels::TractAsWritten => None,
        };
        let first_conv_per_channel =
            kernels != Kernels::TractAsWritten && isa.is_none() && crate::first_conv::split_per_channel(&mut proto, w)?;
        if first_conv_per_channel {
            tracing::debug!("{input} input: the first convolution runs one colour channel at a time (tract's direct convolution)");
        }
        let err = |e: TractError| PerceptionError::Onnx(format!("{e:#}"));
        let mut model = tract_onnx::onnx()
            .model_for_proto_model(&proto)
            .map_err(err)?
            .with_input_fact(0, f32::fact([1, 3, h, w]).into())
            .map_err(err)?
            .into_typed()
            .map_err(err)?
            .into_decluttered()
            .map_err(err)?;
        let direct_layers = match isa {
            Some(isa) => crate::direct_ops::replace_layers(&mut model, isa)?,
            None => Vec::new(),
        };
        if !direct_layers.is_empty() {
            tracing::debug!("{input} input: {} on our kernels ({isa:?})", direct_layers.join(", "));
        }
        let plan = model.into_optimized().map_err(err)?.into_runnable().map_err(err)?;
        let isa = isa.filter(|_| !direct_layers.is_empty());
        Ok(PerceptionModel { vehicle, input, plan, states: Arc::default(), first_conv_per_channel, direct_layers, isa })
    }

    /// The vehicle the model predicts waypoints for.
    pub fn vehicle(&self) -> VehicleKind {
        self.vehicle
    }

    /// Whether tract runs the first convolution one colour channel at a
    /// time (on images whose first layer's output rows are at least
    /// [`crate::first_conv::MIN_DIRECT_ROW`] wide).
    pub fn first_conv_per_channel(&self) -> bool {
        self.first_conv_per_channel
    }

    /// The layers that run on our kernels ([`crate::direct_conv`],
    /// [`crate::direct_dense`]), by their names in the file; none on a CPU
    /// without AVX-512 or AVX2.
    pub fn direct_layers(&self) -> &[String] {
        &self.direct_layers
    }

    /// The instructions our kernels run on; None where no layer runs on them.
    pub fn isa(&self) -> Option<Isa> {
        self.isa
    }

    /// The image size it takes.
    pub fn input(&self) -> InputSize {
        self.input
    }

    /// Raw outputs for one image in the network's layout (3 x H x W, [0, 1]).
    pub fn run(&self, x: &[f32]) -> Result<Vec<f32>, PerceptionError> {
        let err = |e: TractError| PerceptionError::Onnx(format!("{e:#}"));
        let t = tract_onnx::prelude::Tensor::from_shape(&[1, 3, self.input.height, self.input.width], x).map_err(err)?;
        let kept = self.states.lock().ok().and_then(|mut s| s.pop());
        let mut state = match kept {
            Some(state) => state,
            None => self.plan.spawn().map_err(err)?,
        };
        // A state whose run panicked is dropped, not kept for the next image.
        let out = oil_core::guard::catch_panic("running the ONNX model", || state.run(tvec!(t.into())))
            .map_err(PerceptionError::Onnx)?
            .map_err(err)?;
        if let Ok(mut states) = self.states.lock() {
            states.push(state);
        }
        // A model without an output (oil-fuzz's control_onnx, seed 1, input 47124) is an error, not an index panic.
        let first = out.first().ok_or_else(|| PerceptionError::Onnx("the model has no output".into()))?;
        let view = first.to_plain_array_view::<f32>().map_err(err)?;
        Ok(view.iter().copied().collect())
    }

    /// The operators tract runs for one layer of the file (nodes named
    /// `layer` or `layer.*`), in the plan's order: what the optimiser made
    /// of it (e.g. `DirectSpatialConv`, or an im2col and a matrix product).
    pub fn layer_ops(&self, layer: &str) -> Vec<String> {
        let of_layer = |name: &str| name.split('.').next() == Some(layer);
        self.plan.model().nodes().iter().filter(|n| of_layer(&n.name)).map(|n| n.op().name().to_string()).collect()
    }

    /// Where one image's time goes: the mean milliseconds of each layer of
    /// the file (a node's name up to its first `.`, so `conv0` sums tract's
    /// im2col, matrix product and fused Relu of that convolution) over `runs`
    /// runs after a warm-up, in the plan's order.
    pub fn layer_times(&self, x: &[f32], runs: usize) -> Result<Vec<(String, f64)>, PerceptionError> {
        use std::time::Instant;
        let err = |e: TractError| PerceptionError::Onnx(format!("{e:#}"));
        let t = tract_onnx::prelude::Tensor::from_shape(&[1, 3, self.input.height, self.input.width], x).map_err(err)?;
        let mut state = tract_onnx::tract_core::plan::SimpleState::new(&self.plan).map_err(err)?;
        let mut layers: Vec<(String, f64)> = Vec::new();
        let mut of_node: Vec<Option<usize>> = vec![None; self.plan.model().nodes().len()];
        let inputs: Vec<usize> = self.plan.model().inputs.iter().map(|o| o.node).collect();
        for node in self.plan.model().nodes().iter().filter(|n| !inputs.contains(&n.id)) {
            let layer = node.name.split('.').next().unwrap_or(&node.name);
            of_node[node.id] = Some(layers.iter().position(|(l, _)| l == layer).unwrap_or_else(|| {
                layers.push((layer.to_string(), 0.0));
                layers.len() - 1
            }));
        }
        state.run(tvec!(t.clone().into())).map_err(err)?;
        for _ in 0..runs {
            state
                .run_plan_with_eval(tvec!(t.clone().into()), |ctx, st, node, inputs| {
                    let start = Instant::now();
                    let out = tract_onnx::tract_core::plan::eval(ctx, st, node, inputs);
                    if let Some(i) = of_node.get(node.id).copied().flatten() {
                        layers[i].1 += start.elapsed().as_secs_f64() * 1e3;
                    }
                    out
                })
                .map_err(err)?;
        }
        let n = runs.max(1) as f64;
        Ok(layers.into_iter().map(|(l, ms)| (l, ms / n)).collect())
    }

    /// Waypoints from an rgb8 frame of `width` x `height`.
    pub fn predict_rgb(&self, rgb: &[u8], width: u32, height: u32) -> Result<Waypoints, PerceptionError> {
        if (height as usize, width as usize) != (self.input.height, self.input.width) {
            return Err(PerceptionError::Image(format!(
                "{width}x{height} image, the model takes {}x{}",
                self.input.width, self.input.height
            )));
        }
        let mut x = Vec::with_capacity(self.input.pixels());
        image_input(rgb, self.input.height, self.input.width, &mut x)?;
        waypoints(self.vehicle, &self.run(&x)?)
    }

    /// Waypoints from a frame of another camera: any encoding and resolution
    /// [`crate::camera_frame::fit`] takes (the model's aspect ratio), scaled
    /// to the model's size.
    pub fn predict_camera_frame(&self, img: &Image) -> Result<Waypoints, PerceptionError> {
        let rgb = crate::camera_frame::fit(img, self.input)?;
        self.predict_rgb(&rgb, self.input.width as u32, self.input.height as u32)
    }

    /// Waypoints from a sensor_msgs/Image (rgb8, the model's size, rows without padding).
    pub fn predict_image(&self, img: &Image) -> Result<Waypoints, PerceptionError> {
        img.check(Some((self.input.width as u32, self.input.height as u32, "rgb8"))).map_err(|e| PerceptionError::Image(e.to_string()))?;
        if img.step != img.width * 3 {
            return Err(PerceptionError::Image(format!(
                "row step {} is padded; the model takes packed rows of {}",
                img.step,
                img.width * 3
            )));
        }
        self.predict_rgb(&img.data, img.width, img.height)
    }
}
