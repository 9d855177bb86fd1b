//! The first convolution of a wide image, rewritten for tract as one
//! convolution per colour channel, summed — the same function, so the
//! outputs agree to float rounding. tract-onnx 0.23 runs a convolution
//! directly, without building the im2col patch matrix, when it reads at most
//! 64 inputs per output point over output rows at least 128 wide; the
//! paper's first layer reads 3 x 5 x 5 = 75, one over, and at 180x320
//! tract's im2col for it costs three times onnxruntime's whole layer
//! (`oil bench perception`). One channel at a time reads 25. The ONNX file
//! stays as written: the rewrite is of the graph handed to tract.

use crate::PerceptionError;
use tract_onnx::pb;

/// The narrowest output row tract runs directly (tract-core 0.23,
/// `MIN_DIRECT_SPATIAL_W`): on narrower images three im2col convolutions
/// cost more than one.
pub const MIN_DIRECT_ROW: usize = 128;
/// The most inputs per output point it runs directly (`MAX_DIRECT_SPATIAL_K`).
const MAX_DIRECT_INPUTS: usize = 64;
/// The widest stride along a row it runs directly (`MAX_DIRECT_SPATIAL_W_STRIDE`).
const MAX_DIRECT_STRIDE: usize = 2;
/// ONNX's data type codes.
const FLOAT: i32 = 1;
const INT64: i32 = 7;

fn ints(node: &pb::NodeProto, name: &str) -> Option<Vec<usize>> {
    let a = node.attribute.iter().find(|a| a.name == name)?;
    a.ints.iter().map(|v| usize::try_from(*v).ok()).collect()
}

/// Rewrites the convolution of `model`'s input image, `width` pixels wide,
/// as one convolution per input channel plus a sum, where tract runs those
/// directly and not the whole; returns whether it did. A graph it does not
/// recognise (attributes beyond kernel and stride, a shared input or
/// weight, an opset before Split took its sizes as an input) is left as it
/// is; a weight tensor of the wrong size is an error.
pub fn split_per_channel(model: &mut pb::ModelProto, width: usize) -> Result<bool, PerceptionError> {
    let opset = model.opset_import.iter().find(|o| o.domain.is_empty()).map(|o| o.version).unwrap_or(0);
    let Some(graph) = model.graph.as_mut() else { return Ok(false) };
    let Some(image) = graph.input.first().map(|i| i.name.clone()) else { return Ok(false) };
    let readers: Vec<usize> = graph.node.iter().enumerate().filter(|(_, n)| n.input.contains(&image)).map(|(k, _)| k).collect();
    let &[at] = readers.as_slice() else { return Ok(false) };
    let conv = &graph.node[at];
    let plain = conv.attribute.iter().all(|a| a.name == "kernel_shape" || a.name == "strides");
    let (Some(kernel), Some(strides)) = (ints(conv, "kernel_shape"), ints(conv, "strides")) else { return Ok(false) };
    let (&[kh, kw], &[_, sw]) = (kernel.as_slice(), strides.as_slice()) else { return Ok(false) };
    if conv.op_type != "Conv" || !plain || opset < 13 || conv.input.len() < 2 || conv.output.len() != 1 || conv.input[0] != image {
        return Ok(false);
    }
    let weight_name = conv.input[1].clone();
    if graph.node.iter().flat_map(|n| &n.input).filter(|i| **i == weight_name).count() != 1 {
        return Ok(false);
    }
    let Some(w_at) = graph.initializer.iter().position(|t| t.name == weight_name && t.data_type == FLOAT) else {
        return Ok(false);
    };
    let dims: Vec<usize> = graph.initializer[w_at].dims.iter().map(|d| usize::try_from(*d).unwrap_or(0)).collect();
    let &[outputs, channels, dh, dw] = dims.as_slice() else { return Ok(false) };
    let taps = kh * kw;
    let out_row = if width >= kw && sw > 0 { (width - kw) / sw + 1 } else { 0 };
    let direct_alone = (2..=MAX_DIRECT_INPUTS).contains(&taps) && sw <= MAX_DIRECT_STRIDE && out_row >= MIN_DIRECT_ROW;
    if (dh, dw) != (kh, kw) || channels < 2 || channels * taps <= MAX_DIRECT_INPUTS || outputs % 4 != 0 || !direct_alone {
        return Ok(false);
    }
    let w = tensor_floats(&graph.initializer[w_at]);
    if w.len() != outputs * channels * taps {
        return Err(PerceptionError::Onnx(format!("`{weight_name}` holds {} values for its shape {dims:?}", w.len())));
    }
    let conv = graph.node.remove(at);
    graph.initializer.remove(w_at);
    let name = conv.name.clone();
    let sizes = format!("{name}.channel_sizes");
    graph.initializer.push(pb::TensorProto {
        name: sizes.clone(),
        dims: vec![channels as i64],
        data_type: INT64,
        int64_data: vec![1; channels],
        ..Default::default()
    });
    let axis =
        pb::AttributeProto { name: "axis".into(), r#type: pb::attribute_proto::AttributeType::Int as i32, i: 1, ..Default::default() };
    let mut nodes = vec![pb::NodeProto {
        name: format!("{name}.split"),
        op_type: "Split".into(),
        input: vec![image, sizes],
        output: (0..channels).map(|c| format!("{name}.channel{c}")).collect(),
        attribute: vec![axis],
        ..Default::default()
    }];
    for c in 0..channels {
        let wc: Vec<f32> = (0..outputs).flat_map(|o| w[(o * channels + c) * taps..][..taps].iter().copied()).collect();
        let wc_name = format!("{weight_name}.channel{c}");
        graph.initializer.push(pb::TensorProto {
            name: wc_name.clone(),
            dims: vec![outputs as i64, 1, kh as i64, kw as i64],
            data_type: FLOAT,
            float_data: wc,
            ..Default::default()
        });
        let mut input = vec![format!("{name}.channel{c}"), wc_name];
        if c == 0 {
            input.extend(conv.input.get(2).cloned()); // the bias, once
        }
        nodes.push(pb::NodeProto {
            name: format!("{name}.channel{c}.conv"),
            op_type: "Conv".into(),
            input,
            output: vec![format!("{name}.channel{c}.out")],
            attribute: conv.attribute.clone(),
            ..Default::default()
        });
    }
    let mut sum = format!("{name}.channel0.out");
    for c in 1..channels {
        let out = if c + 1 == channels { conv.output[0].clone() } else { format!("{name}.sum{c}") };
        nodes.push(pb::NodeProto {
            name: format!("{name}.sum{c}"),
            op_type: "Add".into(),
            input: vec![sum, format!("{name}.channel{c}.out")],
            output: vec![out.clone()],
            ..Default::default()
        });
        sum = out;
    }
    graph.node.splice(at..at, nodes);
    Ok(true)
}

/// A float tensor's values, whether the file keeps them as `float_data` or as
/// little-endian `raw_data`.
pub(crate) fn tensor_floats(t: &pb::TensorProto) -> Vec<f32> {
    if !t.float_data.is_empty() {
        t.float_data.clone()
    } else {
        t.raw_data.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
    }
}

#[cfg(all(test, feature = "train"))]
mod tests {
    use super::*;
    use crate::{InputSize, PerceptionTrainConfig, PerceptionTrainer};
    use prost::Message;

    fn wide_model() -> pb::ModelProto {
        let t = PerceptionTrainer::new(InputSize { height: 61, width: 260 }, 10, PerceptionTrainConfig::default()).unwrap();
        pb::ModelProto::decode(t.to_onnx(oil_core::VehicleKind::Car, "wide").unwrap().as_slice()).unwrap()
    }

    #[test]
    fn the_split_keeps_the_layers_name_its_bias_once_and_its_output() {
        let mut m = wide_model();
        assert!(split_per_channel(&mut m, 260).unwrap());
        let g = m.graph.as_ref().unwrap();
        let ops: Vec<(&str, &str)> = g.node[..6].iter().map(|n| (n.op_type.as_str(), n.name.as_str())).collect();
        assert_eq!(
            ops,
            [
                ("Split", "conv0.split"),
                ("Conv", "conv0.channel0.conv"),
                ("Conv", "conv0.channel1.conv"),
                ("Conv", "conv0.channel2.conv"),
                ("Add", "conv0.sum1"),
                ("Add", "conv0.sum2")
            ]
        );
        assert_eq!(g.node[5].output, ["conv0.out"]);
        assert_eq!(g.node[6].input, ["conv0.out"], "the Relu reads the sum");
        let biased = g.node[1..4].iter().filter(|n| n.input.iter().any(|i| i == "conv0.bias")).count();
        assert_eq!(biased, 1);
        assert!(!g.initializer.iter().any(|t| t.name == "conv0.weight"));
        // a second pass finds one channel per convolution: nothing left to split
        assert!(!split_per_channel(&mut m, 260).unwrap());
    }

    #[test]
    fn graphs_it_does_not_recognise_are_left_as_they_are_and_bad_weights_refused() {
        let mut narrow = wide_model();
        assert!(!split_per_channel(&mut narrow, 258).unwrap(), "rows of 127 outputs");
        let mut padded = wide_model();
        let conv = &mut padded.graph.as_mut().unwrap().node[0];
        conv.attribute.push(pb::AttributeProto { name: "pads".into(), ints: vec![2; 4], ..Default::default() });
        let before = padded.clone();
        assert!(!split_per_channel(&mut padded, 260).unwrap());
        assert_eq!(padded, before);
        let mut old = wide_model();
        old.opset_import.iter_mut().for_each(|o| o.version = 11);
        assert!(!split_per_channel(&mut old, 260).unwrap(), "Split takes its sizes as an input from opset 13");
        let mut short = wide_model();
        let w = short.graph.as_mut().unwrap().initializer.iter_mut().find(|t| t.name == "conv0.weight").unwrap();
        w.float_data.truncate(10);
        let err = split_per_channel(&mut short, 260).unwrap_err().to_string();
        assert!(err.contains("conv0.weight") && err.contains("10 values"), "{err}");
    }
}
