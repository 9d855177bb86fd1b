//! tract's side of [`crate::direct_conv`]: an operator that runs it in a
//! tract plan, and the rewrite of a typed model that puts it in place of the
//! convolutions it runs faster than tract. The ONNX file is unchanged; the
//! plan keeps the layers' names (so per-layer times still group under
//! `conv0`, `conv1`, ...).

use crate::direct_conv::{ConvShape, DirectConv, Isa};
use crate::PerceptionError;
use tract_onnx::prelude::*;
use tract_onnx::tract_core::internal::*;
use tract_onnx::tract_core::ops::cnn::{Conv, KernelFormat, PaddingSpec};
use tract_onnx::tract_core::ops::nn::DataFormat;

/// The least share of the kernel's vector lanes a layer's output rows must
/// fill for it to replace tract's convolution. Measured on AVX-512 (`oil
/// bench perception`, and each layer alone): the paper's network's layers
/// at 180x320, whose rows fill 69-99% of the lanes, ran 1.6-2.7x faster
/// than tract's; at 90x160 the third layer, 17 outputs a row in 32 lanes
/// (53%), ran 1.7x slower, the 3x3 layers (81-94%) as fast.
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
        Ok(vec![format!("{:?}{relu} on {:?}, lanes used {:.0}%", c.shape(), c.isa(), 100.0 * c.lane_use())])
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
    let floats = |t: &Tensor| -> Result<Vec<f32>, PerceptionError> {
        let err = |e: TractError| PerceptionError::Onnx(format!("{}: {e:#}", node.name));
        Ok(t.try_as_plain_ram().map_err(err)?.as_slice::<f32>().map_err(err)?.to_vec())
    };
    let bias = match bias.rank() {
        0 => vec![floats(bias)?[0]; outputs],
        1 if bias.len() == outputs => floats(bias)?,
        _ => return Ok(None),
    };
    let shape = ConvShape { outputs, channels, kernel: (kh, kw), stride: (strides[0], strides[1]), input: (h, w) };
    DirectConv::new(shape, &floats(kernel)?, &bias, isa).map(Some)
}

/// The node that applies a ReLU to `conv`'s output and is its only
/// reader (`max(x, 0)`, as tract writes ONNX's Relu), if there is one.
fn relu_after(model: &TypedModel, conv: &TypedNode) -> Option<usize> {
    let &[reader] = conv.outputs.first()?.successors.as_slice() else { return None };
    let max = model.node(reader.node);
    if max.op().name() != "Max" || max.inputs.len() != 2 || max.outputs.len() != 1 {
        return None;
    }
    let other = max.inputs[1 - reader.slot];
    let zero = model.outlet_fact(other).ok()?.konst.as_ref()?.cast_to::<f32>().ok()?.into_owned();
    let zero = zero.try_as_plain_ram().ok()?.as_slice::<f32>().ok()?.iter().all(|v| *v == 0.0) && zero.len() == 1;
    zero.then_some(max.id)
}

/// Replaces the convolutions of `model` that [`DirectConv`] runs on `isa`
/// with its operator (with the ReLU that follows, fused), where their
/// output rows fill at least [`MIN_LANE_USE`] of its lanes; returns the
/// names of the nodes replaced, in graph order.
pub fn replace_convolutions(model: &mut TypedModel, isa: Isa) -> Result<Vec<String>, PerceptionError> {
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
        replaced.push(name);
    }
    Ok(replaced)
}
