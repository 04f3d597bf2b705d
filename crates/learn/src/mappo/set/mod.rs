//! MAPPO over sets (`architecture = "set"`): one policy for every team and
//! swarm size.
//!
//! Each spider's actor reads its observation as three sets of entity
//! tokens ([`tokens`]): itself (cell, blocked moves), the other spiders
//! (relative cells) and the fly slots (relative cell, active, allocated to
//! it, parity), through a permutation-invariant encoder ([`net`]) whose
//! weights every spider shares. The centralised critic reads the same sets
//! with what only the global state holds (the time, which flies other
//! spiders are allocated) and values each spider's own return. No weight
//! depends on the number of spiders, of flies or on the grid, so one model
//! trains on a mix of spider and fly counts (`spider_mix`, `fly_mix`) and
//! plays any scenario of the same action set, unseen sizes included.
//!
//! The training loop ([`train`](fn@train)) is MAPPO's (PPO-clip, GAE, the same
//! configuration and early stopping); a rollout steps one vectorised
//! environment per spider count, and every spider of every world is one
//! row of one batched forward pass.

pub mod net;
pub mod policy;
pub mod tokens;
mod train;

use std::path::Path;

use burn::tensor::Device;
use pursuit_env::Scenario;

pub use self::net::{EncoderShape, SetEncoder, SetNet, SetShape};
pub use self::policy::SetPolicy;
pub use self::tokens::TokenLayout;
pub use self::train::train;
use super::hyperparams::Architecture;
use super::model::ModelSpec;
use crate::common::folder;
use crate::error::LearnError;

impl ModelSpec {
    /// The set networks' shapes (only the action set and the observation
    /// switches matter; no count does).
    pub fn set_shape(&self) -> SetShape {
        let c = &self.config;
        let actions = self.rules.action_count();
        let layout = self.token_layout(0, 0);
        let encoder = |own, fly, hidden: &Vec<usize>, output| EncoderShape {
            own,
            fly,
            width: c.fly_encoder,
            hidden: hidden.clone(),
            output,
            activation: c.activation,
        };
        SetShape {
            actor: encoder(
                layout.actor_own_len(),
                layout.actor_fly_len(),
                &c.actor_hidden,
                actions,
            ),
            critic: encoder(layout.own_len(), layout.fly_len(), &c.critic_hidden, 1),
        }
    }

    /// The token layout of rows with `others` other spiders and `flies` fly
    /// slots under the model's observation switches.
    pub fn token_layout(&self, others: usize, flies: usize) -> TokenLayout {
        let obs = &self.config.obs;
        TokenLayout {
            others,
            flies,
            parity: obs.parity,
            blocked: if obs.blocked {
                self.rules.action_count()
            } else {
                0
            },
        }
    }
}

/// A trained set-architecture MAPPO model: the networks on a plain
/// (inference) device and their description.
#[derive(Debug, Clone)]
pub struct SetModel {
    /// The networks.
    pub net: SetNet,
    /// Their description; `spiders` and `flies` are the largest counts of
    /// the training mix, and `config.architecture` is `Set`.
    pub spec: ModelSpec,
}

impl SetModel {
    /// Saves `model.bpk` and `model.toml` into `dir`, creating it if needed.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<(), LearnError> {
        folder::save(dir.as_ref(), &self.spec, &self.net)
    }

    /// Loads a model folder on the backend its configuration names.
    pub fn load(dir: impl AsRef<Path>) -> Result<SetModel, LearnError> {
        let spec = ModelSpec::read(dir.as_ref())?;
        let device = spec.config.backend.device();
        SetModel::load_with(dir.as_ref(), spec, &device)
    }

    /// Loads a model folder onto `device` (a plain device).
    pub fn load_on(dir: impl AsRef<Path>, device: &Device) -> Result<SetModel, LearnError> {
        let spec = ModelSpec::read(dir.as_ref())?;
        SetModel::load_with(dir.as_ref(), spec, device)
    }

    fn load_with(dir: &Path, spec: ModelSpec, device: &Device) -> Result<SetModel, LearnError> {
        if spec.config.architecture != Architecture::Set {
            return Err(LearnError::ModelToml {
                path: dir.join(folder::SPEC_FILE),
                message: "this is a slots-architecture MAPPO model: load it with MappoModel::load"
                    .into(),
            });
        }
        let net = folder::load_weights(dir, SetNet::zeros(&spec.set_shape(), device))?;
        Ok(SetModel { net, spec })
    }

    /// Whether the model can serve `scenario` (any counts and grid; see
    /// `ModelSpec::check_with`).
    pub fn check(&self, scenario: &Scenario) -> Result<(), LearnError> {
        self.spec.check(scenario)
    }
}
