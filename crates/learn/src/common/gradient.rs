//! A [`SlotMlp`]'s gradient on the host, to the bit what Burn's autodiff on
//! flex computes, for a training step whose loss Burn differentiates only
//! down to the network's outputs.
//!
//! Through Burn's autodiff, one gradient step of a small bank is some sixty
//! tensor operations forward and back, each allocating and filling its
//! output, and the graph's bookkeeping besides: `perf` of a DQN training at
//! 4 × 10 put more than half its time there (`docs/DECISIONS.md`, "The
//! default grid"). [`HostSlotMlp::forward_taped`] runs the forward pass on
//! the host and keeps what the backward pass reads; [`HostSlotMlp::backward`]
//! takes the gradient of the outputs (from Burn, which differentiates the
//! loss on a leaf holding them) and returns every parameter's gradient.
//!
//! Burn's bits, operation by operation (burn-autodiff 0.22, burn-flex, `gemm`
//! 0.19; see [`inference`](super::inference) for the products):
//! - a layer `z = x · W + b`: `∂W = xᵀ · ∂z` and `∂x = ∂z · Wᵀ` are `gemm`
//!   products, each output one FMA chain from zero over the depth in order;
//!   a depth over 512 runs in blocks of 512 (`gemm` takes `kc = min(k, 512)`
//!   when both other sides are at most 64), whose chains are added in order;
//!   `∂b` is burn-flex's `sum_dim` over the rows, from zero in row order;
//! - ReLU passes the gradient where its input is NaN or positive and writes
//!   `+0` elsewhere (`relu_backward`);
//! - the slot sum hands every slot `ones × sum_dim(∂pooled)` over an axis
//!   of one, that is `0 + ∂pooled`;
//! - slicing and concatenation move values without arithmetic.
//!
//! Where a product would take another `gemm` kernel (a depth of one or two,
//! a single row or column, the dot-product kernel of at most 256 outputs
//! whose operands are both contiguous in the depth, or a depth over 512 with
//! a side over 64), [`HostSlotMlp::trains`] says no and the caller
//! differentiates through Burn. A test compares every gradient's bits with
//! Burn's.

use std::borrow::Cow;

use burn::module::{Module, Param};
use burn::optim::GradientsParams;
use burn::tensor::{Device, Gradients, Tensor, TensorData};

use super::inference::{Bias, Chain, HostSlotMlp, MAX_DEPTH, PAD, dense, padded, panels};
use super::network::{SlotLayout, SlotMlp};

/// `gemm`'s depth block where both other sides are at most 64.
const DEPTH_BLOCK: usize = 512;
/// Sides at most this long get [`DEPTH_BLOCK`] (`gemm`'s small-size path).
const SMALL_SIDE: usize = 64;
/// `gemm` takes its dot-product kernel for at most this many outputs when
/// both operands are contiguous in the depth (`∂x = ∂z · Wᵀ` is).
const HORIZONTAL_OUTPUTS: usize = 256;

/// What the backward pass reads of a forward pass over `rows` rows per
/// group, besides the observations.
#[derive(Clone, Debug)]
pub(crate) struct Tape {
    rows: usize,
    /// Each layer's input `[G, rows, input]`. Past the first, these are the
    /// hidden layers' outputs after ReLU, which pass ReLU's gradient exactly
    /// where the inputs to ReLU did: `relu(z)` is NaN or positive exactly
    /// where `z` is.
    inputs: Vec<Vec<f32>>,
}

/// Every parameter's gradient, in the shapes of the parameters: the
/// encoder's weight `[G, width, hidden]`, then per layer the weight
/// `[G, input, output]` and the bias `[G, 1, output]`.
#[derive(Clone, Debug)]
pub(crate) struct HostGrads {
    pub(crate) encoder: Option<Vec<f32>>,
    pub(crate) weights: Vec<Vec<f32>>,
    pub(crate) biases: Vec<Vec<f32>>,
}

impl HostSlotMlp {
    /// Whether [`HostSlotMlp::backward`] gives Burn's bits for a batch of
    /// `rows` rows per group (see the module documentation).
    pub(crate) fn trains(&self, rows: usize) -> bool {
        // `∂W = xᵀ · ∂z`: depth `depth`, sides `m × n`.
        let weight_ok = |depth: usize, m: usize, n: usize| {
            depth >= 3 && (depth <= MAX_DEPTH || (m <= SMALL_SIDE && n <= SMALL_SIDE))
        };
        // `∂x = ∂z · Wᵀ`: depth `output`, `rows × input` outputs.
        let input_ok = |output: usize, input: usize| {
            (3..=MAX_DEPTH).contains(&output) && rows * input > HORIZONTAL_OUTPUTS
        };
        if rows < 2 {
            return false;
        }
        let encoder_ok = self.encoder.as_ref().is_none_or(|e| {
            weight_ok(rows * e.layout.slots, e.layout.width, e.hidden)
                && e.hidden >= 2
                && e.layout.width <= MAX_WIDTH
        });
        let layers_ok = self.layers.iter().enumerate().all(|(i, layer)| {
            let needs_input = i > 0 || self.encoder.is_some();
            weight_ok(rows, layer.input, layer.output)
                && (!needs_input || input_ok(layer.output, layer.input))
        });
        encoder_ok && layers_ok
    }

    /// [`HostSlotMlp::forward`] that also keeps what
    /// [`HostSlotMlp::backward`] reads. The outputs are the same bits.
    pub(crate) fn forward_taped(&self, obs: &[f32], rows: usize) -> (Vec<f32>, Tape) {
        let mut inputs = Vec::with_capacity(self.layers.len());
        let outputs = self.forward_keeping(obs, rows, |input| inputs.push(input));
        (outputs, Tape { rows, inputs })
    }

    /// Every parameter's gradient, given the gradient `grad` `[G, rows,
    /// outputs]` of the outputs of the forward pass of `obs` that wrote
    /// `tape`. Only where [`HostSlotMlp::trains`] holds for `tape`'s rows.
    pub(crate) fn backward(&self, obs: &[f32], tape: &Tape, grad: Vec<f32>) -> HostGrads {
        let (g, rows) = (self.groups, tape.rows);
        debug_assert!(self.trains(rows), "a batch the host does not train");
        let layers = self.layers.len();
        let mut weights = vec![Vec::new(); layers];
        let mut biases = vec![Vec::new(); layers];
        // The gradient of the current layer's pre-activation `[G, rows, output]`.
        let mut dz = grad;
        // The gradient of the encoder's pooled slots `[G, rows, hidden]`.
        let mut pooled = Vec::new();
        for i in (0..layers).rev() {
            let layer = &self.layers[i];
            let (input, output) = (layer.input, layer.output);
            assert_eq!(dz.len(), g * rows * output, "a layer's gradient");
            let stride = output.next_multiple_of(PAD);
            let dz_padded = if stride == output {
                Cow::Borrowed(&dz[..])
            } else {
                Cow::Owned(padded(&dz, g * rows, output))
            };
            let mut dw = vec![0.0; g * input * output];
            let mut db = vec![0.0; g * output];
            for group in 0..g {
                let dz_g = &dz_padded[group * rows * stride..(group + 1) * rows * stride];
                outer_sums(
                    &tape.inputs[i][group * rows * input..(group + 1) * rows * input],
                    input,
                    dz_g,
                    output,
                    depth_block(rows, input, output),
                    &mut dw[group * input * output..(group + 1) * input * output],
                );
                let sums = &mut db[group * output..(group + 1) * output];
                for row in
                    dz[group * rows * output..(group + 1) * rows * output].chunks_exact(output)
                {
                    for (s, &d) in sums.iter_mut().zip(row) {
                        *s += d;
                    }
                }
            }
            weights[i] = dw;
            biases[i] = db;
            // The gradient of this layer's input: every column below the
            // first layer, the pooled slots' columns of the first.
            let columns = match (i, &self.encoder) {
                (0, None) => break,
                (0, Some(e)) => e.layout.head..e.layout.head + e.hidden,
                _ => 0..input,
            };
            let width = columns.len();
            // `Wᵀ` restricted to `columns`, `[output, width]`, in panels.
            let first = columns.start;
            let transposed = panels(&layer.weight, g, output, width, |j, c| {
                (first + c) * output + j
            });
            let wide = width.next_multiple_of(PAD);
            let mut dx = vec![0.0; g * rows * width];
            for group in 0..g {
                dense(
                    &dz[group * rows * output..(group + 1) * rows * output],
                    output,
                    &transposed[group * output * wide..(group + 1) * output * wide],
                    Bias::None { columns: width },
                    false,
                    Chain::of(rows),
                    &mut dx[group * rows * width..(group + 1) * rows * width],
                );
            }
            if i == 0 {
                pooled = dx;
                break;
            }
            dz = dx
                .iter()
                .zip(&tape.inputs[i])
                .map(|(&d, &a)| relu_backward(a, d))
                .collect();
        }
        let encoder = self.encoder.as_ref().map(|e| {
            let (l, h) = (e.layout, e.hidden);
            let len = l.len();
            let (block, chain) = (
                depth_block(rows * l.slots, l.width, h),
                Chain::of(rows * l.slots),
            );
            let mut dw = vec![0.0; g * l.width * h];
            for group in 0..g {
                EncoderGradient {
                    obs: &obs[group * rows * len..(group + 1) * rows * len],
                    layout: l,
                    weight: &e.weight[group * l.width * h..(group + 1) * l.width * h],
                    pooled: &pooled[group * rows * h..(group + 1) * rows * h],
                    chain,
                    block,
                }
                .write(&mut dw[group * l.width * h..(group + 1) * l.width * h]);
            }
            dw
        });
        HostGrads {
            encoder,
            weights,
            biases,
        }
    }
}

impl HostGrads {
    /// The gradients in the module's visiting order: the encoder's weight,
    /// then each layer's weight and bias.
    pub(crate) fn into_ordered(self) -> Vec<Vec<f32>> {
        let mut ordered = Vec::with_capacity(1 + 2 * self.weights.len());
        ordered.extend(self.encoder);
        for (weight, bias) in self.weights.into_iter().zip(self.biases) {
            ordered.extend([weight, bias]);
        }
        ordered
    }

    /// The gradients as Burn's, keyed by `net`'s parameters, on `device`
    /// (the device of `net`'s gradient-free twin), into `grads` beside what
    /// it holds, for gradient clipping and the optimiser.
    pub(crate) fn register(self, net: &SlotMlp, device: &Device, grads: &mut GradientsParams) {
        let mut register = |param: &Param<Tensor<3>>, values: Vec<f32>| {
            let dims = param.val().dims();
            grads.register(
                param.id,
                Tensor::<3>::from_data(TensorData::new(values, dims), device),
            );
        };
        if let (Some(encoder), Some(values)) = (&net.slots, self.encoder) {
            register(&encoder.weight, values);
        }
        let layers = self.weights.into_iter().zip(self.biases);
        for (layer, (weight, bias)) in net.mlp.layers.iter().zip(layers) {
            register(&layer.weight, weight);
            register(&layer.bias, bias);
        }
    }
}

/// The widest slot whose encoder gradient the host computes (a register
/// block per slot entry).
const MAX_WIDTH: usize = 8;

/// The encoder weight's gradient `[width, hidden]` of one group: `∂W =
/// slotsᵀ · ∂z` over every slot of every row (depth `rows · slots`, in
/// blocks of `block`), where `∂z` is `0 + ∂pooled` of the slot's row through
/// ReLU at the slot's product `z = slot · W`. The products are computed
/// again, as the forward pass computed them (`chain`), instead of kept:
/// they are ten times the pooled output, and a pass over them costs more
/// than their four-term chains.
#[derive(Clone, Copy)]
struct EncoderGradient<'a> {
    /// The group's observations `[rows, len]`.
    obs: &'a [f32],
    layout: SlotLayout,
    /// The group's encoder weight `[width, hidden]`.
    weight: &'a [f32],
    /// The gradient of the pooled slots `[rows, hidden]`.
    pooled: &'a [f32],
    chain: Chain,
    block: usize,
}

impl EncoderGradient<'_> {
    /// The gradient into `out` `[width, hidden]`.
    fn write(self, out: &mut [f32]) {
        gradient_of(self, out);
    }

    /// [`EncoderGradient::write`] for slots of `W` entries: [`COLUMNS`]
    /// outputs at a time, then [`PAD`], then one.
    #[inline(always)]
    fn columns<const W: usize>(self, out: &mut [f32]) {
        let hidden = self.weight.len() / W;
        let mut j0 = 0;
        while j0 < hidden {
            j0 += match hidden - j0 {
                left if left >= COLUMNS => self.store(self.block::<W, COLUMNS>(j0), j0, out),
                left if left >= PAD => self.store(self.block::<W, PAD>(j0), j0, out),
                _ => self.store(self.block::<W, 1>(j0), j0, out),
            };
        }
    }

    /// Stores the columns `[j0, j0 + C)` of every row of `out`; returns `C`.
    #[inline(always)]
    fn store<const W: usize, const C: usize>(
        self,
        sums: [[f32; C]; W],
        j0: usize,
        out: &mut [f32],
    ) -> usize {
        let hidden = out.len() / W;
        for (k, sums) in sums.iter().enumerate() {
            out[k * hidden + j0..][..C].copy_from_slice(sums);
        }
        C
    }

    /// The columns `[j0, j0 + C)`: one chain per output over every slot,
    /// from zero in each depth block, the blocks added in order.
    #[inline(always)]
    fn block<const W: usize, const C: usize>(self, j0: usize) -> [[f32; C]; W] {
        let (layout, len) = (self.layout, self.layout.len());
        let hidden = self.weight.len() / W;
        let w: [&[f32; C]; W] = std::array::from_fn(|k| {
            self.weight[k * hidden + j0..][..C]
                .try_into()
                .expect("a full block")
        });
        let mut total = [[0.0f32; C]; W];
        let mut acc = [[0.0f32; C]; W];
        let (mut depth, mut first) = (0, true);
        let mut flush = |acc: &mut [[f32; C]; W], total: &mut [[f32; C]; W]| {
            if first {
                *total = *acc;
                first = false;
            } else {
                for (total, acc) in total.iter_mut().zip(acc.iter()) {
                    for (t, &a) in total.iter_mut().zip(acc) {
                        *t += a;
                    }
                }
            }
            *acc = [[0.0; C]; W];
        };
        let rows = self
            .obs
            .chunks_exact(len)
            .zip(self.pooled.chunks_exact(hidden));
        for (row, dp) in rows {
            let dp: &[f32; C] = dp[j0..][..C].try_into().expect("a full block");
            let slots = &row[layout.head..layout.head + layout.slots * W];
            for slot in slots.as_chunks::<W>().0 {
                if depth > 0 && depth % self.block == 0 {
                    flush(&mut acc, &mut total);
                }
                let mut z = [0.0f32; C];
                for (z, &wv) in z.iter_mut().zip(w[0]) {
                    *z = self.chain.first(slot[0], wv);
                }
                for k in 1..W {
                    for (z, &wv) in z.iter_mut().zip(w[k]) {
                        *z = slot[k].mul_add(wv, *z);
                    }
                }
                let mut dz = [0.0f32; C];
                for ((dz, &z), &d) in dz.iter_mut().zip(&z).zip(dp) {
                    *dz = relu_backward(z, 0.0 + d);
                }
                for (acc, &a) in acc.iter_mut().zip(slot) {
                    for (acc, &d) in acc.iter_mut().zip(&dz) {
                        *acc = a.mul_add(d, *acc);
                    }
                }
                depth += 1;
            }
        }
        flush(&mut acc, &mut total);
        total
    }
}

/// [`EncoderGradient::write`], compiled for AVX2 and FMA as well (the
/// same bits: every step is a fused multiply-add or an addition).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn gradient_of<'a>(pass: EncoderGradient<'a>, out: &mut [f32]) {
    match pass.layout.width {
        3 => pass.columns::<3>(out),
        4 => pass.columns::<4>(out),
        5 => pass.columns::<5>(out),
        6 => pass.columns::<6>(out),
        7 => pass.columns::<7>(out),
        8 => pass.columns::<8>(out),
        width => unreachable!("a slot of {width} entries is refused by `trains`"),
    }
}

/// A network's forward pass on the host for a training step: its outputs
/// as a leaf of Burn's autodiff graph, for Burn to differentiate the loss
/// down to, and what the host needs to go on from there.
pub(crate) struct Taped<'a> {
    host: Cow<'a, HostSlotMlp>,
    tape: Tape,
    /// The outputs `[G · rows, outputs]` reshaped to the caller's `dims`,
    /// on the autodiff device, requiring their gradient.
    pub(crate) leaf: Tensor<2>,
}

impl<'a> Taped<'a> {
    /// `net`'s outputs for `input` `[G, rows, len]` as a leaf of shape
    /// `dims` on `device` (an autodiff device), or `None` where the host
    /// would not give Burn's gradient ([`HostSlotMlp::new`],
    /// [`HostSlotMlp::trains`]); `net` may be on that autodiff device.
    pub(crate) fn new(
        net: &SlotMlp,
        input: &[f32],
        rows: usize,
        dims: [usize; 2],
        device: &Device,
    ) -> Option<Taped<'a>> {
        let host = HostSlotMlp::new(&net.valid()).filter(|host| host.trains(rows))?;
        Some(Taped::with(Cow::Owned(host), input, rows, dims, device))
    }

    /// [`Taped::new`] with the host copy made already (or borrowed from a
    /// [`HostTrainer`](super::trainer::HostTrainer)); only where
    /// [`HostSlotMlp::trains`] holds for `rows`.
    pub(crate) fn with(
        host: Cow<'a, HostSlotMlp>,
        input: &[f32],
        rows: usize,
        dims: [usize; 2],
        device: &Device,
    ) -> Taped<'a> {
        let (outputs, tape) = host.forward_taped(input, rows);
        let leaf = Tensor::<2>::from_data(TensorData::new(outputs, dims), device).require_grad();
        Taped { host, tape, leaf }
    }

    /// The leaf of `taped` where there is one, else what `burn` computes
    /// (the same outputs, through Burn's autodiff).
    pub(crate) fn leaf_or(
        taped: Option<&Taped<'_>>,
        burn: impl FnOnce() -> Tensor<2>,
    ) -> Tensor<2> {
        taped.map_or_else(burn, |taped| taped.leaf.clone())
    }

    /// Every parameter's gradient, the leaf's taken from `grads` (the
    /// backward pass of a loss that used it); `input` as given to
    /// [`Taped::new`].
    pub(crate) fn backward(self, grads: &Gradients, input: &[f32]) -> HostGrads {
        let slope = super::backend::host(
            self.leaf
                .grad(grads)
                .expect("the loss depends on the outputs"),
        );
        self.host.backward(input, &self.tape, slope)
    }
}

/// burn-flex's `relu_backward`: the gradient where the input is NaN or
/// positive, `+0` elsewhere.
#[inline(always)]
fn relu_backward(input: f32, grad: f32) -> f32 {
    if input.is_nan() || input > 0.0 {
        grad
    } else {
        0.0
    }
}

/// `gemm`'s depth block for `∂W = xᵀ · ∂z` of depth `depth` and sides
/// `m × n` (only where [`HostSlotMlp::trains`] admits it).
fn depth_block(depth: usize, m: usize, n: usize) -> usize {
    if m <= SMALL_SIDE && n <= SMALL_SIDE {
        depth.min(DEPTH_BLOCK)
    } else {
        depth
    }
}

/// Output columns per register block of [`outer_sums`].
const COLUMNS: usize = 16;
/// Output rows per register block of [`outer_sums`].
const ROWS: usize = 4;

/// `out = xᵀ · d` for `x` `[depth, m]` and `d` `[depth, stride]` (zeros
/// beyond `n` columns), `out` `[m, n]`: each output one FMA chain from zero
/// over each block of `block` depth rows, in order, the blocks' chains added
/// in order (`gemm`'s depth blocks).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn outer_sums(x: &[f32], m: usize, d: &[f32], n: usize, block: usize, out: &mut [f32]) {
    let depth = x.len() / m;
    let stride = d.len() / depth;
    debug_assert_eq!(out.len(), m * n);
    let mut i0 = 0;
    while i0 < m {
        if m - i0 >= ROWS {
            outer_rows::<ROWS>(x, m, i0, d, stride, n, block, out);
            i0 += ROWS;
        } else {
            outer_rows::<1>(x, m, i0, d, stride, n, block, out);
            i0 += 1;
        }
    }
}

/// Output rows `i0 .. i0 + R` of [`outer_sums`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn outer_rows<const R: usize>(
    x: &[f32],
    m: usize,
    i0: usize,
    d: &[f32],
    stride: usize,
    n: usize,
    block: usize,
    out: &mut [f32],
) {
    let mut j0 = 0;
    while j0 < n {
        let width = (n - j0).min(COLUMNS);
        if stride - j0 >= COLUMNS {
            let sums = outer_block::<R, COLUMNS>(x, m, i0, d, stride, j0, block);
            for (r, sums) in sums.iter().enumerate() {
                out[(i0 + r) * n + j0..][..width].copy_from_slice(&sums[..width]);
            }
            j0 += COLUMNS;
        } else {
            let sums = outer_block::<R, PAD>(x, m, i0, d, stride, j0, block);
            let width = width.min(PAD);
            for (r, sums) in sums.iter().enumerate() {
                out[(i0 + r) * n + j0..][..width].copy_from_slice(&sums[..width]);
            }
            j0 += PAD;
        }
    }
}

/// The chains of outputs `[i0, i0 + R) × [j0, j0 + C)` of [`outer_sums`].
#[inline(always)]
fn outer_block<const R: usize, const C: usize>(
    x: &[f32],
    m: usize,
    i0: usize,
    d: &[f32],
    stride: usize,
    j0: usize,
    block: usize,
) -> [[f32; C]; R] {
    let depth = x.len() / m;
    let mut total = [[0.0f32; C]; R];
    let mut start = 0;
    while start < depth {
        let end = (start + block).min(depth);
        let mut acc = [[0.0f32; C]; R];
        for k in start..end {
            let dk: &[f32; C] = d[k * stride + j0..][..C].try_into().expect("a padded row");
            let xk = &x[k * m + i0..][..R];
            for (acc, &a) in acc.iter_mut().zip(xk) {
                for (acc, &dv) in acc.iter_mut().zip(dk) {
                    *acc = a.mul_add(dv, *acc);
                }
            }
        }
        if start == 0 {
            total = acc;
        } else {
            for (total, acc) in total.iter_mut().zip(&acc) {
                for (t, &a) in total.iter_mut().zip(acc) {
                    *t += a;
                }
            }
        }
        start = end;
    }
    total
}

#[cfg(test)]
pub(super) mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::common::backend::{Backend, host};
    use crate::common::network::{Activation, BankShape, SlotLayout};
    use pursuit_env::SimRng;

    /// DQN's observation at 4 × 10: own cell, ten slots of four, five blocked flags.
    pub(in crate::common) const DQN_LAYOUT: SlotLayout = SlotLayout {
        head: 2,
        slots: 10,
        width: 4,
        tail: 5,
    };

    fn uniform(rng: &mut SimRng, n: usize) -> Vec<f32> {
        (0..n).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect()
    }

    fn bits(values: &[f32]) -> Vec<u32> {
        values.iter().map(|x| x.to_bits()).collect()
    }

    /// The host's gradients are Burn's autodiff gradients to the bit, on
    /// DQN's shapes (a depth of 1,280 in the encoder: three depth blocks),
    /// MAPPO's (the actors' encoder two blocks deep, the critic without an
    /// encoder) and on odd ones (widths off a block, one group, no encoder, no
    /// tail), with empty slots, exact and negative zeros in the inputs and
    /// in the outputs' gradient. A chain summed in another order, a block
    /// boundary elsewhere or a bias summed from another start would change
    /// some last bit.
    #[test]
    fn the_host_gradient_is_burns_to_the_bit() {
        if !super::super::inference::fma_kernels() {
            eprintln!("no AVX2 and FMA here: the host gradient is not used");
            return;
        }
        let device: Device = Backend::Flex.device();
        let train = device.clone().autodiff();
        let mut rng = SimRng::seed_from_u64(21);
        let dqn = DQN_LAYOUT;
        // MAPPO's actors at 4 × 10: a head of own cell, identity and the
        // other spiders, slots of five; 64 rows give a depth of 640 in the
        // encoder, two blocks.
        let mappo = SlotLayout {
            head: 12,
            slots: 10,
            width: 5,
            tail: 5,
        };
        // (encoder, groups, hidden, outputs, rows, input width without an encoder)
        let cases = [
            (Some((dqn, 32)), 4, vec![64, 64], 5, 128, 0),
            (Some((dqn, 32)), 1, vec![64, 64], 5, 60, 0),
            // Just above the dot-product kernel's 256 outputs (7 × 39).
            (Some((dqn, 32)), 2, vec![64, 64], 5, 7, 0),
            (Some((mappo, 32)), 4, vec![64, 64], 5, 64, 0),
            (
                Some((
                    SlotLayout {
                        head: 3,
                        slots: 7,
                        width: 3,
                        tail: 0,
                    },
                    20,
                )),
                3,
                vec![24, 9],
                5,
                37,
                0,
            ),
            (None, 2, vec![64, 64], 5, 128, 47),
            // MAPPO's critic at 4 × 10: the global state, a value per spider.
            (None, 1, vec![64, 64], 4, 64, 119),
        ];
        for (slots, groups, hidden, output, rows, plain) in cases {
            let len = slots.map_or(plain, |(l, _): (SlotLayout, usize)| l.len());
            let shape = BankShape {
                groups,
                input: slots.map_or(len, |(l, h)| l.head + l.tail + h),
                hidden,
                output,
                activation: Activation::Relu,
            };
            let mut net = SlotMlp::init(slots, &shape, 1.0, &mut rng, &train);
            for layer in &mut net.mlp.layers {
                let [g, _, out] = layer.bias.dims();
                let mut values = uniform(&mut rng, g * out);
                values.iter_mut().step_by(7).for_each(|b| *b = -0.0);
                layer.bias = Param::from_data(TensorData::new(values, [g, 1, out]), &train);
            }
            let mut obs = uniform(&mut rng, groups * rows * len);
            obs.iter_mut().step_by(11).for_each(|x| *x = 0.0);
            obs.iter_mut().skip(5).step_by(13).for_each(|x| *x = -0.0);
            if let Some((l, _)) = slots {
                for row in obs.chunks_exact_mut(len) {
                    let empty = rng.random_range(0..=l.slots);
                    row[l.head + (l.slots - empty) * l.width..l.head + l.slots * l.width].fill(0.0);
                }
            }
            let mut grad = uniform(&mut rng, groups * rows * output);
            grad.iter_mut().step_by(5).for_each(|x| *x = 0.0);
            grad.iter_mut().skip(2).step_by(9).for_each(|x| *x = -0.0);

            let input =
                Tensor::<3>::from_data(TensorData::new(obs.clone(), [groups, rows, len]), &train);
            let upstream = Tensor::<3>::from_data(
                TensorData::new(grad.clone(), [groups, rows, output]),
                &train,
            );
            let burn_out = net.forward(input);
            let burn_values = host(burn_out.clone().inner());
            let grads = (burn_out * upstream).sum().backward();

            let host_net = HostSlotMlp::new(&net.valid()).expect("a supported network");
            assert!(host_net.trains(rows), "{rows} rows");
            let (values, tape) = host_net.forward_taped(&obs, rows);
            assert_eq!(bits(&values), bits(&burn_values), "forward, {rows} rows");
            let ours = host_net.backward(&obs, &tape, grad.clone());

            let what = format!("{groups} groups, {rows} rows, encoder {slots:?}");
            if let Some(encoder) = &net.slots {
                let burn = host(encoder.weight.val().grad(&grads).expect("a gradient"));
                assert_eq!(
                    bits(ours.encoder.as_ref().expect("an encoder")),
                    bits(&burn),
                    "encoder, {what}"
                );
            }
            for (i, layer) in net.mlp.layers.iter().enumerate() {
                let weight = host(layer.weight.val().grad(&grads).expect("a gradient"));
                assert_eq!(bits(&ours.weights[i]), bits(&weight), "weight {i}, {what}");
                let bias = host(layer.bias.val().grad(&grads).expect("a gradient"));
                assert_eq!(bits(&ours.biases[i]), bits(&bias), "bias {i}, {what}");
            }
        }
    }

    /// Batches whose products `gemm` computes with other kernels are left
    /// to Burn.
    #[test]
    fn batches_of_other_kernels_stay_with_burn() {
        if !super::super::inference::fma_kernels() {
            return;
        }
        let device: Device = Backend::Flex.device();
        let mut rng = SimRng::seed_from_u64(4);
        let layout = DQN_LAYOUT;
        let shape = BankShape {
            groups: 2,
            input: 2 + 5 + 32,
            hidden: vec![64, 64],
            output: 5,
            activation: Activation::Relu,
        };
        let net = SlotMlp::init(Some((layout, 32)), &shape, 1.0, &mut rng, &device);
        let host_net = HostSlotMlp::new(&net).expect("a supported network");
        assert!(host_net.trains(128));
        assert!(!host_net.trains(1), "one row is gemv");
        // The first layer's `∂x` has `rows × 39` outputs.
        assert!(
            !host_net.trains(6),
            "234 outputs are the dot-product kernel's"
        );
        assert!(host_net.trains(7), "273 outputs are the matrix kernel's");
    }
}
