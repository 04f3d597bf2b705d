//! The rollout buffer: `T` steps of `E` environments with `N` spiders and
//! `K` critic outputs, in flat arrays, plus the minibatch gather.
//!
//! Layouts (row-major): actor observations `[T, N, E, agent_len]` (one
//! step's block is exactly the batched actor input `[N, E, ·]`), global
//! states `[T, E, global_len]`, per-spider entries `[T, E, N]`, per-output
//! entries `[T, E, K]`, statuses `[T, E]`.

use burn::tensor::{Device, Int, Tensor, TensorData};
use pursuit_env::Status;

use crate::common::gae::{GaeColumn, gae};
use crate::mappo::loss::Minibatch;

/// Sizes of a buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BufferShape {
    /// Steps per environment, `T`.
    pub horizon: usize,
    /// Environments, `E`.
    pub envs: usize,
    /// Spiders, `N`.
    pub spiders: usize,
    /// Critic outputs per state, `K` (`N` or `1`).
    pub values: usize,
    /// Length of an actor observation.
    pub agent_len: usize,
    /// Length of a global state.
    pub global_len: usize,
}

/// See the module documentation.
#[derive(Clone, Debug)]
pub struct RolloutBuffer {
    /// The sizes.
    pub shape: BufferShape,
    /// `[T, N, E, agent_len]`.
    pub actor_obs: Vec<f32>,
    /// `[T, E, global_len]`.
    pub global: Vec<f32>,
    /// `[T, E, N]`, action indices.
    pub actions: Vec<u8>,
    /// `[T, E, N]`, log-probability of each action under the rollout policy.
    pub logp: Vec<f32>,
    /// `[T, E, K]`, `V(s_t)`.
    pub values: Vec<f32>,
    /// `[T, E, K]`, rewards (scaled, summed over spiders under team credit).
    pub rewards: Vec<f32>,
    /// `[T, E, K]`, the value of the observation after each step (see [`GaeColumn`]).
    pub next_values: Vec<f32>,
    /// `[T, E]`.
    pub status: Vec<Status>,
    /// `[T, E, K]`.
    pub advantages: Vec<f32>,
    /// `[T, E, K]`, value targets.
    pub returns: Vec<f32>,
    column: [Vec<f32>; 5],
    column_status: Vec<Status>,
}

impl RolloutBuffer {
    /// An empty buffer of the given sizes.
    pub fn new(shape: BufferShape) -> RolloutBuffer {
        let BufferShape {
            horizon: t,
            envs: e,
            spiders: n,
            values: k,
            agent_len,
            global_len,
        } = shape;
        RolloutBuffer {
            shape,
            actor_obs: vec![0.0; t * n * e * agent_len],
            global: vec![0.0; t * e * global_len],
            actions: vec![0; t * e * n],
            logp: vec![0.0; t * e * n],
            values: vec![0.0; t * e * k],
            rewards: vec![0.0; t * e * k],
            next_values: vec![0.0; t * e * k],
            status: vec![Status::Running; t * e],
            advantages: vec![0.0; t * e * k],
            returns: vec![0.0; t * e * k],
            column: std::array::from_fn(|_| vec![0.0; t]),
            column_status: vec![Status::Running; t],
        }
    }

    /// Samples (`t · E + e`) in the buffer.
    pub fn samples(&self) -> usize {
        self.shape.horizon * self.shape.envs
    }

    /// Step `t`'s actor observations, `[N, E, agent_len]`.
    pub fn actor_obs_mut(&mut self, t: usize) -> &mut [f32] {
        let len = self.shape.spiders * self.shape.envs * self.shape.agent_len;
        &mut self.actor_obs[t * len..(t + 1) * len]
    }

    /// Step `t`'s global states, `[E, global_len]`.
    pub fn global_mut(&mut self, t: usize) -> &mut [f32] {
        let len = self.shape.envs * self.shape.global_len;
        &mut self.global[t * len..(t + 1) * len]
    }

    /// Fills the next value of every step that did not end its episode:
    /// `V(s_{t+1})` from the buffer, and for the last step `bootstrap`
    /// (`[E, K]`, the values of the observations after the rollout).
    /// Truncated steps keep the value the collector wrote.
    pub fn fill_next_values(&mut self, bootstrap: &[f32]) {
        let (t_len, e, k) = (self.shape.horizon, self.shape.envs, self.shape.values);
        let row = e * k;
        for t in 0..t_len {
            for env in 0..e {
                if self.status[t * e + env] != Status::Running {
                    continue;
                }
                let at = t * row + env * k;
                let next = if t + 1 < t_len {
                    &self.values[at + row..at + row + k]
                } else {
                    &bootstrap[env * k..(env + 1) * k]
                };
                self.next_values[at..at + k].copy_from_slice(next);
            }
        }
    }

    /// Runs GAE down every `(environment, output)` column.
    pub fn compute_advantages(&mut self, gamma: f32, lambda: f32) {
        let (t_len, e, k) = (self.shape.horizon, self.shape.envs, self.shape.values);
        for env in 0..e {
            for out in 0..k {
                let at = |t: usize| (t * e + env) * k + out;
                let [rewards, values, next_values, advantages, returns] = &mut self.column;
                for t in 0..t_len {
                    rewards[t] = self.rewards[at(t)];
                    values[t] = self.values[at(t)];
                    next_values[t] = self.next_values[at(t)];
                    self.column_status[t] = self.status[t * e + env];
                }
                let column = GaeColumn {
                    rewards,
                    values,
                    next_values,
                    status: &self.column_status,
                };
                gae(column, gamma, lambda, advantages, returns);
                for t in 0..t_len {
                    self.advantages[at(t)] = advantages[t];
                    self.returns[at(t)] = returns[t];
                }
            }
        }
    }

    /// Shifts and scales the advantages to zero mean and unit variance.
    pub fn normalize_advantages(&mut self) {
        let n = self.advantages.len() as f64;
        let mean = self.advantages.iter().map(|&a| f64::from(a)).sum::<f64>() / n;
        let var = self
            .advantages
            .iter()
            .map(|&a| (f64::from(a) - mean).powi(2))
            .sum::<f64>()
            / n;
        let scale = 1.0 / (var.sqrt() + 1e-8);
        for a in &mut self.advantages {
            *a = ((f64::from(*a) - mean) * scale) as f32;
        }
    }

    /// Gathers the samples `indices` (each `t · E + e`) into `out`.
    pub fn gather(&self, indices: &[usize], out: &mut MinibatchData) {
        let s = self.shape;
        let b = indices.len();
        out.rows = b;
        out.spiders = s.spiders;
        out.values = s.values;
        out.agent_len = s.agent_len;
        out.global_len = s.global_len;
        out.actor_obs.resize(s.spiders * b * s.agent_len, 0.0);
        out.global.resize(b * s.global_len, 0.0);
        out.actions.resize(s.spiders * b, 0);
        out.old_logp.resize(s.spiders * b, 0.0);
        out.advantages.resize(s.spiders * b, 0.0);
        out.returns.resize(b * s.values, 0.0);
        for (j, &sample) in indices.iter().enumerate() {
            let (t, e) = (sample / s.envs, sample % s.envs);
            let g = sample * s.global_len;
            out.global[j * s.global_len..(j + 1) * s.global_len]
                .copy_from_slice(&self.global[g..g + s.global_len]);
            let r = sample * s.values;
            out.returns[j * s.values..(j + 1) * s.values]
                .copy_from_slice(&self.returns[r..r + s.values]);
            for i in 0..s.spiders {
                let row = i * b + j;
                let src = ((t * s.spiders + i) * s.envs + e) * s.agent_len;
                out.actor_obs[row * s.agent_len..(row + 1) * s.agent_len]
                    .copy_from_slice(&self.actor_obs[src..src + s.agent_len]);
                let at = sample * s.spiders + i;
                out.actions[row] = i64::from(self.actions[at]);
                out.old_logp[row] = self.logp[at];
                // Team credit has one advantage per state, shared by all spiders.
                let k = if s.values == 1 { 0 } else { i };
                out.advantages[row] = self.advantages[r + k];
            }
        }
    }
}

/// A minibatch on the host, reused between minibatches; see [`RolloutBuffer::gather`].
#[derive(Clone, Debug, Default)]
pub struct MinibatchData {
    rows: usize,
    spiders: usize,
    values: usize,
    agent_len: usize,
    global_len: usize,
    /// `[N, B, agent_len]`.
    pub actor_obs: Vec<f32>,
    /// `[B, global_len]`.
    pub global: Vec<f32>,
    /// `[N · B]`.
    pub actions: Vec<i64>,
    /// `[N · B]`.
    pub old_logp: Vec<f32>,
    /// `[N · B]`.
    pub advantages: Vec<f32>,
    /// `[B, K]`.
    pub returns: Vec<f32>,
}

impl MinibatchData {
    /// The minibatch as tensors on `device`.
    pub fn to_tensors(&self, device: &Device) -> Minibatch {
        let (b, n) = (self.rows, self.spiders);
        let float = |data: &[f32], shape: Vec<usize>| TensorData::new(data.to_vec(), shape);
        Minibatch {
            actor_obs: Tensor::from_data(
                float(&self.actor_obs, vec![n, b, self.agent_len]),
                device,
            ),
            global: Tensor::from_data(float(&self.global, vec![b, self.global_len]), device),
            actions: Tensor::<2, Int>::from_data(
                TensorData::new(self.actions.clone(), [n * b, 1]),
                device,
            ),
            old_logp: Tensor::from_data(float(&self.old_logp, vec![n * b]), device),
            advantages: Tensor::from_data(float(&self.advantages, vec![n * b]), device),
            returns: Tensor::from_data(float(&self.returns, vec![b, self.values]), device),
        }
    }
}
