//! MAPPO's hyper-parameters: [`MappoConfig`] deserialises freely (TOML,
//! unknown keys rejected, every key optional with the paper's value as
//! default) and [`MappoConfig::check`] turns it into the [`ValidMappoConfig`]
//! that training accepts, so an invalid configuration never reaches the loop.

use pursuit_reward::RewardConfig;
use serde::{Deserialize, Serialize};

use super::errors::MappoParamsError;
use crate::common::backend::Backend;
use crate::common::network::Activation;
pub use crate::common::obs::ObsSwitches;
use crate::common::params::{
    self, LearnerParams, Shared, Valid, at_least_one, non_negative, positive, require, unit, widths,
};

/// One actor per spider or one for all.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ActorSharing {
    /// A dedicated actor per spider (the paper's decentralised actors read
    /// literally), stacked so that all run in one batched product per layer.
    Dedicated,
    /// One actor's weights shared by every spider, each running it on its
    /// own observation, whose one-hot identity tells the spiders apart:
    /// parameter sharing, as MAPPO is usually run (Yu et al. 2022). The
    /// default: every spider's experience trains the one set of weights,
    /// which is shorter on every cell of the default grid with two or more
    /// spiders (docs/DECISIONS.md).
    #[default]
    Shared,
}

/// Which return the centralised critic estimates, and so whose advantage
/// each spider's actor follows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Credit {
    /// `V(s)` has one output per spider, the return of that spider's own
    /// shaped reward; spider `i` follows its own advantage.
    #[default]
    Individual,
    /// `V(s)` estimates the team return (the sum over spiders); every spider
    /// follows the team's advantage.
    Team,
}

/// How the actors and the critic read what they see.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Architecture {
    /// SPEC section 5's fixed-width observations: one actor input per
    /// spider count, fly slots up to `max_flies` (read through the
    /// fly-slot encoder), a perceptron critic on the global state. A model
    /// serves one spider count on one grid.
    #[default]
    Slots,
    /// Sets of entity tokens (`mappo::set`): each spider sees itself, the
    /// other spiders and the active flies through a permutation-invariant
    /// encoder shared by every spider, so one model serves any number of
    /// spiders and flies on any grid of the same action set. Trains on
    /// `spider_mix` × `fly_mix`.
    Set,
}

impl Architecture {
    fn is_slots(&self) -> bool {
        *self == Architecture::Slots
    }
}

/// Every MAPPO setting; see the module documentation. Defaults are the
/// paper's where it gives one (learning rate, clip, γ, λ, steps per update,
/// epochs, minibatch, budget, patience) and common PPO practice elsewhere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MappoConfig {
    /// Burn backend of the networks.
    pub backend: Backend,
    /// Adam's learning rate (paper: 3e-4).
    pub learning_rate: f64,
    /// PPO's clip range ε (paper: 0.2).
    pub clip: f32,
    /// Discount γ (paper: 0.99).
    pub gamma: f32,
    /// GAE's λ (paper: 0.95).
    pub gae_lambda: f32,
    /// Environment steps per update, over all parallel environments
    /// (paper: 2048); a multiple of `envs`.
    pub steps_per_update: usize,
    /// Passes over each rollout (paper: 10).
    pub epochs: usize,
    /// Environment steps per minibatch (paper: 64); each carries every
    /// spider's transition, so an actor minibatch holds `minibatch · N` rows.
    pub minibatch: usize,
    /// Training budget in environment steps (paper: 1,000,000).
    pub total_steps: u64,
    /// Stop when the mean episode reward has not improved for this many
    /// environment steps (paper: 100,000); `0` never stops early.
    pub patience: u64,
    /// Environments stepped in parallel (batched in one forward pass).
    pub envs: usize,
    /// Dedicated or shared actors.
    pub actors: ActorSharing,
    /// Individual or team credit.
    pub credit: Credit,
    /// Width of the actors' per-fly-slot encoder (one layer shared by all
    /// fly slots, sum-pooled; see `SlotEncoder`); `0` feeds the raw
    /// observation to the actor's perceptron.
    pub fly_encoder: usize,
    /// Hidden widths of each actor.
    pub actor_hidden: Vec<usize>,
    /// Hidden widths of the critic.
    pub critic_hidden: Vec<usize>,
    /// Hidden non-linearity of both networks (default ReLU, as the MAPPO
    /// reference: Burn's CPU backends compute `tanh` with scalar `libm`
    /// calls, which took half of an update's time in a profile).
    pub activation: Activation,
    /// Weight of the entropy bonus.
    pub entropy_coef: f32,
    /// Weight of the value loss.
    pub value_coef: f32,
    /// Global gradient-norm bound, applied to the actors' and the critic's
    /// gradients separately (as the MAPPO reference does); `0` disables it.
    pub max_grad_norm: f32,
    /// Rewards are multiplied by this before learning (returns, values);
    /// reported episode rewards are unscaled.
    pub reward_scale: f32,
    /// Normalise advantages over each rollout (zero mean, unit variance).
    pub normalize_advantages: bool,
    /// Observation switches (`[obs]`).
    pub obs: ObsSwitches,
    /// Fly counts of the training episodes, so that one model learns a
    /// whole range (SPEC section 5's variable-object representation): each
    /// distinct count gets an equal share of the environment steps (every
    /// reset takes the count with the fewest steps so far; `envs` must be at
    /// least the number of counts); empty: every episode has the training
    /// scenario's count. The fly slots (`obs.max_flies`) default to the
    /// largest count.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub fly_mix: Vec<usize>,
    /// Reward scheme and weights (`[reward] scheme = "hungarian"`, the
    /// paper's method; `"closest"`, `"baseline"`).
    pub reward: RewardConfig,
    /// How the networks read the world (default `"slots"`; `"set"` for
    /// one model over every team and swarm size, see [`Architecture`]).
    /// Under `"set"` one network serves every spider (`actors` does not
    /// apply) and `fly_encoder` is the width of the entity encoders.
    #[serde(skip_serializing_if = "Architecture::is_slots")]
    pub architecture: Architecture,
    /// Spider counts of the training episodes (`architecture = "set"`
    /// only): `envs` is split evenly between them, so each gets an equal
    /// share of the steps, and within each the fly counts of `fly_mix`
    /// get equal shares; empty: the training scenario's count.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub spider_mix: Vec<usize>,
}

impl Default for MappoConfig {
    fn default() -> Self {
        MappoConfig {
            backend: Backend::Flex,
            learning_rate: 3e-4,
            clip: 0.2,
            gamma: 0.99,
            gae_lambda: 0.95,
            steps_per_update: 2048,
            epochs: 10,
            minibatch: 64,
            total_steps: 1_000_000,
            patience: 100_000,
            envs: 16,
            actors: ActorSharing::Shared,
            credit: Credit::Individual,
            fly_encoder: 32,
            actor_hidden: vec![64, 64],
            critic_hidden: vec![64, 64],
            activation: Activation::Relu,
            entropy_coef: 0.01,
            value_coef: 0.5,
            max_grad_norm: 10.0,
            reward_scale: 0.1,
            normalize_advantages: true,
            obs: ObsSwitches::default(),
            fly_mix: Vec::new(),
            reward: RewardConfig::default(),
            architecture: Architecture::Slots,
            spider_mix: Vec::new(),
        }
    }
}

/// A configuration that passed [`MappoConfig::check`]; read it through `Deref`.
pub type ValidMappoConfig = Valid<MappoConfig>;

impl Valid<MappoConfig> {
    /// Parses and checks a TOML configuration.
    pub fn from_toml(text: &str) -> Result<ValidMappoConfig, MappoParamsError> {
        MappoConfig::from_toml(text)?.check()
    }

    /// The default configuration, checked.
    pub fn paper() -> ValidMappoConfig {
        MappoConfig::default()
            .check()
            .expect("the default configuration is valid")
    }

    /// Rollout steps per environment per update.
    pub fn horizon(&self) -> usize {
        self.steps_per_update / self.envs
    }
}

impl MappoConfig {
    /// The set architecture's one-model defaults (`configs/mappo-set.toml`):
    /// every cell of the experiment grid, spider counts 1–4 × fly counts
    /// 1–10, in one model. Forty environments (ten per spider count, one
    /// per fly count), so an update of 4,000 steps holds 100 steps of each;
    /// 32 minibatches per pass, as the per-cell default; the per-cell
    /// budget (1,000,000 steps, a quarter of what the four per-spider-count
    /// models of the grid take together) and twice its patience, since the
    /// criterion averages forty cells.
    pub fn one_model() -> MappoConfig {
        MappoConfig {
            architecture: Architecture::Set,
            spider_mix: vec![1, 2, 3, 4],
            fly_mix: (1..=10).collect(),
            envs: 40,
            steps_per_update: 4000,
            minibatch: 125,
            total_steps: 1_000_000,
            patience: 200_000,
            ..MappoConfig::default()
        }
    }

    /// Parses a TOML configuration without checking its values.
    pub fn from_toml(text: &str) -> Result<MappoConfig, MappoParamsError> {
        params::from_toml(text)
    }

    /// The configuration as TOML.
    pub fn to_toml(&self) -> String {
        params::to_toml(self)
    }

    /// Checks every value; the error names the first offending key.
    pub fn check(self) -> Result<ValidMappoConfig, MappoParamsError> {
        self.validate()?;
        Ok(Valid(self))
    }
}

impl LearnerParams for MappoConfig {
    const LEARNER: &'static str = "MAPPO";
    const PER_SPIDER: &'static str = "actor input";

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

    fn any_size(&self) -> bool {
        self.architecture == Architecture::Set
    }

    fn validate_own(&self) -> Result<(), MappoParamsError> {
        let c = self;
        positive("clip", c.clip)?;
        unit("gae_lambda", c.gae_lambda)?;
        require(
            "steps_per_update",
            c.steps_per_update,
            c.steps_per_update >= c.envs && c.steps_per_update.is_multiple_of(c.envs),
            "a positive multiple of `envs`",
        )?;
        at_least_one("epochs", c.epochs)?;
        require(
            "minibatch",
            c.minibatch,
            (1..=c.steps_per_update).contains(&c.minibatch),
            "between 1 and `steps_per_update`",
        )?;
        widths("actor_hidden", &c.actor_hidden)?;
        widths("critic_hidden", &c.critic_hidden)?;
        non_negative("entropy_coef", c.entropy_coef)?;
        positive("value_coef", c.value_coef)?;
        let set = c.architecture == Architecture::Set;
        require(
            "spider_mix",
            format!("{:?}", c.spider_mix),
            set || c.spider_mix.is_empty(),
            "empty unless `architecture = \"set\"` (a slots model serves one spider count)",
        )?;
        let distinct = c
            .spider_mix
            .iter()
            .enumerate()
            .all(|(i, n)| *n >= 1 && !c.spider_mix[..i].contains(n));
        require(
            "spider_mix",
            format!("{:?}", c.spider_mix),
            distinct,
            "distinct spider counts ≥ 1 (each gets an equal share of the steps)",
        )?;
        require(
            "fly_encoder",
            c.fly_encoder,
            !set || c.fly_encoder >= 1,
            "at least 1 under `architecture = \"set\"` (the width of its entity encoders)",
        )?;
        let groups = c.spider_mix.len().max(1);
        require(
            "envs",
            c.envs,
            c.envs.is_multiple_of(groups) && c.envs / groups >= c.fly_mix.len().max(1),
            "a multiple of the number of counts in `spider_mix`, with at least as many environments per spider count as counts in `fly_mix`",
        )
    }
}
