//! The perception network's forward and backward pass on our kernels
//! ([`crate::train_kernels`]): the five convolutions image by image, the
//! images of a batch on all cores side by side; the fully connected layers
//! on the whole batch, each on all cores; the gradients of every weight
//! into a [`NetWeights`] of the network's shapes ([`Workspace::backward`],
//! products on `gemm`), or, what training runs, each weight updated by
//! Adam as its gradient is made ([`Workspace::backward_update`]). The buffers live in
//! a [`Workspace`] kept from step to step, so a step allocates nothing.

use crate::architecture::STRIDES;
use crate::train_kernels::adam::Adam;
use crate::train_kernels::conv::{self, ConvShape};
use crate::train_kernels::dense::{self, DenseShape};
use crate::train_kernels::matmul::{matmul, Mat, Threads};
use crate::weights::{LayerWeights, NetWeights};
use rayon::prelude::*;

/// The convolutions' shapes of `w`, first to last.
pub fn conv_shapes(w: &NetWeights) -> Vec<ConvShape> {
    let (mut c, mut h, mut width) = (3, w.input.height, w.input.width);
    w.convs
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let sh = ConvShape { c, h, w: width, o: l.dims[0], k: l.dims[2], s: STRIDES[i] };
            (c, h, width) = (sh.o, sh.out_h(), sh.out_w());
            sh
        })
        .collect()
}

/// One image's buffers through the convolutions.
struct ImageBuffers {
    /// Per convolution, its patch matrix (then its gradient).
    cols: Vec<Vec<f32>>,
    /// Per convolution, its output maps after the ReLU.
    acts: Vec<Vec<f32>>,
    /// The gradient at the output of the layer being worked back through.
    dy: Vec<f32>,
    /// The gradient at its input.
    dx: Vec<f32>,
    /// Column-phase scratch of the strided convolutions.
    phases: Vec<f32>,
    /// This image's gradients of each convolution's weight and bias.
    dweights: Vec<Vec<f32>>,
    dbiases: Vec<Vec<f32>>,
}

impl ImageBuffers {
    fn sized(shapes: &[ConvShape]) -> ImageBuffers {
        let largest = shapes.iter().map(|s| s.output_len().max(s.input_len())).max().unwrap_or(0);
        ImageBuffers {
            cols: shapes.iter().map(|s| vec![0.0; s.cols_len()]).collect(),
            acts: shapes.iter().map(|s| vec![0.0; s.output_len()]).collect(),
            dy: vec![0.0; largest],
            dx: vec![0.0; largest],
            phases: Vec::new(),
            dweights: shapes.iter().map(|s| vec![0.0; s.o * s.patch()]).collect(),
            dbiases: shapes.iter().map(|s| vec![0.0; s.o]).collect(),
        }
    }

    /// The convolutions forward on the image `x`.
    fn forward(&mut self, x: &[f32], shapes: &[ConvShape], w: &NetWeights) {
        for (i, sh) in shapes.iter().enumerate() {
            let (done, rest) = self.acts.split_at_mut(i);
            let input = if i == 0 { x } else { &done[i - 1] };
            conv::forward(input, sh, &w.convs[i].weight, &w.convs[i].bias, &mut self.cols[i], &mut rest[0], &mut self.phases);
        }
    }

    /// The convolutions backward, from the gradient at the last one's output in `dy`.
    fn backward(&mut self, shapes: &[ConvShape], w: &NetWeights) {
        for i in (0..shapes.len()).rev() {
            let dx = (i > 0).then_some(&mut self.dx[..]);
            conv::backward(
                &shapes[i],
                &w.convs[i].weight,
                &self.acts[i],
                &mut self.dy,
                &mut self.cols[i],
                &mut self.dweights[i],
                &mut self.dbiases[i],
                dx,
                &mut self.phases,
            );
            std::mem::swap(&mut self.dy, &mut self.dx);
        }
    }

    fn last(&self) -> &[f32] {
        self.acts.last().map(Vec::as_slice).unwrap_or(&[])
    }
}

/// The fully connected layers forward on `n` rows: `h[0]` holds the
/// flattened maps; `h[j + 1]` gets layer j's output after ReLU and its
/// dropout mask, `out` the output layer's.
fn dense_forward(w: &NetWeights, h: &mut [Vec<f32>], out: &mut Vec<f32>, masks: Option<&[Vec<f32>]>, n: usize) {
    let last = w.dense.len() - 1;
    for (j, l) in w.dense.iter().enumerate() {
        let (ins, units) = (l.dims[0], l.dims[1]);
        let (before, after) = h.split_at_mut(j + 1);
        let z = if j < last { &mut after[0] } else { &mut *out };
        z.resize(n * units, 0.0);
        dense::forward(&before[j], &l.weight, &l.bias, DenseShape { n, ins, outs: units }, z);
        if j == last {
            continue;
        }
        let mask = masks.and_then(|m| m.get(j));
        for (i, v) in z.iter_mut().enumerate() {
            let a = if *v <= 0.0 { 0.0 } else { *v };
            *v = mask.map_or(a, |m| a * m[i]);
        }
    }
}

/// `bias = ` the column sums of `dz` (`[n, bias.len()]`): a dense layer's bias gradient.
fn column_sums(dz: &[f32], bias: &mut [f32]) {
    bias.fill(0.0);
    for row in dz.chunks_exact(bias.len()) {
        bias.iter_mut().zip(row).for_each(|(b, d)| *b += d);
    }
}

/// Buffers and gradients of training steps, kept from one to the next.
pub struct Workspace {
    shapes: Vec<ConvShape>,
    images: Vec<ImageBuffers>,
    /// Inputs of the dense layers: the flattened maps, then each hidden layer's output.
    h: Vec<Vec<f32>>,
    out: Vec<f32>,
    masks: Option<Vec<Vec<f32>>>,
    dz: Vec<f32>,
    dh: Vec<f32>,
    grads: NetWeights,
    n: usize,
}

impl Workspace {
    /// Buffers for the network `w`. The dense layers' weight gradients are
    /// made by [`Workspace::backward`] only: training's fused pass never
    /// holds them (fc0's alone is 114 MB at 180x320).
    pub fn new(w: &NetWeights) -> Workspace {
        let zeros = |l: &LayerWeights, weight: usize| LayerWeights {
            weight: vec![0.0; weight],
            dims: l.dims.clone(),
            bias: vec![0.0; l.bias.len()],
        };
        let grads = NetWeights {
            input: w.input,
            convs: w.convs.iter().map(|l| zeros(l, l.weight.len())).collect(),
            dense: w.dense.iter().map(|l| zeros(l, 0)).collect(),
        };
        Workspace {
            shapes: conv_shapes(w),
            images: Vec::new(),
            h: vec![Vec::new(); w.dense.len()],
            out: Vec::new(),
            masks: None,
            dz: Vec::new(),
            dh: Vec::new(),
            grads,
            n: 0,
        }
    }

    /// The network's outputs for `n` images `x` (3 x H x W each), with a
    /// dropout mask per hidden dense layer (`[n, units]`, scaled), kept for
    /// [`Workspace::backward`] or [`Workspace::backward_update`].
    pub fn forward(&mut self, w: &NetWeights, x: &[f32], n: usize, masks: Option<Vec<Vec<f32>>>) -> &[f32] {
        let pixels = w.input.pixels();
        assert_eq!(x.len(), n * pixels, "{n} images of {pixels} values");
        while self.images.len() < n {
            self.images.push(ImageBuffers::sized(&self.shapes));
        }
        let shapes = &self.shapes;
        self.images[..n].par_iter_mut().zip(x.par_chunks_exact(pixels)).for_each(|(im, x)| im.forward(x, shapes, w));
        let flat = shapes.last().map(ConvShape::output_len).unwrap_or(0);
        self.h[0].resize(n * flat, 0.0);
        for (row, im) in self.h[0].chunks_exact_mut(flat).zip(&self.images) {
            row.copy_from_slice(im.last());
        }
        self.masks = masks;
        dense_forward(w, &mut self.h, &mut self.out, self.masks.as_deref(), n);
        self.n = n;
        &self.out
    }

    /// The gradients of every weight, given the loss's gradient `dout`
    /// (`[n, outputs]`) at the outputs of the last [`Workspace::forward`].
    pub fn backward(&mut self, w: &NetWeights, dout: &[f32]) -> &NetWeights {
        let n = self.n;
        let last = w.dense.len() - 1;
        self.dz.clear();
        self.dz.extend_from_slice(&dout[..n * w.outputs()]);
        for j in (0..=last).rev() {
            let l = &w.dense[j];
            let (ins, units) = (l.dims[0], l.dims[1]);
            let g = &mut self.grads.dense[j];
            g.weight.resize(ins * units, 0.0);
            matmul(&mut g.weight, Mat::transposed(&self.h[j], ins, n), Mat::rows(&self.dz, n, units), false, Threads::All);
            column_sums(&self.dz, &mut g.bias);
            self.dh.resize(n * ins, 0.0);
            matmul(&mut self.dh, Mat::rows(&self.dz, n, units), Mat::transposed(&l.weight, units, ins), false, Threads::All);
            if j > 0 {
                self.relu_mask_back(j);
            }
        }
        self.conv_backward(w);
        &self.grads
    }

    /// The backward pass of the last [`Workspace::forward`] with every
    /// weight updated by one step of `adam` (what [`Workspace::backward`]
    /// and [`Adam::step`] do, in fewer passes through memory): each dense
    /// layer's gradient and update row by row in one pass
    /// ([`dense::backward_update`]), the input's gradient taken with the
    /// weights before it; the convolutions' updates once their gradients
    /// are summed. Adam's tensors are every layer's weight and bias, in
    /// [`NetWeights::all`]'s order.
    pub fn backward_update(&mut self, w: &mut NetWeights, dout: &[f32], adam: &mut Adam, learning_rate: f64) {
        let n = self.n;
        let sizes: Vec<usize> = w.all().flat_map(|l| [l.weight.len(), l.bias.len()]).collect();
        let step = adam.begin(learning_rate, &sizes);
        let (convs, last) = (w.convs.len(), w.dense.len() - 1);
        self.dz.clear();
        self.dz.extend_from_slice(&dout[..n * w.outputs()]);
        for j in (0..=last).rev() {
            let l = &mut w.dense[j];
            let (ins, units) = (l.dims[0], l.dims[1]);
            let g = &mut self.grads.dense[j];
            column_sums(&self.dz, &mut g.bias);
            self.dh.resize(n * ins, 0.0);
            let index = 2 * (convs + j);
            let (m, v) = adam.moments_mut(index);
            dense::backward_update(&self.h[j], &self.dz, DenseShape { n, ins, outs: units }, &mut l.weight, m, v, &step, &mut self.dh);
            adam.apply(&step, index + 1, &mut l.bias, &g.bias);
            if j > 0 {
                self.relu_mask_back(j);
            }
        }
        self.conv_backward(w);
        for (i, (layer, g)) in w.convs.iter_mut().zip(&self.grads.convs).enumerate() {
            adam.apply(&step, 2 * i, &mut layer.weight, &g.weight);
            adam.apply(&step, 2 * i + 1, &mut layer.bias, &g.bias);
        }
    }

    /// `dz` at the output of dense layer `j - 1` from `dh`, the gradient
    /// at its ReLU's and dropout mask's far side.
    fn relu_mask_back(&mut self, j: usize) {
        let mask = self.masks.as_ref().and_then(|m| m.get(j - 1));
        self.dz.resize(self.dh.len(), 0.0);
        for (i, (dz, (dh, h))) in self.dz.iter_mut().zip(self.dh.iter().zip(&self.h[j])).enumerate() {
            *dz = if *h > 0.0 { dh * mask.map_or(1.0, |m| m[i]) } else { 0.0 };
        }
    }

    /// The convolutions' backward pass from the gradient at the flattened
    /// maps (`dh`), image by image on all cores; their gradients summed in
    /// image order into `grads`.
    fn conv_backward(&mut self, w: &NetWeights) {
        let n = self.n;
        let flat = self.shapes.last().map(ConvShape::output_len).unwrap_or(0);
        let shapes = &self.shapes;
        self.images[..n].par_iter_mut().zip(self.dh.par_chunks_exact(flat)).for_each(|(im, d)| {
            im.dy[..flat].copy_from_slice(d);
            im.backward(shapes, w);
        });
        for (l, g) in self.grads.convs.iter_mut().enumerate() {
            g.weight.fill(0.0);
            g.bias.fill(0.0);
            for im in &self.images[..n] {
                g.weight.iter_mut().zip(&im.dweights[l]).for_each(|(a, b)| *a += b);
                g.bias.iter_mut().zip(&im.dbiases[l]).for_each(|(a, b)| *a += b);
            }
        }
    }
}

/// The network's outputs for `n` images `x`, in inference mode (no
/// dropout), without a workspace: each thread keeps one image's buffers.
pub fn infer(w: &NetWeights, x: &[f32], n: usize) -> Vec<f32> {
    let pixels = w.input.pixels();
    assert_eq!(x.len(), n * pixels, "{n} images of {pixels} values");
    let shapes = conv_shapes(w);
    let flat = shapes.last().map(ConvShape::output_len).unwrap_or(0);
    let mut h = vec![Vec::new(); w.dense.len()];
    h[0] = vec![0.0; n * flat];
    h[0].par_chunks_exact_mut(flat).zip(x.par_chunks_exact(pixels)).for_each_init(
        || ImageBuffers::sized(&shapes),
        |im, (row, x)| {
            im.forward(x, &shapes, w);
            row.copy_from_slice(im.last());
        },
    );
    let mut out = Vec::new();
    dense_forward(w, &mut h, &mut out, None, n);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::architecture::{InputSize, FC};
    use crate::net::PerceptionNet;
    use burn::module::Param;
    use burn::tensor::{Device, Tensor, TensorData};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Ours against burn's, within 1e-4 of the tensor's largest value.
    fn close(ours: &[f32], burn: &[f32], what: &str) {
        assert_eq!(ours.len(), burn.len(), "{what}: sizes");
        let largest = burn.iter().fold(0f32, |m, v| m.max(v.abs()));
        for (i, (a, b)) in ours.iter().zip(burn).enumerate() {
            assert!((a - b).abs() <= 1e-4 * largest + 1e-8, "{what}[{i}]: ours {a}, burn {b} (largest {largest})");
        }
    }

    fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().expect("f32 values")
    }

    fn grad<const D: usize>(p: &Param<Tensor<D>>, g: &burn::tensor::Gradients) -> Vec<f32> {
        values(p.val().grad(g).expect("a gradient"))
    }

    #[test]
    fn forward_and_gradients_of_every_layer_equal_burns_autodiff() {
        // The real layers (filters, kernels, strides, dense widths) on two
        // small inputs, one of odd size; with and without dropout masks;
        // the car's outputs and the UAV's.
        for (input, outputs, dropout, n) in
            [(InputSize { height: 64, width: 96 }, 10, true, 3), (InputSize { height: 67, width: 101 }, 15, false, 2)]
        {
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let mut w = NetWeights::new(input, outputs, &mut rng).unwrap();
            w.all_mut().for_each(|l| l.bias.iter_mut().for_each(|b| *b = rng.random_range(-0.1..0.1)));
            let x: Vec<f32> = (0..n * input.pixels()).map(|_| rng.random()).collect();
            let masks: Option<Vec<Vec<f32>>> =
                dropout.then(|| FC.iter().map(|u| (0..n * u).map(|_| if rng.random_bool(0.5) { 2.0 } else { 0.0 }).collect()).collect());
            let dout: Vec<f32> = (0..n * outputs).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut work = Workspace::new(&w);
            let out = work.forward(&w, &x, n, masks.clone()).to_vec();
            let grads = work.backward(&w, &dout).clone();

            let device = Device::flex().autodiff();
            let net = PerceptionNet::of(&w, &device);
            let xt: Tensor<4> = Tensor::from_data(TensorData::new(x.clone(), [n, 3, input.height, input.width]), &device);
            let keep: Option<Vec<Tensor<2>>> =
                masks.map(|m| m.into_iter().zip(FC).map(|(m, u)| Tensor::from_data(TensorData::new(m, [n, u]), &device)).collect());
            let o = net.forward(xt, keep.as_deref());
            close(&out, &values(o.clone()), &format!("{input} outputs"));
            // sum(outputs * dout): its gradient at the outputs is dout.
            let d: Tensor<2> = Tensor::from_data(TensorData::new(dout, [n, outputs]), &device);
            let g = (o * d).sum().backward();
            for (i, c) in net.convs.iter().enumerate() {
                close(&grads.convs[i].weight, &grad(&c.weight, &g), &format!("{input} conv{i}.weight"));
                close(&grads.convs[i].bias, &grad(c.bias.as_ref().unwrap(), &g), &format!("{input} conv{i}.bias"));
            }
            for (j, l) in net.fcs.iter().chain([&net.out]).enumerate() {
                close(&grads.dense[j].weight, &grad(&l.weight, &g), &format!("{input} dense{j}.weight"));
                close(&grads.dense[j].bias, &grad(l.bias.as_ref().unwrap(), &g), &format!("{input} dense{j}.bias"));
            }
            // Inference: the same outputs as the training pass without masks.
            let plain = infer(&w, &x, n);
            let mut fresh = Workspace::new(&w);
            close(&plain, fresh.forward(&w, &x, n, None), &format!("{input} inference"));
        }
    }

    #[test]
    fn the_fused_backward_pass_updates_every_weight_as_gradients_then_adam_do() {
        let input = InputSize { height: 64, width: 96 };
        let (n, outputs) = (4, 10);
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let w = NetWeights::new(input, outputs, &mut rng).unwrap();
        let x: Vec<f32> = (0..n * input.pixels()).map(|_| rng.random()).collect();
        let masks: Vec<Vec<f32>> = FC.iter().map(|u| (0..n * u).map(|_| if rng.random_bool(0.5) { 2.0 } else { 0.0 }).collect()).collect();
        let dout: Vec<f32> = (0..n * outputs).map(|_| rng.random_range(-1.0..1.0)).collect();
        let lr = 1e-3;
        // Two steps each way, the same gradient at the outputs.
        let (mut plain, mut fused) = (w.clone(), w.clone());
        let (mut plain_adam, mut fused_adam) = (Adam::default(), Adam::default());
        let (mut a, mut b) = (Workspace::new(&w), Workspace::new(&w));
        for _ in 0..2 {
            a.forward(&plain, &x, n, Some(masks.clone()));
            let grads = a.backward(&plain, &dout).clone();
            let params: Vec<&mut [f32]> = plain.all_mut().flat_map(|l| [&mut l.weight[..], &mut l.bias[..]]).collect();
            plain_adam.step(lr, params, grads.all().flat_map(|l| [&l.weight[..], &l.bias[..]]).collect());
            b.forward(&fused, &x, n, Some(masks.clone()));
            b.backward_update(&mut fused, &dout, &mut fused_adam, lr);
        }
        // Within 2% of Adam's reach over the two steps (a gradient near zero
        // rounds differently in the two sums).
        for (i, (p, f)) in plain.all().zip(fused.all()).enumerate() {
            for (u, v) in p.weight.iter().chain(&p.bias).zip(f.weight.iter().chain(&f.bias)) {
                assert!((u - v).abs() <= 0.02 * 2.0 * lr as f32, "layer {i}: {u} (gradients, then Adam) vs {v} (fused)");
            }
        }
        assert_ne!(plain, w, "the weights moved");
    }
}
