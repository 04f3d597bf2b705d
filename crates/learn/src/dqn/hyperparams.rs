//! DQN's hyper-parameters: [`DqnConfig`] deserialises freely (TOML, unknown
//! keys rejected, every key optional) and [`DqnConfig::check`] turns it into
//! the [`ValidDqnConfig`] that training accepts, so an invalid configuration
//! never reaches the loop.

use pursuit_reward::RewardConfig;
use serde::{Deserialize, Serialize};

use super::errors::DqnParamsError;
use crate::common::backend::Backend;
use crate::common::network::Activation;
use crate::common::obs::ObsSwitches;
use crate::common::params::{
    self, LearnerParams, Shared, Valid, at_least_one, positive, require, unit, widths,
};

/// Every DQN setting; see the module documentation. The paper gives none
/// of DQN's values; the defaults are common DQN practice (Stable-Baselines3's
/// and the double-DQN paper's), adjusted to this task in docs/DECISIONS.md
/// ("DQN"). Step counts are environment steps summed over the parallel
/// environments, as MAPPO's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DqnConfig {
    /// Burn backend of the networks.
    pub backend: Backend,
    /// Adam's learning rate.
    pub learning_rate: f64,
    /// Discount γ.
    pub gamma: f32,
    /// Transitions kept per spider in the replay buffer.
    pub buffer_size: usize,
    /// Transitions per spider in a minibatch.
    pub batch_size: usize,
    /// Environment steps of pure exploration before the first update.
    pub learning_starts: u64,
    /// Environment steps per gradient step (with the defaults, `envs = 16`
    /// and `8`, two gradient steps follow each step of the parallel
    /// environments).
    pub train_every: u64,
    /// Environment steps between hard updates of the target networks
    /// (counted from the start of the run).
    pub target_update: u64,
    /// Double DQN: the online network chooses the next action, the target
    /// network values it.
    pub double: bool,
    /// ε at the start of training.
    pub eps_start: f32,
    /// ε after the decay, kept to the end.
    pub eps_end: f32,
    /// Share of `total_steps` over which ε decays linearly.
    pub exploration_fraction: f32,
    /// Training budget in environment steps.
    pub total_steps: u64,
    /// Stop when the mean episode reward has not improved for this many
    /// environment steps (MAPPO's rule, SPEC section 6); `0` never stops
    /// early.
    pub patience: u64,
    /// Environments stepped in parallel (batched in one forward pass).
    pub envs: usize,
    /// Environment steps between learning-curve points (and early-stopping
    /// checks); a multiple of `envs`.
    pub steps_per_point: u64,
    /// Width of the Q-networks' per-fly-slot encoder (`SlotEncoder`); `0`
    /// feeds the raw local observation to the perceptron.
    pub fly_encoder: usize,
    /// Hidden widths of each Q-network.
    pub hidden: Vec<usize>,
    /// Hidden non-linearity.
    pub activation: Activation,
    /// Where the Huber loss turns from quadratic to linear (in scaled
    /// reward units).
    pub huber_delta: f32,
    /// Global gradient-norm bound over the bank's gradients; `0` disables it.
    pub max_grad_norm: f32,
    /// Rewards are multiplied by this before learning; reported episode
    /// rewards are unscaled.
    pub reward_scale: f32,
    /// Observation switches (`[obs]`) of the local observation.
    pub obs: ObsSwitches,
    /// Fly counts of the training episodes, as `MappoConfig::fly_mix`: an
    /// equal share of the environment steps for each distinct count (`envs`
    /// at least the number of counts); empty: the training scenario's count.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub fly_mix: Vec<usize>,
    /// Reward scheme and weights (`[reward]`; each spider learns from its
    /// own component `r^i`).
    pub reward: RewardConfig,
}

impl Default for DqnConfig {
    fn default() -> Self {
        DqnConfig {
            backend: Backend::Flex,
            learning_rate: 5e-4,
            gamma: 0.99,
            buffer_size: 100_000,
            batch_size: 128,
            learning_starts: 5_000,
            train_every: 8,
            target_update: 2_000,
            double: true,
            eps_start: 1.0,
            eps_end: 0.05,
            exploration_fraction: 0.2,
            total_steps: 1_000_000,
            patience: 100_000,
            envs: 16,
            steps_per_point: 2_048,
            fly_encoder: 32,
            hidden: vec![64, 64],
            activation: Activation::Relu,
            huber_delta: 1.0,
            max_grad_norm: 10.0,
            reward_scale: 0.1,
            obs: ObsSwitches::default(),
            fly_mix: Vec::new(),
            reward: RewardConfig::default(),
        }
    }
}

/// A configuration that passed [`DqnConfig::check`]; read it through `Deref`.
pub type ValidDqnConfig = Valid<DqnConfig>;

impl Valid<DqnConfig> {
    /// Parses and checks a TOML configuration.
    pub fn from_toml(text: &str) -> Result<ValidDqnConfig, DqnParamsError> {
        DqnConfig::from_toml(text)?.check()
    }

    /// The default configuration, checked (named as MAPPO's, although the
    /// paper gives no DQN values).
    pub fn paper() -> ValidDqnConfig {
        DqnConfig::default()
            .check()
            .expect("the default configuration is valid")
    }

    /// Environment steps of the ε decay, `exploration_fraction · total_steps`
    /// rounded; early stopping does not count them.
    pub fn exploration_steps(&self) -> u64 {
        (f64::from(self.exploration_fraction) * self.total_steps as f64).round() as u64
    }

    /// ε after `steps` environment steps: linear from `eps_start` to
    /// `eps_end` over `exploration_fraction · total_steps`, then `eps_end`.
    pub fn epsilon(&self, steps: u64) -> f32 {
        let decay = f64::from(self.exploration_fraction) * self.total_steps as f64;
        let progress = if decay > 0.0 {
            (steps as f64 / decay).min(1.0)
        } else {
            1.0
        };
        let (start, end) = (f64::from(self.eps_start), f64::from(self.eps_end));
        (start + (end - start) * progress) as f32
    }
}

impl DqnConfig {
    /// Parses a TOML configuration without checking its values.
    pub fn from_toml(text: &str) -> Result<DqnConfig, DqnParamsError> {
        params::from_toml(text)
    }

    /// The configuration as TOML.
    pub fn to_toml(&self) -> String {
        params::to_toml(self)
    }

    /// Checks every value; the error names the first offending key.
    pub fn check(self) -> Result<ValidDqnConfig, DqnParamsError> {
        self.validate()?;
        Ok(Valid(self))
    }
}

impl LearnerParams for DqnConfig {
    const LEARNER: &'static str = "DQN";
    const PER_SPIDER: &'static str = "Q-network";

    fn shared(&self) -> Shared<'_> {
        Shared {
            learning_rate: self.learning_rate,
            gamma: self.gamma,
            envs: self.envs,
            total_steps: self.total_steps,
            max_grad_norm: self.max_grad_norm,
            reward_scale: self.reward_scale,
            obs: &self.obs,
            fly_mix: &self.fly_mix,
            reward: &self.reward,
        }
    }

    fn obs_mut(&mut self) -> &mut ObsSwitches {
        &mut self.obs
    }

    fn validate_own(&self) -> Result<(), DqnParamsError> {
        let c = self;
        at_least_one("buffer_size", c.buffer_size)?;
        at_least_one("batch_size", c.batch_size)?;
        at_least_one("train_every", c.train_every)?;
        at_least_one("target_update", c.target_update)?;
        unit("eps_start", c.eps_start)?;
        unit("eps_end", c.eps_end)?;
        unit("exploration_fraction", c.exploration_fraction)?;
        require(
            "steps_per_point",
            c.steps_per_point,
            c.steps_per_point >= 1 && c.steps_per_point.is_multiple_of(c.envs as u64),
            "a positive multiple of `envs`",
        )?;
        widths("hidden", &c.hidden)?;
        positive("huber_delta", c.huber_delta)
    }
}
