//! The set encoder: one network for any number of spiders and flies.
//!
//! A row of tokens ([`TokenLayout`]) goes through three encoders of width
//! `d`, one per entity kind: the own token (with a bias), the other
//! spiders' tokens and the fly tokens (without a bias, so a padding or
//! captured token, all zeros, encodes to exactly zero). The spiders are
//! mean-pooled over the present ones; the flies are pooled twice, by a
//! masked single-query attention (the own encoding asks, each active fly's
//! encoding answers: "which fly matters to me", typically the allocated
//! one) and by a mean over the active flies (how much is left). The four
//! `d`-vectors go through a perceptron to the outputs. Every pooling is a
//! sum or a mean over a set, so the outputs do not depend on the order of
//! the tokens, and no weight depends on how many there are.
//!
//! Means rather than sums keep the pooled vectors in the range training
//! saw when a model plays more flies or spiders than it trained on.

use burn::module::{Module, Param};
use burn::tensor::activation::softmax;
use burn::tensor::{Device, Tensor, TensorData};
use pursuit_env::SimRng;

use super::tokens::{ACTIVE, OTHER_LEN, PRESENT, TokenLayout};
use crate::common::network::{Activation, BankShape, MlpBank, orthogonal};

/// Logits of padded attention slots: far below any real score, finite so
/// that a row with no active fly (never acted on) stays finite.
const MASKED: f32 = -1.0e4;

/// The widths of a [`SetEncoder`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EncoderShape {
    /// Entries of the own token it reads.
    pub own: usize,
    /// Entries of a fly token it reads.
    pub fly: usize,
    /// Width `d` of every entity encoding.
    pub width: usize,
    /// Hidden widths of the perceptron after the pooling.
    pub hidden: Vec<usize>,
    /// Outputs per row.
    pub output: usize,
    /// Hidden non-linearity.
    pub activation: Activation,
}

impl EncoderShape {
    fn head(&self) -> BankShape {
        BankShape {
            groups: 1,
            input: 4 * self.width,
            hidden: self.hidden.clone(),
            output: self.output,
            activation: self.activation,
        }
    }
}

/// See the module documentation.
#[derive(Module, Debug)]
pub struct SetEncoder {
    /// Own token → encoding, `[own, d]`.
    pub own: Param<Tensor<2>>,
    /// `[d]`.
    pub own_bias: Param<Tensor<1>>,
    /// Other-spider token (`dx, dy, present`) → encoding, `[3, d]`, no bias.
    pub spider: Param<Tensor<2>>,
    /// Fly token → encoding, `[fly, d]`, no bias.
    pub fly: Param<Tensor<2>>,
    /// Own encoding → attention query, `[d, d]`.
    pub query: Param<Tensor<2>>,
    /// Fly encoding → attention key, `[d, d]`.
    pub key: Param<Tensor<2>>,
    /// Pooled encodings `[4d]` → outputs.
    pub head: MlpBank,
}

fn param2(values: Vec<f32>, dims: [usize; 2], device: &Device) -> Param<Tensor<2>> {
    Param::from_data(TensorData::new(values, dims), device)
}

impl SetEncoder {
    /// An encoder initialised from `rng`: orthogonal weights with the
    /// activation's gain (gain 1 for query and key), `output_gain` in the
    /// last layer, zero biases.
    pub fn init(
        shape: &EncoderShape,
        output_gain: f32,
        rng: &mut SimRng,
        device: &Device,
    ) -> SetEncoder {
        let d = shape.width;
        let gain = shape.activation.gain();
        let mut matrix =
            |rows: usize, gain: f32| param2(orthogonal(rows, d, gain, rng), [rows, d], device);
        let own = matrix(shape.own, gain);
        let spider = matrix(OTHER_LEN, gain);
        let fly = matrix(shape.fly, gain);
        let query = matrix(d, 1.0);
        let key = matrix(d, 1.0);
        SetEncoder {
            own,
            own_bias: Param::from_data(TensorData::new(vec![0.0f32; d], [d]), device),
            spider,
            fly,
            query,
            key,
            head: MlpBank::init(&shape.head(), output_gain, rng, device),
        }
    }

    /// An encoder of zeros, to load saved weights into.
    pub fn zeros(shape: &EncoderShape, device: &Device) -> SetEncoder {
        let d = shape.width;
        SetEncoder {
            own: Param::from_tensor(Tensor::zeros([shape.own, d], device)),
            own_bias: Param::from_tensor(Tensor::zeros([d], device)),
            spider: Param::from_tensor(Tensor::zeros([OTHER_LEN, d], device)),
            fly: Param::from_tensor(Tensor::zeros([shape.fly, d], device)),
            query: Param::from_tensor(Tensor::zeros([d, d], device)),
            key: Param::from_tensor(Tensor::zeros([d, d], device)),
            head: MlpBank::zeros(&shape.head(), device),
        }
    }

    /// `[R, layout.len()] → [R, outputs]`, whatever the layout's counts.
    pub fn forward(&self, tokens: Tensor<2>, layout: &TokenLayout) -> Tensor<2> {
        let [rows, width] = tokens.dims();
        debug_assert_eq!(width, layout.len(), "token rows of another layout");
        let [own_len, d] = self.own.dims();
        let fly_len = self.fly.dims()[0];
        let activation = self.head.activation;
        let own = tokens.clone().narrow(1, 0, own_len);
        let own =
            activation.apply(own.matmul(self.own.val()) + self.own_bias.val().reshape([1, d]));
        let spiders = match layout.others {
            0 => Tensor::zeros([rows, d], &tokens.device()),
            o => {
                let tok = tokens
                    .clone()
                    .narrow(1, layout.others_start(), o * OTHER_LEN)
                    .reshape([rows * o, OTHER_LEN]);
                let present = tok.clone().narrow(1, PRESENT, 1).reshape([rows, o]);
                let sum = activation
                    .apply(tok.matmul(self.spider.val()))
                    .reshape([rows, o, d])
                    .sum_dim(1)
                    .reshape([rows, d]);
                sum / present.sum_dim(1).clamp_min(1.0)
            }
        };
        let f = layout.flies;
        let tok = tokens
            .narrow(1, layout.flies_start(), f * layout.fly_len())
            .reshape([rows * f, layout.fly_len()]);
        let active = tok.clone().narrow(1, ACTIVE, 1).reshape([rows, f]);
        let flies = activation.apply(tok.narrow(1, 0, fly_len).matmul(self.fly.val()));
        let keys = flies.clone().matmul(self.key.val()).reshape([rows, f, d]);
        let flies = flies.reshape([rows, f, d]);
        let query = own.clone().matmul(self.query.val()).reshape([rows, 1, d]);
        let scores = (keys * query)
            .sum_dim(2)
            .reshape([rows, f])
            .mul_scalar(1.0 / (d as f32).sqrt())
            + active.clone().sub_scalar(1.0).mul_scalar(-MASKED);
        let weights = softmax(scores, 1).reshape([rows, f, 1]);
        let attended = (flies.clone() * weights).sum_dim(1).reshape([rows, d]);
        let mean = flies.sum_dim(1).reshape([rows, d]) / active.sum_dim(1).clamp_min(1.0);
        let pooled = Tensor::cat(vec![own, spiders, attended, mean], 1);
        let outputs = self.head.layers.last().expect("a layer").weight.dims()[2];
        self.head
            .forward(pooled.reshape([1, rows, 4 * d]))
            .reshape([rows, outputs])
    }
}

/// The actor and the critic of the set architecture.
#[derive(Module, Debug)]
pub struct SetNet {
    /// Own, spider and fly tokens → action logits; shared by every spider.
    pub actor: SetEncoder,
    /// The same sets with the critic's entries (time, flies claimed by
    /// other spiders) → the spider's value.
    pub critic: SetEncoder,
}

/// The shapes of a [`SetNet`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SetShape {
    /// The actor.
    pub actor: EncoderShape,
    /// The critic.
    pub critic: EncoderShape,
}

impl SetNet {
    /// Fresh networks initialised from `rng`: the policy head near uniform
    /// (gain 0.01), the value head at gain 1.
    pub fn init(shape: &SetShape, rng: &mut SimRng, device: &Device) -> SetNet {
        SetNet {
            actor: SetEncoder::init(&shape.actor, 0.01, rng, device),
            critic: SetEncoder::init(&shape.critic, 1.0, rng, device),
        }
    }

    /// Networks of zeros, to load weights into.
    pub fn zeros(shape: &SetShape, device: &Device) -> SetNet {
        SetNet {
            actor: SetEncoder::zeros(&shape.actor, device),
            critic: SetEncoder::zeros(&shape.critic, device),
        }
    }

    /// The device the networks live on.
    pub fn device(&self) -> Device {
        self.actor.own.val().device()
    }
}
