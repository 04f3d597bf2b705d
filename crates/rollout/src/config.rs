//! The planner's configuration: a [`RolloutConfig`] that deserialises freely
//! and the [`ValidRolloutConfig`] the planner accepts.

use serde::{Deserialize, Serialize};

use crate::error::RolloutError;

/// The base policy the rollout simulates, and whose action wins ties.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BasePolicy {
    /// `pursuit_heuristics::closest_action` for every spider (SPEC section 6).
    #[default]
    Closest,
    /// `pursuit_heuristics::HungarianGreedy`: greedy towards the allocated fly.
    HungarianGreedy,
}

impl BasePolicy {
    /// The name in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            BasePolicy::Closest => "closest",
            BasePolicy::HungarianGreedy => "hungarian-greedy",
        }
    }
}

/// How far each simulation runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Horizon {
    /// The first joint step, then `depth` steps of the base policy, then the
    /// terminal estimate.
    #[default]
    Fixed,
    /// The base policy until the episode ends (every fly captured or
    /// `max_steps`); no terminal estimate is needed.
    Episode,
}

/// Which first-step actions are scored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Search {
    /// Bertsekas's multiagent rollout: spiders decide one at a time, about
    /// `|A|·N` candidates per step.
    #[default]
    AgentByAgent,
    /// Standard rollout over all `|A|^N` joint actions; at most
    /// [`JOINT_MAX_SPIDERS`] spiders.
    Joint,
}

/// The most sampled fly futures per candidate: every sample keeps its own
/// generator and simulation state, so a typo such as `samples = 4000000000`
/// would otherwise abort on the allocation of the first decision.
pub const MAX_SAMPLES: u32 = 10_000;

/// The deepest fixed horizon: beyond any step limit this workspace uses,
/// and a simulation past the episode's end draws nothing.
pub const MAX_DEPTH: u32 = 100_000;

/// The most spiders `search = "joint"` accepts (`4^4 = 256` joint actions).
pub const JOINT_MAX_SPIDERS: usize = 4;

/// How the flies still free at the horizon are scored, in steps. For each
/// free fly the estimate uses its *effective distance*: the smallest, over
/// spiders, of the Manhattan distance plus the parity penalty ([`Parity`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Terminal {
    /// Nothing: the score is the steps simulated.
    Zero,
    /// The largest effective distance over free flies: the last capture.
    MaxMin,
    /// The sum of effective distances over free flies.
    #[default]
    SumMin,
}

/// The extra cost of an even spider–fly distance, applied only under rules
/// where parity is invariant (`fly_moves = neighbours`, no `stay`, no capture
/// on landing; SPEC section 2): from even distance a spider cannot capture
/// until it has been blocked once.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Parity {
    /// No penalty: parity is ignored.
    Off,
    /// `parity_penalty` steps.
    Constant,
    /// The steps the spider needs to bump the nearest wall: its distance to
    /// the edge plus one.
    #[default]
    Wall,
}

/// Everything the planner can be told, with SPEC section 6's defaults.
///
/// Deserialises from TOML with every key optional; unknown keys are errors.
/// [`RolloutConfig::validate`] gives the form the planner accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RolloutConfig {
    /// Base-policy steps simulated after the first joint step (`horizon = "fixed"`).
    pub depth: u32,
    /// Sampled fly futures `K` per candidate, shared by all candidates
    /// (common random numbers).
    pub samples: u32,
    /// The base policy.
    pub base: BasePolicy,
    /// Fixed depth or the whole episode.
    pub horizon: Horizon,
    /// Agent-by-agent or joint.
    pub search: Search,
    /// The terminal estimate at a fixed horizon.
    pub terminal: Terminal,
    /// The parity penalty inside the terminal estimate.
    pub parity: Parity,
    /// The penalty in steps for `parity = "constant"`.
    pub parity_penalty: u32,
}

/// The default number of sampled fly futures, chosen by the time budget of
/// the 40-cell experiment (see the crate README).
pub const DEFAULT_SAMPLES: u32 = 32;

impl Default for RolloutConfig {
    fn default() -> Self {
        RolloutConfig {
            depth: 15,
            samples: DEFAULT_SAMPLES,
            base: BasePolicy::Closest,
            horizon: Horizon::Fixed,
            search: Search::AgentByAgent,
            terminal: Terminal::default(),
            parity: Parity::default(),
            parity_penalty: 6,
        }
    }
}

impl RolloutConfig {
    /// Parses a TOML table (every key optional) and validates it.
    pub fn from_toml(text: &str) -> Result<ValidRolloutConfig, RolloutError> {
        let config: RolloutConfig =
            toml::from_str(text).map_err(|e| RolloutError::Toml(e.to_string()))?;
        config.validate()
    }

    /// The configuration as a complete TOML table.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a rollout configuration always serialises")
    }

    /// Checks the settings that do not depend on the scenario; the joint
    /// search's spider limit is checked when a planner is built.
    pub fn validate(self) -> Result<ValidRolloutConfig, RolloutError> {
        if self.depth == 0 {
            return Err(RolloutError::ZeroDepth);
        }
        if self.samples == 0 {
            return Err(RolloutError::ZeroSamples);
        }
        if self.samples > MAX_SAMPLES {
            return Err(RolloutError::TooMany {
                key: "samples",
                value: self.samples,
                limit: MAX_SAMPLES,
            });
        }
        if self.depth > MAX_DEPTH {
            return Err(RolloutError::TooMany {
                key: "depth",
                value: self.depth,
                limit: MAX_DEPTH,
            });
        }
        Ok(ValidRolloutConfig(self))
    }
}

/// A [`RolloutConfig`] that passed [`RolloutConfig::validate`]: the only form
/// a planner is built from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ValidRolloutConfig(RolloutConfig);

impl ValidRolloutConfig {
    /// The settings.
    pub fn get(&self) -> &RolloutConfig {
        &self.0
    }
}

impl Default for ValidRolloutConfig {
    fn default() -> Self {
        RolloutConfig::default()
            .validate()
            .expect("the defaults are valid")
    }
}
