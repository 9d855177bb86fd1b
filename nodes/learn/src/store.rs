//! Saving and loading [`MlpWeights`] as safetensors (`l0.weight` [in, out],
//! `l0.bias` [out], ...), with the vehicle and feature version as metadata.

use crate::mlp::{Dense, MlpWeights};
use crate::LearnError;
use safetensors::tensor::{Dtype, TensorView};
use safetensors::SafeTensors;
use std::collections::HashMap;

fn to_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn from_bytes(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

/// The safetensors bytes of `weights`, with `metadata` in the header.
pub fn to_safetensors(weights: &MlpWeights, metadata: HashMap<String, String>) -> Result<Vec<u8>, LearnError> {
    let bufs: Vec<(String, Vec<usize>, Vec<u8>)> = weights
        .layers
        .iter()
        .enumerate()
        .flat_map(|(i, l)| {
            [
                (format!("l{i}.weight"), vec![l.inputs, l.outputs], to_bytes(&l.weight)),
                (format!("l{i}.bias"), vec![l.outputs], to_bytes(&l.bias)),
            ]
        })
        .collect();
    let views: Vec<(String, TensorView<'_>)> = bufs
        .iter()
        .map(|(n, shape, b)| TensorView::new(Dtype::F32, shape.clone(), b).map(|v| (n.clone(), v)))
        .collect::<Result<_, _>>()
        .map_err(|e| LearnError::Weights(e.to_string()))?;
    safetensors::serialize(views, Some(metadata)).map_err(|e| LearnError::Weights(e.to_string()))
}

/// Reads weights and metadata written by [`to_safetensors`].
pub fn from_safetensors(bytes: &[u8]) -> Result<(MlpWeights, HashMap<String, String>), LearnError> {
    let (_, meta) = SafeTensors::read_metadata(bytes).map_err(|e| LearnError::Weights(format!("not a safetensors file: {e}")))?;
    let st = SafeTensors::deserialize(bytes).map_err(|e| LearnError::Weights(format!("not a safetensors file: {e}")))?;
    let mut layers = Vec::new();
    for i in 0.. {
        let Ok(w) = st.tensor(&format!("l{i}.weight")) else { break };
        let b = st.tensor(&format!("l{i}.bias")).map_err(|e| LearnError::Weights(format!("l{i}.bias: {e}")))?;
        if w.dtype() != Dtype::F32 || b.dtype() != Dtype::F32 || w.shape().len() != 2 {
            return Err(LearnError::Weights(format!("l{i}: expected f32 [in, out] weights")));
        }
        layers.push(Dense { inputs: w.shape()[0], outputs: w.shape()[1], weight: from_bytes(w.data()), bias: from_bytes(b.data()) });
    }
    let weights = MlpWeights { layers };
    weights.validate()?;
    Ok((weights, meta.metadata().clone().unwrap_or_default()))
}
