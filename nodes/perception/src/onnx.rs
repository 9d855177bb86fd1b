//! ONNX export of the perception network: Conv + Relu five times, Flatten,
//! Gemm + Relu three times, a last Gemm (scaled to metres); input `image` [N, 3, H, W] (rgb in
//! [0, 1], channels first), output `waypoints` [N, outputs]. Dropout is an
//! identity at inference and does not appear. Opset 17, built on the ONNX
//! protobuf types with oil-learn's helpers.

use crate::architecture::{InputSize, KERNELS, LABEL_SCALE_M, STRIDES};
use crate::net::PerceptionNet;
use crate::PerceptionError;
use burn::module::Param;
use burn::nn::Linear;
use burn::tensor::Tensor;
use oil_core::VehicleKind;
use oil_learn::onnx::{initializer, model_bytes, tensor_info};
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

/// A Gemm node for `l`, its weights and bias multiplied by `scale`.
fn gemm(
    l: &Linear,
    scale: f32,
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
    w.iter_mut().chain(b.iter_mut()).for_each(|v| *v *= scale);
    inits.push(initializer(format!("{name}.weight"), vec![i as i64, o as i64], &w));
    inits.push(initializer(format!("{name}.bias"), vec![o as i64], &b));
    Ok(node("Gemm", name.into(), vec![input, format!("{name}.weight"), format!("{name}.bias")], output, Vec::new()))
}

/// The ONNX file of `net` for `input` images.
pub fn to_onnx(net: &PerceptionNet, input: InputSize, vehicle: VehicleKind, doc: &str) -> Result<Vec<u8>, PerceptionError> {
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
        nodes.push(gemm(fc, 1.0, &name, current, format!("{name}.out"), &mut inits)?);
        nodes.push(node("Relu", format!("{name}.relu"), vec![format!("{name}.out")], format!("{name}.relu"), Vec::new()));
        current = format!("{name}.relu");
    }
    // The network learns waypoints in units of LABEL_SCALE_M; the file gives metres.
    nodes.push(gemm(&net.out, LABEL_SCALE_M, "out", current, "waypoints".into(), &mut inits)?);
    let outputs = crate::architecture::outputs(vehicle);
    let graph = pb::GraphProto {
        node: nodes,
        name: "oil_perception".into(),
        initializer: inits,
        input: vec![tensor_info("image", &[-1, 3, input.height as i64, input.width as i64])],
        output: vec![tensor_info("waypoints", &[-1, outputs as i64])],
        ..Default::default()
    };
    Ok(model_bytes(graph, doc))
}

/// The weights of a network this module exported, read back for training on:
/// per layer (weight, bias), the output layer scaled back to units of
/// LABEL_SCALE_M. Errors name the missing or malformed tensor.
pub fn weights_of(bytes: &[u8]) -> Result<Vec<(crate::net::LayerValues, crate::net::LayerValues)>, PerceptionError> {
    use prost::Message;
    let proto = pb::ModelProto::decode(bytes).map_err(|e| PerceptionError::Onnx(format!("not an ONNX model: {e}")))?;
    let graph = proto.graph.ok_or_else(|| PerceptionError::Onnx("no graph".into()))?;
    let find = |name: &str| -> Result<crate::net::LayerValues, PerceptionError> {
        let t = graph
            .initializer
            .iter()
            .find(|t| t.name == name)
            .ok_or_else(|| PerceptionError::Onnx(format!("no tensor `{name}`: not a network `oil train-perception` wrote")))?;
        let values = if !t.float_data.is_empty() {
            t.float_data.clone()
        } else {
            t.raw_data.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
        };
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
    w.0.iter_mut().chain(b.0.iter_mut()).for_each(|v| *v /= LABEL_SCALE_M);
    layers.push((w, b));
    Ok(layers)
}
