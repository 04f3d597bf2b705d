//! PPO's losses on one minibatch: the clipped surrogate, the value loss and
//! the entropy bonus, combined into one scalar so that one backward pass
//! serves the actors and the critic (their parameters are disjoint).

use burn::tensor::activation::log_softmax;
use burn::tensor::{Int, Tensor};

use super::model::{MappoNet, NetShape};

/// One minibatch as tensors; `R = N · B` actor rows in agent-major order.
#[derive(Clone, Debug)]
pub struct Minibatch {
    /// Actor observations `[N, B, agent_len]`.
    pub actor_obs: Tensor<3>,
    /// Global states `[B, global_len]`.
    pub global: Tensor<2>,
    /// Chosen actions `[R, 1]`.
    pub actions: Tensor<2, Int>,
    /// Log-probabilities of the chosen actions under the rollout policy `[R]`.
    pub old_logp: Tensor<1>,
    /// Advantages `[R]`.
    pub advantages: Tensor<1>,
    /// Value targets `[B, values]`.
    pub returns: Tensor<2>,
}

/// The terms of the loss, each a one-element tensor.
#[derive(Clone, Debug)]
pub struct Losses {
    /// `policy + value_coef · value − entropy_coef · entropy`.
    pub total: Tensor<1>,
    /// The clipped surrogate (to minimise).
    pub policy: Tensor<1>,
    /// Mean squared error of the values.
    pub value: Tensor<1>,
    /// Mean entropy of the action distributions.
    pub entropy: Tensor<1>,
}

/// The weights that combine the terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LossWeights {
    /// PPO's ε.
    pub clip: f32,
    /// Weight of the value loss.
    pub value_coef: f32,
    /// Weight of the entropy bonus.
    pub entropy_coef: f32,
}

/// `−mean(min(ρ·A, clip(ρ, 1−ε, 1+ε)·A))` with `ρ = exp(logp − old_logp)`.
///
/// Where the ratio has left the trust region in the advantage's direction
/// the clipped term is the minimum and is constant, so such samples push no
/// gradient; elsewhere the gradient raises (`A > 0`) or lowers (`A < 0`)
/// the action's probability.
pub fn clipped_surrogate(
    logp: Tensor<1>,
    old_logp: Tensor<1>,
    advantages: Tensor<1>,
    clip: f32,
) -> Tensor<1> {
    let ratio = (logp - old_logp).exp();
    let unclipped = ratio.clone() * advantages.clone();
    let clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * advantages;
    unclipped.min_pair(clipped).mean().neg()
}

/// Mean entropy `−Σ p log p` of rows of log-probabilities `[R, actions]`.
pub fn entropy(logp_all: Tensor<2>) -> Tensor<1> {
    (logp_all.clone().exp() * logp_all).sum_dim(1).mean().neg()
}

/// Log-probabilities `[R]` of `actions` (`[R, 1]`) and the full table `[R, actions]`.
pub fn log_probs(logits: Tensor<2>, actions: Tensor<2, Int>) -> (Tensor<1>, Tensor<2>) {
    let logp_all = log_softmax(logits, 1);
    let rows = actions.dims()[0];
    let logp = logp_all.clone().gather(1, actions).reshape([rows]);
    (logp, logp_all)
}

/// Every loss term of `batch` under `net`.
pub fn losses(net: &MappoNet, shape: &NetShape, batch: Minibatch, w: LossWeights) -> Losses {
    let logits = net.logits(shape, batch.actor_obs.clone());
    let values = net.values(shape, batch.global.clone());
    losses_of(logits, values, batch, w)
}

/// Every loss term of `batch` given the actors' `logits` `[R, actions]`
/// and the critic's `values` `[B, values]` for it (computed by
/// [`MappoNet::logits`] and [`MappoNet::values`], or elsewhere).
pub fn losses_of(logits: Tensor<2>, values: Tensor<2>, batch: Minibatch, w: LossWeights) -> Losses {
    let (logp, logp_all) = log_probs(logits, batch.actions);
    let policy = clipped_surrogate(logp, batch.old_logp, batch.advantages, w.clip);
    let entropy = entropy(logp_all);
    let value = (values - batch.returns).square().mean();
    let total = policy.clone() + value.clone().mul_scalar(w.value_coef)
        - entropy.clone().mul_scalar(w.entropy_coef);
    Losses {
        total,
        policy,
        value,
        entropy,
    }
}
