//! ONNX export of [`MlpWeights`]: Gemm and Relu nodes at opset 17, input
//! `features` [N, inputs], output `commands` [N, outputs]. Built directly as
//! the ONNX protobuf (the types tract-onnx generates) and encoded with prost;
//! [`from_onnx`] reads such a file back into the same weights, bit for bit
//! (a rollout worker drives with exactly the supervisor's network).

use crate::mlp::{Dense, MlpWeights};
use crate::LearnError;
use prost::Message;
use tract_onnx::pb;

const FLOAT: i32 = 1;

/// A float tensor's name and shape for a graph's inputs and outputs; a
/// negative dimension is the batch size `N`.
pub fn tensor_info(name: &str, dims: &[i64]) -> pb::ValueInfoProto {
    use pb::tensor_shape_proto::{dimension, Dimension};
    let dims = dims
        .iter()
        .map(|d| Dimension {
            denotation: String::new(),
            value: Some(if *d < 0 { dimension::Value::DimParam("N".into()) } else { dimension::Value::DimValue(*d) }),
        })
        .collect();
    pb::ValueInfoProto {
        name: name.into(),
        r#type: Some(pb::TypeProto {
            denotation: String::new(),
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: FLOAT,
                shape: Some(pb::TensorShapeProto { dim: dims }),
            })),
        }),
        doc_string: String::new(),
    }
}

fn value_info(name: &str, cols: usize) -> pb::ValueInfoProto {
    tensor_info(name, &[-1, cols as i64])
}

/// A float initializer (weights) of the graph.
pub fn initializer(name: String, dims: Vec<i64>, data: &[f32]) -> pb::TensorProto {
    pb::TensorProto { name, dims, data_type: FLOAT, float_data: data.to_vec(), ..Default::default() }
}

/// The ONNX file of `weights`; `doc` lands in the model's doc string.
pub fn to_onnx(weights: &MlpWeights, doc: &str) -> Result<Vec<u8>, LearnError> {
    weights.validate()?;
    let mut nodes = Vec::new();
    let mut inits = Vec::new();
    let mut current = "features".to_string();
    let last = weights.layers.len() - 1;
    for (i, l) in weights.layers.iter().enumerate() {
        let (w, b) = (format!("l{i}.weight"), format!("l{i}.bias"));
        inits.push(initializer(w.clone(), vec![l.inputs as i64, l.outputs as i64], &l.weight));
        inits.push(initializer(b.clone(), vec![l.outputs as i64], &l.bias));
        let gemm_out = if i == last { "commands".to_string() } else { format!("l{i}.gemm") };
        nodes.push(pb::NodeProto {
            input: vec![current.clone(), w, b],
            output: vec![gemm_out.clone()],
            name: format!("l{i}"),
            op_type: "Gemm".into(),
            ..Default::default()
        });
        current = gemm_out;
        if i < last {
            let relu = format!("l{i}.relu");
            nodes.push(pb::NodeProto {
                input: vec![current],
                output: vec![relu.clone()],
                name: relu.clone(),
                op_type: "Relu".into(),
                ..Default::default()
            });
            current = relu;
        }
    }
    let graph = pb::GraphProto {
        node: nodes,
        name: "oil_control".into(),
        initializer: inits,
        input: vec![value_info("features", weights.inputs())],
        output: vec![value_info("commands", weights.outputs())],
        ..Default::default()
    };
    Ok(model_bytes(graph, doc))
}

/// The weights of an ONNX file [`to_onnx`] wrote: Gemm nodes `l0`, `l1`, ...
/// (weights [inputs, outputs], bias [outputs], no transposes or scaling) with
/// a Relu between them. Any other graph is refused with what differs: this
/// reads a network back exactly, it is not a general ONNX importer.
pub fn from_onnx(bytes: &[u8]) -> Result<MlpWeights, LearnError> {
    let bad = |why: String| LearnError::Onnx(format!("not an OIL control network: {why}"));
    let model = pb::ModelProto::decode(bytes).map_err(|e| LearnError::Onnx(format!("undecodable: {e}")))?;
    let graph = model.graph.ok_or_else(|| bad("no graph".into()))?;
    let init = |name: &str| graph.initializer.iter().find(|t| t.name == name);
    let gemms: Vec<&pb::NodeProto> = graph.node.iter().filter(|n| n.op_type == "Gemm").collect();
    if gemms.is_empty() {
        return Err(bad("no Gemm node".into()));
    }
    if let Some(n) = graph.node.iter().find(|n| n.op_type != "Gemm" && n.op_type != "Relu") {
        return Err(bad(format!("a `{}` node", n.op_type)));
    }
    if graph.node.len() != 2 * gemms.len() - 1 {
        return Err(bad(format!("{} nodes for {} Gemm layers", graph.node.len(), gemms.len())));
    }
    let mut layers = Vec::with_capacity(gemms.len());
    let mut current = "features".to_string();
    for (i, gemm) in gemms.iter().enumerate() {
        let (w, b) = (format!("l{i}.weight"), format!("l{i}.bias"));
        if gemm.input != [current.clone(), w.clone(), b.clone()] || !gemm.attribute.is_empty() {
            return Err(bad(format!("Gemm `{}` is not `{current} x {w} + {b}`", gemm.name)));
        }
        let tensor = |name: &str, rank: usize| -> Result<(Vec<usize>, Vec<f32>), LearnError> {
            let t = init(name).ok_or_else(|| bad(format!("no initializer `{name}`")))?;
            if t.data_type != FLOAT || t.dims.len() != rank || t.dims.iter().any(|d| *d <= 0) {
                return Err(bad(format!("`{name}` is not a float tensor of rank {rank}")));
            }
            let dims: Vec<usize> = t.dims.iter().map(|d| *d as usize).collect();
            let data = if !t.float_data.is_empty() {
                t.float_data.clone()
            } else {
                t.raw_data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
            };
            let len = dims.iter().try_fold(1usize, |a, d| a.checked_mul(*d)).ok_or_else(|| bad(format!("`{name}` is too large")))?;
            if data.len() != len {
                return Err(bad(format!("`{name}` holds {} values for its shape {dims:?}", data.len())));
            }
            Ok((dims, data))
        };
        let (wd, weight) = tensor(&w, 2)?;
        let (bd, bias) = tensor(&b, 1)?;
        if bd[0] != wd[1] {
            return Err(bad(format!("`{b}` has {} values for {} outputs", bd[0], wd[1])));
        }
        layers.push(Dense { inputs: wd[0], outputs: wd[1], weight, bias });
        let out = &gemm.output;
        current = out.first().cloned().unwrap_or_default();
        if i + 1 < gemms.len() {
            let relu = graph.node.iter().find(|n| n.op_type == "Relu" && n.input == [current.clone()]);
            current = relu.and_then(|n| n.output.first().cloned()).ok_or_else(|| bad(format!("no Relu after `{}`", gemm.name)))?;
        }
    }
    if current != "commands" {
        return Err(bad(format!("the last layer writes `{current}`, not `commands`")));
    }
    let weights = MlpWeights { layers };
    weights.validate()?;
    Ok(weights)
}

/// The encoded ONNX model (IR 8, opset 17) of `graph`.
pub fn model_bytes(graph: pb::GraphProto, doc: &str) -> Vec<u8> {
    model_bytes_with_metadata(graph, doc, &[])
}

/// [`model_bytes`] with key-value `metadata` (the model's `metadata_props`).
pub fn model_bytes_with_metadata(graph: pb::GraphProto, doc: &str, metadata: &[(String, String)]) -> Vec<u8> {
    let model = pb::ModelProto {
        metadata_props: metadata.iter().map(|(key, value)| pb::StringStringEntryProto { key: key.clone(), value: value.clone() }).collect(),
        ir_version: 8,
        opset_import: vec![pb::OperatorSetIdProto { domain: String::new(), version: 17 }],
        producer_name: "oil".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        doc_string: doc.into(),
        graph: Some(graph),
        ..Default::default()
    };
    model.encode_to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weights() -> MlpWeights {
        let dense = |inputs: usize, outputs: usize, seed: f32| Dense {
            inputs,
            outputs,
            weight: (0..inputs * outputs).map(|i| (i as f32 * 0.37 + seed).sin() / 3.0).collect(),
            bias: (0..outputs).map(|i| (i as f32 - seed).cos() * 1e-3).collect(),
        };
        MlpWeights { layers: vec![dense(7, 5, 0.1), dense(5, 4, 0.2), dense(4, 2, 0.3)] }
    }

    #[test]
    fn an_exported_network_reads_back_bit_for_bit() {
        let w = weights();
        assert_eq!(from_onnx(&to_onnx(&w, "test").unwrap()).unwrap(), w);
        let one = MlpWeights { layers: vec![w.layers[0].clone()] };
        assert_eq!(from_onnx(&to_onnx(&one, "one layer").unwrap()).unwrap(), one);
    }

    #[test]
    fn other_graphs_and_broken_files_are_refused_with_what_differs() {
        let bytes = to_onnx(&weights(), "test").unwrap();
        let err = from_onnx(&bytes[..bytes.len() / 2]).unwrap_err().to_string();
        assert!(err.contains("undecodable"), "{err}");
        let mut model = pb::ModelProto::decode(bytes.as_slice()).unwrap();
        let graph = model.graph.as_mut().unwrap();
        graph.node[1].op_type = "Sigmoid".into();
        let err = from_onnx(&model.encode_to_vec()).unwrap_err().to_string();
        assert!(err.contains("a `Sigmoid` node"), "{err}");
        let mut model = pb::ModelProto::decode(bytes.as_slice()).unwrap();
        model.graph.as_mut().unwrap().initializer[0].float_data.pop();
        let err = from_onnx(&model.encode_to_vec()).unwrap_err().to_string();
        assert!(err.contains("`l0.weight` holds 34 values"), "{err}");
        let mut model = pb::ModelProto::decode(bytes.as_slice()).unwrap();
        model.graph.as_mut().unwrap().initializer[1].float_data[0] = f32::NAN;
        let err = from_onnx(&model.encode_to_vec()).unwrap_err().to_string();
        assert!(err.contains("non-finite"), "{err}");
    }
}
