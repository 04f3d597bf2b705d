//! A replay buffer of `G` independent learners (one per spider), in flat
//! arrays, and its uniform minibatch sampling.
//!
//! Every slot holds one transition per learner: the observation, the
//! action, the reward, the observation after the step and whether the
//! episode *terminated* there. A truncated episode is not terminal: its
//! next observation is the state it was cut off in, and the target
//! bootstraps from it.
//!
//! Layouts (row-major): observations `[G, C, obs_len]` (so that a learner's
//! rows are contiguous and a gathered minibatch is the batched network
//! input `[G, B, obs_len]`), actions and rewards `[G, C]`, terminal flags
//! `[C]` (an episode ends for every learner at once).

use pursuit_env::SimRng;
use rand::Rng;

/// Sizes of a replay buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReplayShape {
    /// Transitions kept per learner, `C`; the oldest are overwritten.
    pub capacity: usize,
    /// Learners, `G`.
    pub groups: usize,
    /// Length of an observation.
    pub obs_len: usize,
}

/// One step of `R` environments, as the vectorised environment lays it out.
#[derive(Clone, Copy, Debug)]
pub struct StepBatch<'a> {
    /// Observations before the step, `[G, R, obs_len]`.
    pub obs: &'a [f32],
    /// Actions, `[R, G]` (environment-major, as `VecEnv::step` takes them).
    pub actions: &'a [u8],
    /// Rewards, `[R, G]`.
    pub rewards: &'a [f32],
    /// Observations after the step (before any reset), `[G, R, obs_len]`.
    pub next_obs: &'a [f32],
    /// Whether each environment's episode terminated with the step, `[R]`.
    pub terminal: &'a [bool],
}

/// A sampled minibatch, laid out for the networks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplayBatch {
    /// Transitions per learner, `B`.
    pub size: usize,
    /// `[G, B, obs_len]`.
    pub obs: Vec<f32>,
    /// `[G, B]`.
    pub actions: Vec<i64>,
    /// `[G, B]`.
    pub rewards: Vec<f32>,
    /// `[G, B, obs_len]`.
    pub next_obs: Vec<f32>,
    /// `[G, B]`, whether the transition ended its episode by capture.
    pub terminal: Vec<bool>,
}

/// See the module documentation.
#[derive(Clone, Debug)]
pub struct ReplayBuffer {
    /// The sizes.
    pub shape: ReplayShape,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<u8>,
    rewards: Vec<f32>,
    terminal: Vec<bool>,
    /// The slot the next transition goes to.
    next: usize,
    len: usize,
}

impl ReplayBuffer {
    /// An empty buffer. Its memory is allocated up front: a buffer that
    /// fits at the start of a run fits at its end.
    pub fn new(shape: ReplayShape) -> ReplayBuffer {
        let (c, g, l) = (shape.capacity, shape.groups, shape.obs_len);
        ReplayBuffer {
            shape,
            obs: vec![0.0; g * c * l],
            next_obs: vec![0.0; g * c * l],
            actions: vec![0; g * c],
            rewards: vec![0.0; g * c],
            terminal: vec![false; c],
            next: 0,
            len: 0,
        }
    }

    /// Transitions stored per learner.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is stored yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one step of `R` environments (`R` transitions per learner),
    /// overwriting the oldest once full.
    pub fn push(&mut self, step: StepBatch<'_>) {
        let (c, g, l) = (self.shape.capacity, self.shape.groups, self.shape.obs_len);
        let rows = step.terminal.len();
        for r in 0..rows {
            let slot = self.next;
            for group in 0..g {
                let from = (group * rows + r) * l;
                let to = (group * c + slot) * l;
                self.obs[to..to + l].copy_from_slice(&step.obs[from..from + l]);
                self.next_obs[to..to + l].copy_from_slice(&step.next_obs[from..from + l]);
                self.actions[group * c + slot] = step.actions[r * g + group];
                self.rewards[group * c + slot] = step.rewards[r * g + group];
            }
            self.terminal[slot] = step.terminal[r];
            self.next = (slot + 1) % c;
            self.len = (self.len + 1).min(c);
        }
    }

    /// Draws `size` transitions per learner, uniformly with replacement and
    /// independently for each learner, into `out`.
    ///
    /// # Panics
    /// If the buffer is empty.
    pub fn sample(&self, size: usize, rng: &mut SimRng, out: &mut ReplayBatch) {
        assert!(!self.is_empty(), "sampling an empty replay buffer");
        let (c, g, l) = (self.shape.capacity, self.shape.groups, self.shape.obs_len);
        out.size = size;
        out.obs.resize(g * size * l, 0.0);
        out.next_obs.resize(g * size * l, 0.0);
        out.actions.resize(g * size, 0);
        out.rewards.resize(g * size, 0.0);
        out.terminal.resize(g * size, false);
        for group in 0..g {
            for b in 0..size {
                let slot = rng.random_range(0..self.len);
                let (from, to) = ((group * c + slot) * l, (group * size + b) * l);
                out.obs[to..to + l].copy_from_slice(&self.obs[from..from + l]);
                out.next_obs[to..to + l].copy_from_slice(&self.next_obs[from..from + l]);
                let row = group * size + b;
                out.actions[row] = i64::from(self.actions[group * c + slot]);
                out.rewards[row] = self.rewards[group * c + slot];
                out.terminal[row] = self.terminal[slot];
            }
        }
    }
}
