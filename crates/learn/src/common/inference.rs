//! A [`SlotMlp`]'s forward pass on the host, to the bit what Burn's flex
//! backend computes, for the action values and logits that need no gradient.
//!
//! Through Burn, one forward pass of a small bank is some twenty tensor
//! operations, each allocating, zeroing and filling its output. The slot
//! encoder's are the costly ones: its `[G, R · slots, width]` product has
//! only `width` (3 or 4) terms per output, so the copy of the slots out of
//! the observation, the zeroing, the activation and the sum over slots are
//! each a pass over an array ten times the size of the encoded observation.
//! `perf` of a DQN training at 4 × 10 put a third of its time in the two
//! gradient-free forward passes of each update (`docs/DECISIONS.md`, "The
//! default grid", 2026-12-21). [`HostSlotMlp`] does the same arithmetic in
//! one pass per layer over host vectors, and the encoder in one pass.
//!
//! It is Burn's result to the bit, not an approximation of it, where Burn's
//! matrix product is `gemm`'s FMA kernel (flex on an x86-64 processor with
//! AVX2 and FMA: macerator's `V3`, [`kernels`](super::backend::kernels)):
//! - `gemm` (0.19) computes each output of a product whose depth `k` is at
//!   most 512 (one depth block: `kc ≥ min(k, 512)` whatever the caches) as
//!   one accumulator, starting from zero, updated by one fused multiply-add
//!   per term in the order of `k`, and stores it as `1 · acc`;
//! - a product of one row goes to its `gemv` kernel, whose chain starts
//!   with the product of the first terms instead (the same value but for
//!   the sign of a zero), and the host does the same there ([`Chain`]);
//! - depths of one or two and single columns go to kernels that round
//!   otherwise (`gevv`, another `gemv`): [`HostSlotMlp::new`] refuses
//!   networks with such layers;
//! - the bias is one rounded addition, ReLU is burn-flex's (`x` where `x`
//!   is NaN or positive, `+0` otherwise), and the sum over slots is
//!   burn-flex's `sum_dim` over a middle axis: each output starts at zero
//!   and adds the slots in order.
//!
//! Where one of these does not hold (ndarray, `tanh`, another processor),
//! there is no host network and the caller goes through Burn. A test
//! compares the bits with Burn's forward pass on the shapes this crate uses.

use burn::tensor::Tensor;

use super::backend::{Backend, host};
use super::network::{Activation, SlotLayout, SlotMlp};

/// The deepest product computed on the host: `gemm`'s smallest depth block.
pub(super) const MAX_DEPTH: usize = 512;

/// A copy of a [`SlotMlp`]'s weights on the host; see the module documentation.
#[derive(Clone, Debug)]
pub(crate) struct HostSlotMlp {
    pub(super) groups: usize,
    pub(super) encoder: Option<HostEncoder>,
    pub(super) layers: Vec<HostLayer>,
}

/// The slot encoder's weight `[G, width, hidden]` and layout.
#[derive(Clone, Debug)]
pub(super) struct HostEncoder {
    pub(super) layout: SlotLayout,
    pub(super) hidden: usize,
    pub(super) weight: Vec<f32>,
}

/// One layer of the bank: weight `[G, input, output]`, the same in
/// [`dense`]'s panels (each row padded with zeros from `output` to
/// `stride`, the next multiple of [`PAD`]), bias `[G, output]`.
#[derive(Clone, Debug)]
pub(super) struct HostLayer {
    pub(super) input: usize,
    pub(super) output: usize,
    pub(super) weight: Vec<f32>,
    /// `weight` in [`dense`]'s panel order ([`panels`]).
    pub(super) panels: Vec<f32>,
    pub(super) bias: Vec<f32>,
}

impl HostSlotMlp {
    /// A host copy of `net`, or `None` where the host would not compute
    /// Burn's bits (see the module documentation): a network on another
    /// backend than flex, `tanh`, a processor without AVX2 and FMA, or a layer whose
    /// product `gemm` computes with another kernel.
    pub(crate) fn new(net: &SlotMlp) -> Option<HostSlotMlp> {
        let device = net.mlp.layers.first()?.weight.val().device();
        let supported = device == Backend::Flex.device()
            && net.mlp.activation == Activation::Relu
            && fma_kernels()
            && net
                .slots
                .as_ref()
                .is_none_or(|s| s.activation == Activation::Relu);
        if !supported {
            return None;
        }
        let depth_ok = |k: usize, n: usize| (3..=MAX_DEPTH).contains(&k) && n >= 2;
        let encoder = match &net.slots {
            Some(slots) => {
                let [_, width, hidden] = slots.weight.dims();
                if !depth_ok(width, hidden) {
                    return None;
                }
                Some(HostEncoder {
                    layout: slots.layout,
                    hidden,
                    weight: host(slots.weight.val()),
                })
            }
            None => None,
        };
        let mut layers = Vec::with_capacity(net.mlp.layers.len());
        let mut groups = 0;
        for layer in &net.mlp.layers {
            let [g, input, output] = layer.weight.dims();
            if !depth_ok(input, output) {
                return None;
            }
            groups = g;
            layers.push(HostLayer {
                input,
                output,
                weight: host(layer.weight.val()),
                panels: Vec::new(),
                bias: host(layer.bias.val()),
            });
        }
        let mut host = HostSlotMlp {
            groups,
            encoder,
            layers,
        };
        host.refresh_panels();
        Some(host)
    }

    /// Every layer's [`dense`] panels from its weight, after a change of
    /// the weights.
    pub(super) fn refresh_panels(&mut self) {
        for layer in &mut self.layers {
            let output = layer.output;
            // Into the layer's buffer: a trainer refreshes after every step.
            panels_into(
                &mut layer.panels,
                &layer.weight,
                self.groups,
                layer.input,
                output,
                |k, j| k * output + j,
            );
        }
    }

    /// The parameters' values in their module's visiting order: the
    /// encoder's weight, then each layer's weight and bias.
    pub(super) fn params(&self) -> impl Iterator<Item = &Vec<f32>> {
        let encoder = self.encoder.iter().map(|e| &e.weight);
        encoder.chain(self.layers.iter().flat_map(|l| [&l.weight, &l.bias]))
    }

    /// [`HostSlotMlp::params`], to change them (then [`HostSlotMlp::refresh_panels`]).
    pub(super) fn params_mut(&mut self) -> impl Iterator<Item = &mut Vec<f32>> {
        let encoder = self.encoder.iter_mut().map(|e| &mut e.weight);
        encoder.chain(
            self.layers
                .iter_mut()
                .flat_map(|l| [&mut l.weight, &mut l.bias]),
        )
    }

    /// `[G, rows, observation] → [G, rows, outputs]` (flattened), as
    /// [`SlotMlp::forward`] computes it.
    pub(crate) fn forward(&self, obs: &[f32], rows: usize) -> Vec<f32> {
        self.forward_keeping(obs, rows, |_| {})
    }

    /// [`HostSlotMlp::forward`], handing each layer's input `[G, rows,
    /// input]` to `keep` once the layer is done with it (what a backward
    /// pass reads).
    pub(super) fn forward_keeping(
        &self,
        obs: &[f32],
        rows: usize,
        mut keep: impl FnMut(Vec<f32>),
    ) -> Vec<f32> {
        let mut x = match &self.encoder {
            Some(encoder) => encoder.forward(obs, self.groups, rows),
            None => obs.to_vec(),
        };
        let last = self.layers.len() - 1;
        for i in 0..self.layers.len() {
            let y = self.layer(i, &x, rows, i < last);
            keep(std::mem::replace(&mut x, y));
        }
        x
    }

    /// Layer `i` of every group over `x` `[G, rows, input]`: `x · W + b`,
    /// then ReLU if `activate`.
    fn layer(&self, i: usize, x: &[f32], rows: usize, activate: bool) -> Vec<f32> {
        let (g, layer) = (self.groups, &self.layers[i]);
        assert_eq!(x.len(), g * rows * layer.input, "a layer's input");
        let mut y = vec![0.0; g * rows * layer.output];
        let stride = layer.output.next_multiple_of(PAD);
        for group in 0..g {
            dense(
                &x[group * rows * layer.input..(group + 1) * rows * layer.input],
                layer.input,
                &layer.panels[group * layer.input * stride..][..layer.input * stride],
                Bias::Add(&layer.bias[group * layer.output..(group + 1) * layer.output]),
                activate,
                Chain::of(rows),
                &mut y[group * rows * layer.output..(group + 1) * rows * layer.output],
            );
        }
        y
    }
}

impl HostEncoder {
    /// `[G, rows, observation] → [G, rows, head + hidden + tail]`, as
    /// [`SlotEncoder::forward`](super::network::SlotEncoder::forward).
    pub(super) fn forward(&self, obs: &[f32], groups: usize, rows: usize) -> Vec<f32> {
        let l = self.layout;
        let (len, h) = (l.len(), self.hidden);
        let width = l.head + h + l.tail;
        assert_eq!(obs.len(), groups * rows * len, "observations");
        let mut out = vec![0.0; groups * rows * width];
        // The encoder's product has `rows · slots` rows per group.
        let chain = Chain::of(rows * l.slots);
        for g in 0..groups {
            let weight = &self.weight[g * l.width * h..(g + 1) * l.width * h];
            for r in 0..rows {
                let o = &obs[(g * rows + r) * len..][..len];
                let e = &mut out[(g * rows + r) * width..][..width];
                e[..l.head].copy_from_slice(&o[..l.head]);
                e[l.head + h..].copy_from_slice(&o[l.head + l.slots * l.width..]);
                pool(
                    &o[l.head..l.head + l.slots * l.width],
                    weight,
                    chain,
                    &mut e[l.head..l.head + h],
                );
            }
        }
        out
    }
}

/// How `gemm` starts an output's chain of fused multiply-adds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Chain {
    /// From zero: `acc = fma(x₀, w₀, 0)`, then `fma(xₖ, wₖ, acc)` (its
    /// matrix kernel).
    FromZero,
    /// From the first product: `acc = x₀ · w₀`, then `fma(xₖ, wₖ, acc)`
    /// (its `gemv` kernel, for a product of one row).
    FromProduct,
}

impl Chain {
    /// The chain of a product with `rows` rows.
    pub(super) fn of(rows: usize) -> Chain {
        if rows == 1 {
            Chain::FromProduct
        } else {
            Chain::FromZero
        }
    }

    /// The chain's first step, from its first term `(x, w)`; every later
    /// term is `acc = fma(x, w, acc)` either way.
    #[inline(always)]
    pub(super) fn first(self, x: f32, w: f32) -> f32 {
        match self {
            Chain::FromZero => x.mul_add(w, 0.0),
            Chain::FromProduct => x * w,
        }
    }
}

/// `rows` rows of `columns` values, each padded with zeros to the next
/// multiple of [`PAD`].
pub(super) fn padded(matrix: &[f32], rows: usize, columns: usize) -> Vec<f32> {
    let stride = columns.next_multiple_of(PAD);
    let mut out = vec![0.0; rows * stride];
    for (to, from) in out
        .chunks_exact_mut(stride)
        .zip(matrix.chunks_exact(columns))
    {
        to[..columns].copy_from_slice(from);
    }
    out
}

/// A weight `[input, output]` (per group, `groups` of them, entry `(k, j)`
/// of a group at `at(k, j)` within its `weight.len() / groups` values) in
/// [`dense`]'s panel order: the columns padded with zeros to `stride`, the
/// next multiple of [`PAD`], and for each block of columns ([`COLUMNS`]
/// wide, the last [`PAD`] where `stride` leaves that) its `input` rows one
/// after another, so that the kernel reads one contiguous run per block.
/// Block `j0` starts at `j0 · input` in a group's `input · stride` values.
pub(super) fn panels(
    weight: &[f32],
    groups: usize,
    input: usize,
    output: usize,
    at: impl Fn(usize, usize) -> usize,
) -> Vec<f32> {
    let mut out = Vec::new();
    panels_into(&mut out, weight, groups, input, output, at);
    out
}

/// [`panels`] written into `out`, whose allocation is reused.
fn panels_into(
    out: &mut Vec<f32>,
    weight: &[f32],
    groups: usize,
    input: usize,
    output: usize,
    at: impl Fn(usize, usize) -> usize,
) {
    let stride = output.next_multiple_of(PAD);
    out.clear();
    out.reserve(groups * input * stride);
    for w in weight.chunks_exact(weight.len() / groups) {
        let mut j0 = 0;
        while j0 < stride {
            let c = if stride - j0 >= COLUMNS { COLUMNS } else { PAD };
            for k in 0..input {
                out.extend((j0..j0 + c).map(|j| if j < output { w[at(k, j)] } else { 0.0 }));
            }
            j0 += c;
        }
    }
}

/// Whether `gemm` and macerator run their FMA kernels here (`x86_64 V3`).
pub(super) fn fma_kernels() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// burn-flex's ReLU: NaN and positive values pass, everything else is `+0`.
#[inline(always)]
fn relu(x: f32) -> f32 {
    if x.is_nan() || x > 0.0 { x } else { 0.0 }
}

/// Outputs per register block of the kernels below (two AVX registers).
const COLUMNS: usize = 16;
/// Rows per register block of [`dense`].
const ROWS: usize = 4;
/// A layer's weight rows are padded with zero columns to a multiple of this
/// (one AVX register), so that every block of columns is a full one.
pub(super) const PAD: usize = 8;

/// What [`dense`] adds to each output's chain before the activation.
#[derive(Clone, Copy, Debug)]
pub(super) enum Bias<'a> {
    /// One rounded addition of `b[j]` to output column `j` (a layer).
    Add(&'a [f32]),
    /// Nothing: the chain as it is (a bare product of `columns` outputs).
    None { columns: usize },
}

impl Bias<'_> {
    fn columns(self) -> usize {
        match self {
            Bias::Add(b) => b.len(),
            Bias::None { columns } => columns,
        }
    }
}

/// `y = x · w + b` over the rows of `x` (`input` wide; `w` is `[input,
/// stride]`, zero-padded beyond the bias's columns), then ReLU if `activate`:
/// each output one FMA chain from zero over the depth, then one rounded
/// addition of the bias (see the module documentation). Blocks of up to
/// [`ROWS`] × [`COLUMNS`] outputs stay in registers over the whole depth,
/// and the narrow block of [`PAD`] columns that a `stride` off a multiple
/// of [`COLUMNS`] leaves (the five action values) takes [`NARROW_ROWS`]
/// rows at a time: with half the chains per row, twice the rows keep the
/// FMA units as busy. Each output's chain is the same whatever the block,
/// so the blocking changes no bit.
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
pub(super) fn dense<'a>(
    x: &[f32],
    input: usize,
    w: &[f32],
    b: Bias<'a>,
    activate: bool,
    chain: Chain,
    y: &mut [f32],
) {
    let (output, stride) = (b.columns(), w.len() / input);
    let rows = x.len() / input;
    let wide = stride - stride % COLUMNS;
    let mut r0 = 0;
    while r0 < rows {
        r0 += match rows - r0 {
            ROWS.. => dense_rows::<ROWS, COLUMNS>(x, input, r0, w, 0..wide, b, activate, chain, y),
            _ => dense_rows::<1, COLUMNS>(x, input, r0, w, 0..wide, b, activate, chain, y),
        };
    }
    let narrow = wide..stride;
    let mut r0 = 0;
    while r0 < rows && !narrow.is_empty() {
        let n = narrow.clone();
        r0 += match rows - r0 {
            NARROW_ROWS.. => {
                dense_rows::<NARROW_ROWS, PAD>(x, input, r0, w, n, b, activate, chain, y)
            }
            ROWS.. => dense_rows::<ROWS, PAD>(x, input, r0, w, n, b, activate, chain, y),
            _ => dense_rows::<1, PAD>(x, input, r0, w, n, b, activate, chain, y),
        };
    }
    debug_assert_eq!(y.len(), rows * output);
}

/// Rows per register block of [`dense`]'s narrow block.
const NARROW_ROWS: usize = 8;

/// Rows `r0 .. r0 + R` of [`dense`] in the blocks of `C` columns that
/// make up `columns`; returns `R`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn dense_rows<const R: usize, const C: usize>(
    x: &[f32],
    input: usize,
    r0: usize,
    w: &[f32],
    columns: std::ops::Range<usize>,
    b: Bias<'_>,
    activate: bool,
    chain: Chain,
    y: &mut [f32],
) -> usize {
    for j0 in columns.step_by(C) {
        let acc = block::<R, C>(x, input, r0, w, j0, chain);
        store(&acc, r0, j0, b, activate, y);
    }
    R
}

/// The FMA chains of outputs `[r0, r0 + R) × [j0, j0 + C)`.
#[inline(always)]
fn block<const R: usize, const C: usize>(
    x: &[f32],
    input: usize,
    r0: usize,
    w: &[f32],
    j0: usize,
    chain: Chain,
) -> [[f32; C]; R] {
    let rows: [&[f32]; R] = std::array::from_fn(|r| &x[(r0 + r) * input..][..input]);
    // The block's panel: `input` rows of `C` weights, one after another.
    let panel = w[j0 * input..][..input * C].as_chunks::<C>().0;
    assert!(panel.len() == input && input > 0, "a full panel");
    let mut acc = [[0.0f32; C]; R];
    for (acc, row) in acc.iter_mut().zip(&rows) {
        let a = row[0];
        for (acc, &wv) in acc.iter_mut().zip(&panel[0]) {
            *acc = chain.first(a, wv);
        }
    }
    for k in 1..input {
        let wk = &panel[k];
        for (acc, row) in acc.iter_mut().zip(&rows) {
            let a = row[k];
            for (acc, &wv) in acc.iter_mut().zip(wk) {
                *acc = a.mul_add(wv, *acc);
            }
        }
    }
    acc
}

/// Adds the bias to a block, applies ReLU if `activate`, and stores the
/// columns that are outputs (not padding).
#[inline(always)]
fn store<const R: usize, const C: usize>(
    acc: &[[f32; C]; R],
    r0: usize,
    j0: usize,
    b: Bias<'_>,
    activate: bool,
    y: &mut [f32],
) {
    let output = b.columns();
    let n = (output - j0).min(C);
    for (r, acc) in acc.iter().enumerate() {
        let yr = &mut y[(r0 + r) * output + j0..][..n];
        match b {
            Bias::Add(b) => {
                for ((y, &v), &bias) in yr.iter_mut().zip(acc).zip(&b[j0..j0 + n]) {
                    let v = v + bias;
                    *y = if activate { relu(v) } else { v };
                }
            }
            Bias::None { .. } => {
                for (y, &v) in yr.iter_mut().zip(acc) {
                    *y = if activate { relu(v) } else { v };
                }
            }
        }
    }
}

/// One observation's slots `[slots, width]` through the encoder's weight
/// `[width, hidden]` and ReLU, summed over slots from zero into `pooled`,
/// [`COLUMNS`] outputs at a time.
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn pool(slots: &[f32], weight: &[f32], chain: Chain, pooled: &mut [f32]) {
    let hidden = pooled.len();
    let width = weight.len() / hidden;
    let mut j0 = 0;
    while j0 + COLUMNS <= hidden {
        let mut sum = [0.0f32; COLUMNS];
        for slot in slots.chunks_exact(width) {
            let w0: &[f32; COLUMNS] = weight[j0..][..COLUMNS].try_into().expect("a full block");
            let mut acc = [0.0f32; COLUMNS];
            for (acc, &wv) in acc.iter_mut().zip(w0) {
                *acc = chain.first(slot[0], wv);
            }
            for (k, &a) in slot.iter().enumerate().skip(1) {
                let wk: &[f32; COLUMNS] = weight[k * hidden + j0..][..COLUMNS]
                    .try_into()
                    .expect("a full block");
                for (acc, &wv) in acc.iter_mut().zip(wk) {
                    *acc = a.mul_add(wv, *acc);
                }
            }
            for (sum, &v) in sum.iter_mut().zip(&acc) {
                *sum += relu(v);
            }
        }
        pooled[j0..j0 + COLUMNS].copy_from_slice(&sum);
        j0 += COLUMNS;
    }
    for j in j0..hidden {
        let mut sum = 0.0f32;
        for slot in slots.chunks_exact(width) {
            let mut acc = chain.first(slot[0], weight[j]);
            for (k, &a) in slot.iter().enumerate().skip(1) {
                acc = a.mul_add(weight[k * hidden + j], acc);
            }
            sum += relu(acc);
        }
        pooled[j] = sum;
    }
}

/// `net`'s outputs for `obs` `[G, rows, len]`, on the host where `host_net`
/// is there, through Burn otherwise.
pub(crate) fn forward_either(
    net: &SlotMlp,
    host_net: Option<&HostSlotMlp>,
    obs: &[f32],
    dims: [usize; 3],
    device: &burn::tensor::Device,
) -> Vec<f32> {
    if let Some(host_net) = host_net {
        return host_net.forward(obs, dims[1]);
    }
    let input = Tensor::<3>::from_data(burn::tensor::TensorData::new(obs.to_vec(), dims), device);
    host(net.forward(input))
}

#[cfg(test)]
mod tests {
    use burn::module::Param;
    use burn::tensor::{Device, TensorData};
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::common::network::BankShape;
    use pursuit_env::SimRng;

    fn normal(rng: &mut SimRng, n: usize) -> Vec<f32> {
        (0..n).map(|_| rng.random::<f32>() * 2.0 - 1.0).collect()
    }

    /// A bank with random weights and biases (trained banks have non-zero biases).
    fn bank(
        slots: Option<(SlotLayout, usize)>,
        shape: &BankShape,
        rng: &mut SimRng,
        device: &Device,
    ) -> SlotMlp {
        let mut net = SlotMlp::init(slots, shape, 1.0, rng, device);
        for layer in &mut net.mlp.layers {
            let [g, _, out] = layer.bias.dims();
            // Negative zeros too: they keep the sign of a zero chain.
            let mut values = normal(rng, g * out);
            values.iter_mut().step_by(7).for_each(|b| *b = -0.0);
            layer.bias = Param::from_data(TensorData::new(values, [g, 1, out]), device);
        }
        net
    }

    /// Observations with empty slots (all zeros), negative zeros and exact
    /// zeros among random values.
    fn observations(
        layout: Option<SlotLayout>,
        len: usize,
        count: usize,
        rng: &mut SimRng,
    ) -> Vec<f32> {
        let mut obs = normal(rng, count * len);
        for (i, x) in obs.iter_mut().enumerate() {
            match i % 13 {
                0 => *x = -0.0,
                5 => *x = 0.0,
                _ => {}
            }
        }
        if let Some(l) = layout {
            for row in obs.chunks_exact_mut(len) {
                let empty = rng.random_range(0..=l.slots);
                for slot in l.slots - empty..l.slots {
                    row[l.head + slot * l.width..][..l.width].fill(0.0);
                }
            }
        }
        obs
    }

    fn bits(values: &[f32]) -> Vec<u32> {
        values.iter().map(|x| x.to_bits()).collect()
    }

    /// The host's forward pass gives Burn's (flex) bits on every shape of
    /// this crate's networks and on odd ones: one row (`gemv`), row counts
    /// that leave a partial block, one slot, widths that are not multiples of a block, no encoder,
    /// no tail, slots of three entries. If the host summed in another
    /// order, started a chain elsewhere than at zero or fused the bias into
    /// it, some output would differ in its last bits.
    #[test]
    fn the_host_forward_pass_is_burns_to_the_bit() {
        if !fma_kernels() {
            eprintln!("no AVX2 and FMA here: the host forward pass is not used");
            return;
        }
        let device = Backend::Flex.device();
        let mut rng = SimRng::seed_from_u64(11);
        let layouts = [
            Some(SlotLayout {
                head: 2,
                slots: 10,
                width: 4,
                tail: 5,
            }),
            Some(SlotLayout {
                head: 2,
                slots: 7,
                width: 3,
                tail: 0,
            }),
            // One slot: one row is a one-row product in the encoder too.
            Some(SlotLayout {
                head: 2,
                slots: 1,
                width: 4,
                tail: 5,
            }),
            None,
        ];
        for layout in layouts {
            for (groups, hidden, output, encoder) in [
                (4, vec![64, 64], 5, 32),
                (1, vec![20], 9, 12),
                (3, vec![64, 64], 5, 17),
            ] {
                let len = layout.map_or(47, |l| l.len());
                let slots = layout.map(|l| (l, encoder));
                let shape = BankShape {
                    groups,
                    input: layout.map_or(len, |l| l.head + l.tail + encoder),
                    hidden,
                    output,
                    activation: Activation::Relu,
                };
                let net = bank(slots, &shape, &mut rng, &device);
                let host_net = HostSlotMlp::new(&net).expect("a supported network");
                for rows in [1, 2, 3, 5, 16, 37, 128] {
                    let obs = observations(layout, len, groups * rows, &mut rng);
                    let input = Tensor::<3>::from_data(
                        TensorData::new(obs.clone(), [groups, rows, len]),
                        &device,
                    );
                    let burn = host(net.forward(input));
                    let ours = host_net.forward(&obs, rows);
                    assert_eq!(
                        bits(&ours),
                        bits(&burn),
                        "{layout:?}, {groups} groups, {rows} rows"
                    );
                }
            }
        }
    }

    /// Networks whose forward pass the host would not compute to Burn's
    /// bits get no host copy.
    #[test]
    fn other_backends_activations_and_depths_stay_with_burn() {
        let mut rng = SimRng::seed_from_u64(3);
        let layout = SlotLayout {
            head: 2,
            slots: 4,
            width: 4,
            tail: 0,
        };
        let shape = |activation| BankShape {
            groups: 2,
            input: 8,
            hidden: vec![8],
            output: 5,
            activation,
        };
        let flex = Backend::Flex.device();
        let relu = bank(Some((layout, 6)), &shape(Activation::Relu), &mut rng, &flex);
        assert_eq!(HostSlotMlp::new(&relu).is_some(), fma_kernels());
        let ndarray = Backend::Ndarray.device();
        let elsewhere = bank(
            Some((layout, 6)),
            &shape(Activation::Relu),
            &mut rng,
            &ndarray,
        );
        assert!(HostSlotMlp::new(&elsewhere).is_none(), "ndarray");
        let tanh = bank(Some((layout, 6)), &shape(Activation::Tanh), &mut rng, &flex);
        assert!(HostSlotMlp::new(&tanh).is_none(), "tanh");
        let thin = SlotLayout { width: 2, ..layout };
        let shallow = bank(Some((thin, 6)), &shape(Activation::Relu), &mut rng, &flex);
        assert!(
            HostSlotMlp::new(&shallow).is_none(),
            "a depth of 2 is gemm's gevv"
        );
    }
}
