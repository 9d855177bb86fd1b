//! ONNX export of the perception network: Conv + Relu five times, Flatten,
//! Gemm + Relu three times, a last Gemm (scaled from the network's label
//! units to metres); input `image` [N, 3, H, W] (rgb in [0, 1], channels
//! first), output `waypoints` [N, outputs]. Dropout is an identity at
//! inference and does not appear. The label scale is also kept in the file's
//! metadata (`oil.label_mean`, `oil.label_std`), so training can go on from
//! it. Opset 17, built on the ONNX protobuf types with oil-learn's helpers.

use crate::architecture::{InputSize, KERNELS, STRIDES};
use crate::labels::LabelScale;
use crate::net::PerceptionNet;
use crate::PerceptionError;
use burn::module::Param;
use burn::nn::Linear;
use burn::tensor::Tensor;
use oil_core::VehicleKind;
use oil_learn::onnx::{initializer, model_bytes_with_metadata, tensor_info};
use tract_onnx::pb;

fn values<const D: usize>(p: &Param<Tensor<D>>) -> Result<(Vec<f32>, [usize; D]), PerceptionError> {
    let t = p.val();
    let dims = t.dims();
    let v = t.into_data().try_to_vec::<f32>().map_err(|e| PerceptionError::Onnx(format!("reading weights: {e:?}")))?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(PerceptionError::Onnx("the network has non-finite weights".into()));
    }
    Ok((v, dims))
}

fn ints(name: &str, v: &[usize]) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Ints as i32,
        ints: v.iter().map(|x| *x as i64).collect(),
        ..Default::default()
    }
}

fn node(op: &str, name: String, input: Vec<String>, output: String, attribute: Vec<pb::AttributeProto>) -> pb::NodeProto {
    pb::NodeProto { input, output: vec![output], name, op_type: op.into(), attribute, ..Default::default() }
}

/// Metadata keys of the label scale.
const MEAN_KEY: &str = "oil.label_mean";
const STD_KEY: &str = "oil.label_std";

/// A Gemm node for `l`; with a `scale`, output j is `std[j] * (l's output j) + mean[j]`.
fn gemm(
    l: &Linear,
    scale: Option<&LabelScale>,
    name: &str,
    input: String,
    output: String,
    inits: &mut Vec<pb::TensorProto>,
) -> Result<pb::NodeProto, PerceptionError> {
    let (mut w, [i, o]) = values(&l.weight)?;
    let mut b = match &l.bias {
        Some(b) => values(b)?.0,
        None => vec![0.0; o],
    };
    if let Some(s) = scale {
        if s.len() != o {
            return Err(PerceptionError::Onnx(format!("a label scale of {} values for a layer of {o} outputs", s.len())));
        }
        // Weights are [inputs, outputs], row-major: column j is output j.
        w.iter_mut().enumerate().for_each(|(k, v)| *v *= s.std[k % o]);
        b.iter_mut().enumerate().for_each(|(j, v)| *v = *v * s.std[j] + s.mean[j]);
    }
    inits.push(initializer(format!("{name}.weight"), vec![i as i64, o as i64], &w));
    inits.push(initializer(format!("{name}.bias"), vec![o as i64], &b));
    Ok(node("Gemm", name.into(), vec![input, format!("{name}.weight"), format!("{name}.bias")], output, Vec::new()))
}

/// The ONNX file of `net` for `input` images; `scale` is the units it learned the labels in.
pub fn to_onnx(
    net: &PerceptionNet,
    scale: &LabelScale,
    input: InputSize,
    vehicle: VehicleKind,
    doc: &str,
) -> Result<Vec<u8>, PerceptionError> {
    let mut nodes = Vec::new();
    let mut inits = Vec::new();
    let mut current = "image".to_string();
    for (i, c) in net.convs.iter().enumerate() {
        let (w, dims) = values(&c.weight)?;
        let b = match &c.bias {
            Some(b) => values(b)?.0,
            None => vec![0.0; dims[0]],
        };
        let (wn, bn) = (format!("conv{i}.weight"), format!("conv{i}.bias"));
        inits.push(initializer(wn.clone(), dims.iter().map(|d| *d as i64).collect(), &w));
        inits.push(initializer(bn.clone(), vec![dims[0] as i64], &b));
        let attrs = vec![ints("kernel_shape", &[KERNELS[i], KERNELS[i]]), ints("strides", &[STRIDES[i], STRIDES[i]])];
        nodes.push(node("Conv", format!("conv{i}"), vec![current, wn, bn], format!("conv{i}.out"), attrs));
        nodes.push(node("Relu", format!("conv{i}.relu"), vec![format!("conv{i}.out")], format!("conv{i}.relu"), Vec::new()));
        current = format!("conv{i}.relu");
    }
    let flat =
        pb::AttributeProto { name: "axis".into(), r#type: pb::attribute_proto::AttributeType::Int as i32, i: 1, ..Default::default() };
    nodes.push(node("Flatten", "flatten".into(), vec![current], "flat".into(), vec![flat]));
    current = "flat".into();
    for (i, fc) in net.fcs.iter().enumerate() {
        let name = format!("fc{i}");
        nodes.push(gemm(fc, None, &name, current, format!("{name}.out"), &mut inits)?);
        nodes.push(node("Relu", format!("{name}.relu"), vec![format!("{name}.out")], format!("{name}.relu"), Vec::new()));
        current = format!("{name}.relu");
    }
    // The network learns waypoints in the scale's units; the file gives metres.
    nodes.push(gemm(&net.out, Some(scale), "out", current, "waypoints".into(), &mut inits)?);
    let outputs = crate::architecture::outputs(vehicle);
    let graph = pb::GraphProto {
        node: nodes,
        name: "oil_perception".into(),
        initializer: inits,
        input: vec![tensor_info("image", &[-1, 3, input.height as i64, input.width as i64])],
        output: vec![tensor_info("waypoints", &[-1, outputs as i64])],
        ..Default::default()
    };
    let list = |v: &[f32]| v.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(",");
    let metadata = [(MEAN_KEY.to_string(), list(&scale.mean)), (STD_KEY.to_string(), list(&scale.std))];
    Ok(model_bytes_with_metadata(graph, doc, &metadata))
}

/// The label scale kept in a file's metadata; a file without one (written
/// before the scale was kept) learned in [`LabelScale::uniform`] units.
fn label_scale_of(proto: &pb::ModelProto, outputs: usize) -> Result<LabelScale, PerceptionError> {
    let get = |key: &str| proto.metadata_props.iter().find(|p| p.key == key).map(|p| p.value.as_str());
    let (Some(mean), Some(std)) = (get(MEAN_KEY), get(STD_KEY)) else { return Ok(LabelScale::uniform(outputs)) };
    let parse = |key: &str, text: &str| -> Result<Vec<f32>, PerceptionError> {
        let v: Vec<f32> = text
            .split(',')
            .map(|x| x.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|e| PerceptionError::Onnx(format!("metadata `{key}`: {e}")))?;
        if v.len() != outputs || v.iter().any(|x| !x.is_finite()) {
            return Err(PerceptionError::Onnx(format!("metadata `{key}`: {} values, the network has {outputs} finite outputs", v.len())));
        }
        Ok(v)
    };
    let scale = LabelScale { mean: parse(MEAN_KEY, mean)?, std: parse(STD_KEY, std)? };
    if scale.std.iter().any(|s| *s <= 0.0) {
        return Err(PerceptionError::Onnx(format!("metadata `{STD_KEY}` has a spread that is not positive")));
    }
    Ok(scale)
}

/// The layers of a file this module exported, read back for training on.
pub type FileWeights = (Vec<(crate::weights::LayerValues, crate::weights::LayerValues)>, LabelScale);

/// The weights of a network this module exported, read back for training on:
/// per layer (weight, bias), the output layer in the label scale's units, and
/// that scale. Errors name the missing or malformed tensor.
pub fn weights_of(bytes: &[u8]) -> Result<FileWeights, PerceptionError> {
    use prost::Message;
    let proto = pb::ModelProto::decode(bytes).map_err(|e| PerceptionError::Onnx(format!("not an ONNX model: {e}")))?;
    let graph = proto.graph.as_ref().ok_or_else(|| PerceptionError::Onnx("no graph".into()))?;
    let find = |name: &str| -> Result<crate::weights::LayerValues, PerceptionError> {
        let t = graph
            .initializer
            .iter()
            .find(|t| t.name == name)
            .ok_or_else(|| PerceptionError::Onnx(format!("no tensor `{name}`: not a network `oil train-perception` wrote")))?;
        let values = crate::first_conv::tensor_floats(t);
        let dims = t.dims.iter().map(|d| usize::try_from(*d).unwrap_or(0)).collect();
        Ok((values, dims))
    };
    let mut layers = Vec::new();
    for i in 0..KERNELS.len() {
        layers.push((find(&format!("conv{i}.weight"))?, find(&format!("conv{i}.bias"))?));
    }
    for j in 0..crate::architecture::FC.len() {
        layers.push((find(&format!("fc{j}.weight"))?, find(&format!("fc{j}.bias"))?));
    }
    let (mut w, mut b) = (find("out.weight")?, find("out.bias")?);
    let o = b.0.len();
    let scale = label_scale_of(&proto, o)?;
    if w.0.len() % o.max(1) != 0 {
        return Err(PerceptionError::Onnx(format!("out.weight has {} values for {o} outputs", w.0.len())));
    }
    w.0.iter_mut().enumerate().for_each(|(k, v)| *v /= scale.std[k % o]);
    b.0.iter_mut().enumerate().for_each(|(j, v)| *v = (*v - scale.mean[j]) / scale.std[j]);
    layers.push((w, b));
    Ok((layers, scale))
}
