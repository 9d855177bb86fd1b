//! ONNX export of [`MlpWeights`]: Gemm and Relu nodes at opset 17, input
//! `features` [N, inputs], output `commands` [N, outputs]. Built directly as
//! the ONNX protobuf (the types tract-onnx generates) and encoded with prost.

use crate::mlp::MlpWeights;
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
