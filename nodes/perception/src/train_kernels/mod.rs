//! Training kernels of our own for the perception CNN, which burn's CPU
//! backend trained at less than half of PyTorch's speed: matrix products on
//! the `gemm` crate ([`matmul`]), the convolution as im2col and products,
//! one image per core ([`conv`]), the fully connected layers of a small
//! batch with the weights streamed once and updated where their gradient
//! is made ([`dense`]), and Adam as burn computes it ([`adam`]).
//! [`crate::backprop`] puts them together into the network's training step.

pub mod adam;
pub mod conv;
pub mod dense;
pub mod matmul;
