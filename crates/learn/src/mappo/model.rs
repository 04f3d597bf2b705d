//! The MAPPO networks, the trained model with its description, and model
//! folders: `model.bpk` (Burn's burnpack weights) beside `model.toml` (the
//! training configuration and the scenario shape), so a model can be loaded
//! without knowing how it was trained and refuses scenarios it cannot serve.

use std::path::Path;

use burn::module::Module;
use burn::tensor::{Device, Tensor};
use pursuit_env::SimRng;

use super::hyperparams::{ActorSharing, Architecture, Credit, MappoConfig};
use crate::common::folder;
use crate::common::network::{BankShape, MlpBank, SlotEncoder, SlotLayout, SlotMlp};
use crate::error::LearnError;

pub use crate::common::folder::{FORMAT, SPEC_FILE, WEIGHTS_FILE};

/// The actors: one bank of `N` networks (or of one shared network), each
/// an optional fly-slot encoder (`fly_encoder`) followed by a perceptron
/// from the encoded observation to action logits,
/// `[G, R, agent_len] → [G, R, actions]`.
pub type ActorNet = SlotMlp;

/// The actors and the centralised critic.
#[derive(Module, Debug)]
pub struct MappoNet {
    /// Actor observation → action logits.
    pub actor: ActorNet,
    /// Global state → one value per spider (individual credit) or one.
    pub critic: MlpBank,
}

/// The shapes of a [`MappoNet`], derived from a [`ModelSpec`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NetShape {
    /// The fly-slot layout of actor observations and the encoder's width,
    /// when the actors encode slots.
    pub slots: Option<(SlotLayout, usize)>,
    /// The actor bank (its input is the encoded observation).
    pub actor: BankShape,
    /// The critic (a bank of one).
    pub critic: BankShape,
    /// Spiders `N`.
    pub spiders: usize,
}

impl NetShape {
    /// Actor groups reshape to `[N · B, actions]` in agent-major order.
    pub fn actions(&self) -> usize {
        self.actor.output
    }

    /// Critic outputs per state (`N` or `1`).
    pub fn values(&self) -> usize {
        self.critic.output
    }
}

impl MappoNet {
    /// Fresh networks initialised from `rng` (see [`MlpBank::init`]): the
    /// policy head starts near uniform (gain 0.01), the value head at gain 1.
    pub fn init(shape: &NetShape, rng: &mut SimRng, device: &Device) -> MappoNet {
        MappoNet {
            actor: SlotMlp::init(shape.slots, &shape.actor, 0.01, rng, device),
            critic: MlpBank::init(&shape.critic, 1.0, rng, device),
        }
    }

    /// Networks of zeros, to load weights into.
    pub fn zeros(shape: &NetShape, device: &Device) -> MappoNet {
        MappoNet {
            actor: SlotMlp::zeros(shape.slots, &shape.actor, device),
            critic: MlpBank::zeros(&shape.critic, device),
        }
    }

    /// Logits `[N · B, actions]` (agent-major: row `i · B + b`) from actor
    /// observations laid out `[N, B, agent_len]`.
    pub fn logits(&self, shape: &NetShape, obs: Tensor<3>) -> Tensor<2> {
        let [_, rows, width] = obs.dims();
        let groups = shape.actor.groups;
        let obs = obs.reshape([groups, shape.spiders * rows / groups, width]);
        self.actor
            .forward(obs)
            .reshape([shape.spiders * rows, shape.actions()])
    }

    /// Values `[B, values]` from global states `[B, global_len]`.
    pub fn values(&self, shape: &NetShape, global: Tensor<2>) -> Tensor<2> {
        let [rows, width] = global.dims();
        self.critic
            .forward(global.reshape([1, rows, width]))
            .reshape([rows, shape.values()])
    }
}

/// What a model folder's `model.toml` holds (see [`folder::ModelSpec`]).
pub type ModelSpec = folder::ModelSpec<MappoConfig>;

impl ModelSpec {
    /// The network shapes.
    pub fn shape(&self) -> Result<NetShape, LearnError> {
        let observer = self.observer(self.scenario()?)?;
        let c = &self.config;
        let groups = match c.actors {
            ActorSharing::Dedicated => self.spiders,
            ActorSharing::Shared => 1,
        };
        let values = match c.credit {
            Credit::Individual => self.spiders,
            Credit::Team => 1,
        };
        let slots = (c.fly_encoder > 0).then(|| {
            let n = self.spiders;
            let layout = SlotLayout {
                head: 2 + n + 2 * (n - 1),
                slots: self.max_flies,
                width: 4 + usize::from(c.obs.parity),
                tail: if c.obs.blocked {
                    self.rules.action_count()
                } else {
                    0
                },
            };
            (layout, c.fly_encoder)
        });
        if let Some((layout, _)) = slots {
            // The layout restates pursuit-env's documented encoding; a
            // mismatch is a bug in one of the two crates, not a user error.
            assert_eq!(
                layout.len(),
                observer.agent_len(),
                "the fly-slot layout disagrees with Observer::write_agent"
            );
        }
        Ok(NetShape {
            slots,
            actor: BankShape {
                groups,
                input: slots.map_or(observer.agent_len(), |(layout, hidden)| {
                    SlotEncoder::output(layout, hidden)
                }),
                hidden: c.actor_hidden.clone(),
                output: self.rules.action_count(),
                activation: c.activation,
            },
            critic: BankShape {
                groups: 1,
                input: observer.global_len(),
                hidden: c.critic_hidden.clone(),
                output: values,
                activation: c.activation,
            },
            spiders: self.spiders,
        })
    }
}

/// A trained MAPPO model: the networks on a plain (inference) device and
/// their description.
#[derive(Debug, Clone)]
pub struct MappoModel {
    /// The networks.
    pub net: MappoNet,
    /// Their description.
    pub spec: ModelSpec,
    /// Their shapes (derived from `spec`).
    pub shape: NetShape,
}

impl MappoModel {
    /// Saves `model.bpk` and `model.toml` into `dir`, creating it if needed.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<(), LearnError> {
        folder::save(dir.as_ref(), &self.spec, &self.net)
    }

    /// Loads a model folder on the backend its configuration names.
    pub fn load(dir: impl AsRef<Path>) -> Result<MappoModel, LearnError> {
        let spec = ModelSpec::read(dir.as_ref())?;
        let device = spec.config.backend.device();
        load_with(dir.as_ref(), spec, &device)
    }

    /// Loads a model folder onto `device` (a plain device).
    pub fn load_on(dir: impl AsRef<Path>, device: &Device) -> Result<MappoModel, LearnError> {
        let spec = ModelSpec::read(dir.as_ref())?;
        load_with(dir.as_ref(), spec, device)
    }

    /// The device the networks live on.
    pub fn device(&self) -> Device {
        self.net.critic.layers[0].weight.val().device()
    }
}

/// The architecture of the MAPPO model folder `dir` (which of
/// [`MappoModel::load`] and [`SetModel::load`](super::set::SetModel::load)
/// reads it).
pub fn architecture_of(dir: impl AsRef<Path>) -> Result<Architecture, LearnError> {
    Ok(ModelSpec::read(dir.as_ref())?.config.architecture)
}

fn load_with(dir: &Path, spec: ModelSpec, device: &Device) -> Result<MappoModel, LearnError> {
    if spec.config.architecture != Architecture::Slots {
        return Err(LearnError::ModelToml {
            path: dir.join(SPEC_FILE),
            message: "this is a set-architecture MAPPO model: load it with SetModel::load".into(),
        });
    }
    let shape = spec.shape()?;
    let net = folder::load_weights(dir, MappoNet::zeros(&shape, device))?;
    Ok(MappoModel { net, spec, shape })
}
