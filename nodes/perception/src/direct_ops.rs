//! tract's side of our kernels ([`crate::direct_conv`],
//! [`crate::direct_dense`]): operators that run them in a tract plan, and
//! the rewrite of a typed model that puts them in place of tract's
//! convolutions and fully connected layers (with the bias and ReLU that
//! follow). The ONNX file is unchanged; the plan keeps the layers' names
//! (so per-layer times still group under `conv0`, `fc0`, ...).

use crate::direct_conv::{ConvShape, DirectConv, Isa};
use crate::direct_dense::DirectDense;
use crate::PerceptionError;
use tract_onnx::prelude::*;
use tract_onnx::tract_core::internal::*;
use tract_onnx::tract_core::ops::cnn::{Conv, KernelFormat, PaddingSpec};
use tract_onnx::tract_core::ops::einsum::EinSum;
use tract_onnx::tract_core::ops::nn::DataFormat;

/// The least share of the vector lanes a convolution's best tile must fill
/// (outputs, not padding) for the layer to leave tract's kernels. Measured
/// on AVX-512 (`oil bench perception`, and each layer alone): the 90x160
/// network's third layer, 17 outputs a row, in row tiles (17 of 32 lanes,
/// 53%) ran 1.7x slower than tract's im2col, in filter tiles (83%) 1.3x
/// faster; every other layer of the network at 90x160 and 180x320 fills
/// 77-99% and runs 1.1-3x faster.
pub const MIN_LANE_USE: f32 = 0.6;

/// A convolution run by [`DirectConv`].
#[derive(Debug, Clone)]
pub struct DirectConvOp {
    conv: Arc<DirectConv>,
}

impl PartialEq for DirectConvOp {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.conv, &other.conv) || *self.conv == *other.conv
    }
}

// Weights are compared value by value; a NaN weight makes an operator
// unequal to itself only when compared through a copy, never in a plan.
impl Eq for DirectConvOp {}

impl Op for DirectConvOp {
    fn name(&self) -> StaticName {
        "DirectConv".into()
    }

    fn info(&self) -> TractResult<Vec<String>> {
        let c = &self.conv;
        let relu = if c.relu() { " + ReLU" } else { "" };
        let across = if c.across_rows() { " across rows" } else { "" };
        Ok(vec![format!("{:?}{relu} on {:?} in {:?}{across}, lanes used {:.0}%", c.shape(), c.isa(), c.tile(), 100.0 * c.lane_use())])
    }

    op_as_typed_op!();
}

impl EvalOp for DirectConvOp {
    op_out_of_plan!();

    fn eval(&self, _ctx: &EvalContext, inputs: TVec<TValue>) -> TractResult<TVec<TValue>> {
        let input = args_1!(inputs);
        let shape = self.conv.shape();
        let (oh, ow) = shape.output();
        let x = input.try_as_plain_ram()?;
        let x = x.as_slice::<f32>()?;
        let mut out = vec![0.0f32; shape.outputs * oh * ow];
        self.conv.run(x, &mut out).map_err(|e| format_err!("{e}"))?;
        let out = tract_ndarray::Array4::from_shape_vec((1, shape.outputs, oh, ow), out)?;
        Ok(tvec!(out.into_tensor().into_tvalue()))
    }
}

impl TypedOp for DirectConvOp {
    as_op!();

    fn output_facts(&self, inputs: &[&TypedFact]) -> TractResult<TVec<TypedFact>> {
        let s = self.conv.shape();
        let want = [1, s.channels, s.input.0, s.input.1];
        ensure!(
            inputs.len() == 1 && inputs[0].datum_type == f32::datum_type() && inputs[0].shape.as_concrete() == Some(&want[..]),
            "DirectConv takes one f32 tensor of {want:?}, got {inputs:?}"
        );
        let (oh, ow) = s.output();
        Ok(tvec!(f32::fact([1, s.outputs, oh, ow])))
    }
}

/// A fully connected layer run by [`DirectDense`].
#[derive(Debug, Clone)]
pub struct DirectDenseOp {
    dense: Arc<DirectDense>,
    /// The shapes of the product it replaces (tract folds the flatten
    /// before the first layer into it, and drops the batch axis of one).
    input: TVec<usize>,
    output: TVec<usize>,
}

impl PartialEq for DirectDenseOp {
    fn eq(&self, other: &Self) -> bool {
        (Arc::ptr_eq(&self.dense, &other.dense) || *self.dense == *other.dense) && self.input == other.input && self.output == other.output
    }
}

impl Eq for DirectDenseOp {}

impl Op for DirectDenseOp {
    fn name(&self) -> StaticName {
        "DirectDense".into()
    }

    fn info(&self) -> TractResult<Vec<String>> {
        let d = &self.dense;
        let relu = if d.relu() { " + ReLU" } else { "" };
        Ok(vec![format!("{:?}{relu} on {:?}", d.size(), d.isa())])
    }

    op_as_typed_op!();
}

impl EvalOp for DirectDenseOp {
    op_out_of_plan!();

    fn eval(&self, _ctx: &EvalContext, inputs: TVec<TValue>) -> TractResult<TVec<TValue>> {
        let input = args_1!(inputs);
        let (_, outputs) = self.dense.size();
        let x = input.try_as_plain_ram()?;
        let mut out = vec![0.0f32; outputs];
        self.dense.run(x.as_slice::<f32>()?, &mut out).map_err(|e| format_err!("{e}"))?;
        let out = tract_ndarray::ArrayD::from_shape_vec(&*self.output, out)?;
        Ok(tvec!(out.into_tensor().into_tvalue()))
    }
}

impl TypedOp for DirectDenseOp {
    as_op!();

    fn output_facts(&self, inputs: &[&TypedFact]) -> TractResult<TVec<TypedFact>> {
        ensure!(
            inputs.len() == 1 && inputs[0].datum_type == f32::datum_type() && inputs[0].shape.as_concrete() == Some(&*self.input),
            "DirectDense takes one f32 tensor of {:?}, got {inputs:?}",
            self.input
        );
        Ok(tvec!(f32::fact(&*self.output)))
    }
}

/// The values of a constant f32 tensor.
fn floats_of(t: &Tensor, what: &str) -> Result<Vec<f32>, PerceptionError> {
    let err = |e: TractError| PerceptionError::Onnx(format!("{what}: {e:#}"));
    Ok(t.try_as_plain_ram().map_err(err)?.as_slice::<f32>().map_err(err)?.to_vec())
}

/// The only node that reads `node`'s output, and the slot it reads it in.
fn only_reader(node: &TypedNode) -> Option<(usize, usize)> {
    let &[reader] = node.outputs.first()?.successors.as_slice() else { return None };
    Some((reader.node, reader.slot))
}

/// A fully connected layer found in the graph: the kernel, the shapes it
/// reads and writes, and the last node it stands for.
struct DenseLayer {
    dense: DirectDense,
    input: TVec<usize>,
    output: TVec<usize>,
    last: usize,
}

/// The matrix product `node` (ONNX's Gemm as tract declutters it: an
/// EinSum of one image's features by constant weights, the flatten before
/// it folded in, e.g. `mbak,bakn->n`) as a [`DirectDense`], with the bias
/// added after it and the ReLU after that when they follow.
fn as_dense(model: &TypedModel, node: &TypedNode, einsum: &EinSum, isa: Isa) -> Result<Option<DenseLayer>, PerceptionError> {
    if einsum.q_params.is_some() || einsum.operating_dt != f32::datum_type() || node.inputs.len() != 2 {
        return Ok(None);
    }
    let err = |e: TractError| PerceptionError::Onnx(format!("{}: {e:#}", node.name));
    let (input, weights) = (model.outlet_fact(node.inputs[0]).map_err(err)?, model.outlet_fact(node.inputs[1]).map_err(err)?);
    let output = model.outlet_fact(OutletId::new(node.id, 0)).map_err(err)?;
    let (Some(in_shape), Some(out_shape), Some(w)) = (input.shape.as_concrete(), output.shape.as_concrete(), weights.konst.as_ref()) else {
        return Ok(None);
    };
    if input.datum_type != f32::datum_type() || w.datum_type() != f32::datum_type() || w.rank() < 2 {
        return Ok(None);
    }
    let (ins, outs) = einsum.axes.to_strs();
    let chars = |s: Option<&String>| s.map(|s| s.chars().collect::<Vec<char>>()).unwrap_or_default();
    let (a, b, o) = (chars(ins.first()), chars(ins.get(1)), chars(outs.first()));
    if a.len() != in_shape.len() || b.len() != w.rank() || o.len() != out_shape.len() || o.is_empty() {
        return Ok(None);
    }
    // the output's last axis is the weights' last (n); its others, and the
    // input's axes the weights do not have, are of size one; the input's
    // other axes are the weights' others, in the same order (k)
    let n = o[o.len() - 1];
    let ones = |labels: &[char], shape: &[usize], keep: &dyn Fn(char) -> bool| {
        labels.iter().zip(shape).filter(|(l, _)| !keep(**l)).all(|(_, d)| *d == 1)
    };
    let k_labels: Vec<char> = b[..b.len() - 1].to_vec();
    let input_k: Vec<char> = a.iter().copied().filter(|l| k_labels.contains(l)).collect();
    if b[b.len() - 1] != n
        || a.contains(&n)
        || k_labels.contains(&n)
        || input_k != k_labels
        || !ones(&a, in_shape, &|l| k_labels.contains(&l))
        || !ones(&o, out_shape, &|l| l == n)
        || o.iter().any(|l| k_labels.contains(l))
    {
        return Ok(None);
    }
    let outputs = w.shape()[w.rank() - 1];
    let inputs = w.len() / outputs;
    let values = floats_of(w, &node.name)?;
    // [K, N] to a row of K per output
    let rows: Vec<f32> = (0..outputs).flat_map(|j| values.iter().skip(j).step_by(outputs).copied()).collect();
    // the bias: an Add of N constants that only this product feeds
    let mut last = node.id;
    let mut bias = vec![0.0; outputs];
    if let Some((reader, slot)) = only_reader(node) {
        let add = model.node(reader);
        if add.op().name() == "Add" && add.inputs.len() == 2 {
            let sum = model.outlet_fact(OutletId::new(add.id, 0)).map_err(err)?;
            let other = model.outlet_fact(add.inputs[1 - slot]).map_err(err)?;
            let constant = other.konst.as_ref().filter(|c| c.datum_type() == f32::datum_type() && c.len() == outputs);
            if let (Some(c), true) = (constant, sum.shape.as_concrete() == Some(out_shape)) {
                bias = floats_of(c, &add.name)?;
                last = add.id;
            }
        }
    }
    let mut dense = DirectDense::new(inputs, outputs, &rows, &bias, isa)?;
    if let Some(relu) = relu_after(model, model.node(last)) {
        dense = dense.with_relu();
        last = relu;
    }
    Ok(Some(DenseLayer { dense, input: in_shape.into(), output: out_shape.into(), last }))
}

/// The convolution `node` as a [`DirectConv`], when it is one the kernel
/// runs: one image, channels first, f32, one group, no padding or dilation,
/// constant weights and bias.
fn as_direct(model: &TypedModel, node: &TypedNode, conv: &Conv, isa: Isa) -> Result<Option<DirectConv>, PerceptionError> {
    let spec = &conv.pool_spec;
    let unpadded = match &spec.padding {
        PaddingSpec::Valid => true,
        PaddingSpec::Explicit(before, after) | PaddingSpec::ExplicitOnnxPool(before, after, _) => {
            before.iter().chain(after.iter()).all(|p| *p == 0)
        }
        _ => false,
    };
    let undilated = spec.dilations.as_ref().is_none_or(|d| d.iter().all(|d| *d == 1));
    let strides: Vec<usize> = spec.strides.as_ref().map(|s| s.to_vec()).unwrap_or_else(|| vec![1; spec.kernel_shape.len()]);
    if conv.group != 1
        || conv.kernel_fmt != KernelFormat::OIHW
        || conv.q_params.is_some()
        || spec.data_format != DataFormat::NCHW
        || spec.kernel_shape.len() != 2
        || strides.len() != 2
        || !unpadded
        || !undilated
        || node.inputs.len() != 3
    {
        return Ok(None);
    }
    let fact = |i: usize| model.outlet_fact(node.inputs[i]).map_err(|e| PerceptionError::Onnx(format!("{e:#}")));
    let (input, kernel, bias) = (fact(0)?, fact(1)?, fact(2)?);
    let Some(&[1, channels, h, w]) = input.shape.as_concrete() else { return Ok(None) };
    let (Some(kernel), Some(bias)) = (kernel.konst.as_ref(), bias.konst.as_ref()) else { return Ok(None) };
    if input.datum_type != f32::datum_type() || kernel.datum_type() != f32::datum_type() || bias.datum_type() != f32::datum_type() {
        return Ok(None);
    }
    let (kh, kw) = (spec.kernel_shape[0], spec.kernel_shape[1]);
    let outputs = spec.output_channels;
    if kernel.shape() != [outputs, channels, kh, kw] || h < kh || w < kw {
        return Ok(None);
    }
    let floats = |t: &Tensor| floats_of(t, &node.name);
    let bias = match bias.rank() {
        0 => vec![floats(bias)?[0]; outputs],
        1 if bias.len() == outputs => floats(bias)?,
        _ => return Ok(None),
    };
    let shape = ConvShape { outputs, channels, kernel: (kh, kw), stride: (strides[0], strides[1]), input: (h, w) };
    DirectConv::new(shape, &floats(kernel)?, &bias, isa).map(Some)
}

/// The node that applies a ReLU to `node`'s output and is its only
/// reader (`max(x, 0)`, as tract writes ONNX's Relu), if there is one.
fn relu_after(model: &TypedModel, node: &TypedNode) -> Option<usize> {
    let (reader, slot) = only_reader(node)?;
    let max = model.node(reader);
    if max.op().name() != "Max" || max.inputs.len() != 2 || max.outputs.len() != 1 {
        return None;
    }
    let other = max.inputs[1 - slot];
    let zero = model.outlet_fact(other).ok()?.konst.as_ref()?.cast_to::<f32>().ok()?.into_owned();
    let zero = zero.try_as_plain_ram().ok()?.as_slice::<f32>().ok()?.iter().all(|v| *v == 0.0) && zero.len() == 1;
    zero.then_some(max.id)
}

/// Replaces the layers of `model` that our kernels run on `isa` with their
/// operators (with the bias and ReLU that follow, fused): the convolutions
/// whose output rows fill at least [`MIN_LANE_USE`] of the lanes, and the
/// fully connected layers of one image; returns the layers replaced, in
/// graph order.
pub fn replace_layers(model: &mut TypedModel, isa: Isa) -> Result<Vec<String>, PerceptionError> {
    let err = |e: TractError| PerceptionError::Onnx(format!("{e:#}"));
    let mut replaced = Vec::new();
    let candidates: Vec<usize> = model.nodes().iter().filter(|n| n.op_is::<Conv>()).map(|n| n.id).collect();
    for id in candidates {
        let node = model.node(id);
        let Some(conv) = node.op_as::<Conv>() else { continue };
        let Some(direct) = as_direct(model, node, conv, isa)? else { continue };
        if direct.lane_use() < MIN_LANE_USE {
            continue;
        }
        let relu = relu_after(model, node);
        let direct = if relu.is_some() { direct.with_relu() } else { direct };
        let name = node.name.clone();
        let mut patch = TypedModelPatch::default();
        let input = patch.tap_model(model, node.inputs[0]).map_err(err)?;
        let out = patch.wire_node(&name, DirectConvOp { conv: Arc::new(direct) }, &[input]).map_err(err)?;
        patch.shunt_outside(model, OutletId::new(relu.unwrap_or(id), 0), out[0]).map_err(err)?;
        patch.apply(model).map_err(err)?;
        replaced.push(layer_of(&name));
    }
    let candidates: Vec<usize> = model.nodes().iter().filter(|n| n.op_is::<EinSum>()).map(|n| n.id).collect();
    for id in candidates {
        let node = model.node(id);
        let Some(einsum) = node.op_as::<EinSum>() else { continue };
        let Some(DenseLayer { dense, input: in_shape, output, last }) = as_dense(model, node, einsum, isa)? else { continue };
        let name = node.name.clone();
        let mut patch = TypedModelPatch::default();
        let input = patch.tap_model(model, node.inputs[0]).map_err(err)?;
        let op = DirectDenseOp { dense: Arc::new(dense), input: in_shape, output };
        let out = patch.wire_node(&name, op, &[input]).map_err(err)?;
        patch.shunt_outside(model, OutletId::new(last, 0), out[0]).map_err(err)?;
        patch.apply(model).map_err(err)?;
        replaced.push(layer_of(&name));
    }
    Ok(replaced)
}

/// A node's layer: its name up to the first `.` (`fc0.ab` is `fc0`).
fn layer_of(name: &str) -> String {
    name.split('.').next().unwrap_or(name).to_string()
}
