//! DQN's learning signal: the one-step TD targets, computed on the host
//! from the networks' outputs for the next observations, and the Huber loss
//! of the online network's values against them.

use burn::tensor::Tensor;

use crate::common::network::argmax;

/// What the TD targets of `R` transitions are made of (`R = G · B` rows in
/// the bank's group-major order).
#[derive(Clone, Copy, Debug)]
pub struct TdInputs<'a> {
    /// Rewards `[R]` (scaled).
    pub rewards: &'a [f32],
    /// Whether each transition ended its episode by capture `[R]`; a
    /// truncated transition is not terminal and bootstraps.
    pub terminal: &'a [bool],
    /// The target network's values of the next observation `[R, actions]`.
    pub next_target: &'a [f32],
    /// Double DQN: the online network's values of the next observation
    /// `[R, actions]`, which choose the action the target network values.
    /// `None`: the target network's own maximum (plain DQN).
    pub next_online: Option<&'a [f32]>,
    /// Actions per row.
    pub actions: usize,
    /// Discount γ.
    pub gamma: f32,
}

/// `y = r + γ · Q_target(s', a*)`, or `y = r` where the episode terminated;
/// `a* = argmax_a Q_online(s', a)` (double DQN) or `argmax_a Q_target(s', a)`
/// (ties: lowest index). Written into `out` (`[R]`).
pub fn td_targets(inputs: TdInputs<'_>, out: &mut Vec<f32>) {
    let a = inputs.actions;
    out.clear();
    out.extend((0..inputs.rewards.len()).map(|r| {
        if inputs.terminal[r] {
            return inputs.rewards[r];
        }
        let target = &inputs.next_target[r * a..(r + 1) * a];
        let choice = match inputs.next_online {
            Some(online) => argmax(&online[r * a..(r + 1) * a]),
            None => argmax(target),
        };
        inputs.rewards[r] + inputs.gamma * target[choice]
    }));
}

/// The mean Huber loss of `predicted − target` (`[R]` each): `½ d²` where
/// `|d| ≤ δ`, `δ (|d| − ½ δ)` beyond, so a large TD error pushes with a
/// bounded gradient.
pub fn huber(predicted: Tensor<1>, target: Tensor<1>, delta: f32) -> Tensor<1> {
    let error = (predicted - target).abs();
    let quadratic = error.clone().clamp_max(delta);
    let linear = error - quadratic.clone();
    (quadratic.square().mul_scalar(0.5) + linear.mul_scalar(delta)).mean()
}
