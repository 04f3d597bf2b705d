//! Multi-layer perceptrons as *banks*: `G` networks of one shape whose weights
//! are stacked along a leading axis, so that `G` actors run in one batched
//! matrix product per layer instead of `G` Burn calls.
//!
//! Parameters are initialised on the host from a [`SimRng`] (orthogonal
//! matrices, as PPO implementations do), never with Burn's random generator:
//! Burn seeds its generator per backend and process-wide, so two trainings
//! running on two threads would draw from one stream and lose determinism.

use burn::module::{Module, Param};
use burn::tensor::{Device, Tensor, TensorData};
use pursuit_env::SimRng;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The hidden layers' non-linearity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Activation {
    /// `tanh`, PPO's usual choice.
    Tanh,
    /// `max(0, x)`, the MAPPO reference's choice.
    #[default]
    Relu,
}

impl Activation {
    pub(crate) fn apply<const D: usize>(self, x: Tensor<D>) -> Tensor<D> {
        match self {
            Activation::Tanh => x.tanh(),
            Activation::Relu => burn::tensor::activation::relu(x),
        }
    }

    /// The orthogonal-initialisation gain of hidden layers (PyTorch's `calculate_gain`).
    pub(crate) fn gain(self) -> f32 {
        match self {
            Activation::Tanh => 5.0 / 3.0,
            Activation::Relu => std::f32::consts::SQRT_2,
        }
    }
}

/// One layer of a bank: `G` weight matrices `[in, out]` and biases.
#[derive(Module, Debug)]
pub struct BankLinear {
    /// `[G, in, out]`.
    pub weight: Param<Tensor<3>>,
    /// `[G, 1, out]`, broadcast over the batch.
    pub bias: Param<Tensor<3>>,
}

/// The shape of a bank: how many networks and their layer widths.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BankShape {
    /// Networks stacked, `G`.
    pub groups: usize,
    /// Input width.
    pub input: usize,
    /// Hidden widths, in order.
    pub hidden: Vec<usize>,
    /// Output width.
    pub output: usize,
    /// Hidden non-linearity.
    pub activation: Activation,
}

impl BankShape {
    fn widths(&self) -> Vec<usize> {
        let mut widths = Vec::with_capacity(self.hidden.len() + 2);
        widths.push(self.input);
        widths.extend_from_slice(&self.hidden);
        widths.push(self.output);
        widths
    }
}

/// `G` perceptrons of one shape; see the module documentation.
#[derive(Module, Debug)]
pub struct MlpBank {
    /// The layers, input first.
    pub layers: Vec<BankLinear>,
    /// The hidden non-linearity (not a parameter).
    #[module(skip)]
    pub activation: Activation,
}

impl MlpBank {
    /// A bank initialised from `rng`: orthogonal weights with the
    /// activation's gain in hidden layers and `output_gain` in the last,
    /// zero biases.
    pub fn init(shape: &BankShape, output_gain: f32, rng: &mut SimRng, device: &Device) -> MlpBank {
        let widths = shape.widths();
        let last = widths.len() - 2;
        let layers = widths
            .windows(2)
            .enumerate()
            .map(|(layer, pair)| {
                let (fan_in, fan_out) = (pair[0], pair[1]);
                let gain = if layer == last {
                    output_gain
                } else {
                    shape.activation.gain()
                };
                let mut weights = Vec::with_capacity(shape.groups * fan_in * fan_out);
                for _ in 0..shape.groups {
                    weights.extend(orthogonal(fan_in, fan_out, gain, rng));
                }
                BankLinear {
                    weight: Param::from_data(
                        TensorData::new(weights, [shape.groups, fan_in, fan_out]),
                        device,
                    ),
                    bias: Param::from_data(
                        TensorData::new(
                            vec![0.0f32; shape.groups * fan_out],
                            [shape.groups, 1, fan_out],
                        ),
                        device,
                    ),
                }
            })
            .collect();
        MlpBank {
            layers,
            activation: shape.activation,
        }
    }

    /// A bank of zeros of the given shape, to load saved weights into.
    pub fn zeros(shape: &BankShape, device: &Device) -> MlpBank {
        let layers = shape
            .widths()
            .windows(2)
            .map(|pair| BankLinear {
                weight: Param::from_tensor(Tensor::zeros([shape.groups, pair[0], pair[1]], device)),
                bias: Param::from_tensor(Tensor::zeros([shape.groups, 1, pair[1]], device)),
            })
            .collect();
        MlpBank {
            layers,
            activation: shape.activation,
        }
    }

    /// `[G, B, in] → [G, B, out]`: network `g` maps row block `g`. Three
    /// Burn calls per layer, whatever `G` is.
    pub fn forward(&self, mut x: Tensor<3>) -> Tensor<3> {
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            x = x.matmul(layer.weight.val()) + layer.bias.val();
            if i < last {
                x = self.activation.apply(x);
            }
        }
        x
    }
}

/// Where the fly slots sit in an actor observation (`pursuit_env::Observer::write_agent`:
/// a head of own cell, identity and other spiders, then `slots` fly slots of
/// `width` entries, then a tail of blocked bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SlotLayout {
    /// Entries before the first slot.
    pub head: usize,
    /// Fly slots (`max_flies`).
    pub slots: usize,
    /// Entries per slot.
    pub width: usize,
    /// Entries after the last slot.
    pub tail: usize,
}

impl SlotLayout {
    /// Length of the whole observation.
    pub fn len(&self) -> usize {
        self.head + self.slots * self.width + self.tail
    }

    /// Whether the observation is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A per-fly-slot encoder: one layer shared by every slot of a network
/// (`G` of them, stacked), summed over slots. The sum is permutation
/// invariant, so what an actor learns about one fly ("my assigned fly is to
/// my right") holds for every slot at once instead of being learnt
/// `max_flies` times.
///
/// The layer has no bias: an empty slot (a captured or missing fly) is all
/// zeros and so encodes to exactly zero, and the sum runs over active flies
/// only without a mask. The active flag, 1 in every active slot, makes its
/// weight row the bias of active slots.
#[derive(Module, Debug)]
pub struct SlotEncoder {
    /// `[G, width, hidden]`.
    pub weight: Param<Tensor<3>>,
    /// The observation layout (not a parameter).
    #[module(skip)]
    pub layout: SlotLayout,
    /// The non-linearity (not a parameter).
    #[module(skip)]
    pub activation: Activation,
}

impl SlotEncoder {
    /// Width of the encoded observation: head, tail and the pooled slots.
    pub fn output(layout: SlotLayout, hidden: usize) -> usize {
        layout.head + layout.tail + hidden
    }

    /// An encoder initialised from `rng` (orthogonal, the activation's gain).
    pub fn init(
        groups: usize,
        layout: SlotLayout,
        hidden: usize,
        activation: Activation,
        rng: &mut SimRng,
        device: &Device,
    ) -> SlotEncoder {
        let mut weights = Vec::with_capacity(groups * layout.width * hidden);
        for _ in 0..groups {
            weights.extend(orthogonal(layout.width, hidden, activation.gain(), rng));
        }
        SlotEncoder {
            weight: Param::from_data(
                TensorData::new(weights, [groups, layout.width, hidden]),
                device,
            ),
            layout,
            activation,
        }
    }

    /// An encoder of zeros, to load saved weights into.
    pub fn zeros(
        groups: usize,
        layout: SlotLayout,
        hidden: usize,
        activation: Activation,
        device: &Device,
    ) -> SlotEncoder {
        SlotEncoder {
            weight: Param::from_tensor(Tensor::zeros([groups, layout.width, hidden], device)),
            layout,
            activation,
        }
    }

    /// `[G, R, observation] → [G, R, head + tail + hidden]`.
    pub fn forward(&self, obs: Tensor<3>) -> Tensor<3> {
        let [groups, rows, _] = obs.dims();
        let l = self.layout;
        let hidden = self.weight.dims()[2];
        let slots = obs.clone().narrow(2, l.head, l.slots * l.width).reshape([
            groups,
            rows * l.slots,
            l.width,
        ]);
        let pooled = self
            .activation
            .apply(slots.matmul(self.weight.val()))
            .reshape([groups, rows, l.slots, hidden])
            .sum_dim(2)
            .reshape([groups, rows, hidden]);
        let mut parts = vec![obs.clone().narrow(2, 0, l.head), pooled];
        if l.tail > 0 {
            parts.push(obs.narrow(2, l.head + l.slots * l.width, l.tail));
        }
        Tensor::cat(parts, 2)
    }
}

/// A bank of networks that read observations with fly slots: an optional
/// [`SlotEncoder`] followed by a perceptron. MAPPO's actors and DQN's
/// Q-networks are both this shape.
#[derive(Module, Debug)]
pub struct SlotMlp {
    /// The per-fly-slot encoder, if configured.
    pub slots: Option<SlotEncoder>,
    /// Encoded observation → outputs (logits or action values).
    pub mlp: MlpBank,
}

impl SlotMlp {
    /// A bank initialised from `rng`: the encoder first (if any), then the
    /// perceptron with `output_gain` in its last layer. `shape.input` must
    /// be the encoder's output width when `slots` is set.
    pub fn init(
        slots: Option<(SlotLayout, usize)>,
        shape: &BankShape,
        output_gain: f32,
        rng: &mut SimRng,
        device: &Device,
    ) -> SlotMlp {
        SlotMlp {
            slots: slots.map(|(layout, hidden)| {
                SlotEncoder::init(shape.groups, layout, hidden, shape.activation, rng, device)
            }),
            mlp: MlpBank::init(shape, output_gain, rng, device),
        }
    }

    /// A bank of zeros, to load saved weights into.
    pub fn zeros(
        slots: Option<(SlotLayout, usize)>,
        shape: &BankShape,
        device: &Device,
    ) -> SlotMlp {
        SlotMlp {
            slots: slots.map(|(layout, hidden)| {
                SlotEncoder::zeros(shape.groups, layout, hidden, shape.activation, device)
            }),
            mlp: MlpBank::zeros(shape, device),
        }
    }

    /// `[G, R, observation] → [G, R, outputs]`.
    pub fn forward(&self, mut obs: Tensor<3>) -> Tensor<3> {
        if let Some(slots) = &self.slots {
            obs = slots.forward(obs);
        }
        self.mlp.forward(obs)
    }
}

/// The index of the largest value; ties go to the lowest index.
pub fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] {
            best = i;
        }
    }
    best
}

/// A `fan_in × fan_out` matrix (row-major) with orthonormal rows or columns,
/// whichever are fewer, times `gain`: modified Gram–Schmidt on Gaussian
/// vectors, the construction behind `torch.nn.init.orthogonal_`.
pub fn orthogonal(fan_in: usize, fan_out: usize, gain: f32, rng: &mut SimRng) -> Vec<f32> {
    // `k` orthonormal vectors of length `n`.
    let (k, n) = (fan_in.min(fan_out), fan_in.max(fan_out));
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(k);
    while basis.len() < k {
        let mut v: Vec<f64> = (0..n).map(|_| gaussian(rng)).collect();
        for b in &basis {
            let dot: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
            v.iter_mut().zip(b).for_each(|(x, y)| *x -= dot * y);
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        // A draw (numerically) inside the span of the others: draw again.
        if norm > 1e-6 {
            v.iter_mut().for_each(|x| *x /= norm);
            basis.push(v);
        }
    }
    let mut out = vec![0.0f32; fan_in * fan_out];
    for r in 0..fan_in {
        for c in 0..fan_out {
            // Orthonormal columns when fan_in ≥ fan_out, rows otherwise.
            let value = if fan_in >= fan_out {
                basis[c][r]
            } else {
                basis[r][c]
            };
            out[r * fan_out + c] = gain * value as f32;
        }
    }
    out
}

/// A standard normal draw (Box–Muller).
fn gaussian(rng: &mut SimRng) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn check_orthonormal(fan_in: usize, fan_out: usize) {
        let mut rng = SimRng::seed_from_u64(5);
        let w = orthogonal(fan_in, fan_out, 1.0, &mut rng);
        let (k, columns) = (fan_in.min(fan_out), fan_in >= fan_out);
        let at = |vector: usize, i: usize| {
            if columns {
                w[i * fan_out + vector]
            } else {
                w[vector * fan_out + i]
            }
        };
        let n = fan_in.max(fan_out);
        for a in 0..k {
            for b in 0..k {
                let dot: f32 = (0..n).map(|i| at(a, i) * at(b, i)).sum();
                let expected = if a == b { 1.0 } else { 0.0 };
                assert!(
                    (dot - expected).abs() < 1e-4,
                    "{fan_in}×{fan_out}: <{a},{b}> = {dot}"
                );
            }
        }
    }

    #[test]
    fn orthogonal_matrices_are_orthonormal() {
        check_orthonormal(8, 3);
        check_orthonormal(3, 8);
        check_orthonormal(5, 5);
        check_orthonormal(1, 4);
    }
}
