//! The DQN Q-networks, the trained model with its description, and model
//! folders (`model.bpk` beside `model.toml`, as MAPPO's; see
//! [`crate::common::folder`]).

use std::path::Path;

use burn::tensor::Device;

use super::hyperparams::DqnConfig;
use crate::common::folder;
use crate::common::network::{BankShape, SlotEncoder, SlotLayout, SlotMlp};
use crate::error::LearnError;

pub use crate::common::folder::{FORMAT, SPEC_FILE, WEIGHTS_FILE};

/// The shapes of the Q-network bank, derived from a [`ModelSpec`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct QShape {
    /// The fly-slot layout of local observations and the encoder's width,
    /// when the networks encode slots.
    pub slots: Option<(SlotLayout, usize)>,
    /// The bank: one network per spider (its input is the encoded observation).
    pub bank: BankShape,
    /// Length of a local observation.
    pub obs_len: usize,
}

impl QShape {
    /// Spiders, one network each.
    pub fn spiders(&self) -> usize {
        self.bank.groups
    }

    /// Actions, one value each.
    pub fn actions(&self) -> usize {
        self.bank.output
    }
}

/// What a model folder's `model.toml` holds (see [`folder::ModelSpec`]).
pub type ModelSpec = folder::ModelSpec<DqnConfig>;

impl ModelSpec {
    /// The network shapes.
    pub fn shape(&self) -> Result<QShape, LearnError> {
        let observer = self.observer(self.scenario()?)?;
        let c = &self.config;
        let obs_len = observer.local_len();
        let slots = (c.fly_encoder > 0).then(|| {
            let layout = SlotLayout {
                head: 2,
                slots: self.max_flies,
                width: 3 + usize::from(c.obs.parity),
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
                obs_len,
                "the fly-slot layout disagrees with Observer::write_local"
            );
        }
        Ok(QShape {
            slots,
            bank: BankShape {
                groups: self.spiders,
                input: slots.map_or(obs_len, |(layout, hidden)| {
                    SlotEncoder::output(layout, hidden)
                }),
                hidden: c.hidden.clone(),
                output: self.rules.action_count(),
                activation: c.activation,
            },
            obs_len,
        })
    }
}

/// A trained DQN model: the Q-network bank on a plain (inference) device
/// and its description.
#[derive(Debug, Clone)]
pub struct DqnModel {
    /// The online networks at the end of training.
    pub net: SlotMlp,
    /// Their description.
    pub spec: ModelSpec,
    /// Their shapes (derived from `spec`).
    pub shape: QShape,
}

impl DqnModel {
    /// Saves `model.bpk` and `model.toml` into `dir`, creating it if needed.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<(), LearnError> {
        folder::save(dir.as_ref(), &self.spec, &self.net)
    }

    /// Loads a model folder on the backend its configuration names.
    pub fn load(dir: impl AsRef<Path>) -> Result<DqnModel, LearnError> {
        let spec = ModelSpec::read(dir.as_ref())?;
        let device = spec.config.backend.device();
        load_with(dir.as_ref(), spec, &device)
    }

    /// Loads a model folder onto `device` (a plain device).
    pub fn load_on(dir: impl AsRef<Path>, device: &Device) -> Result<DqnModel, LearnError> {
        let spec = ModelSpec::read(dir.as_ref())?;
        load_with(dir.as_ref(), spec, device)
    }

    /// The device the networks live on.
    pub fn device(&self) -> Device {
        self.net.mlp.layers[0].weight.val().device()
    }
}

fn load_with(dir: &Path, spec: ModelSpec, device: &Device) -> Result<DqnModel, LearnError> {
    let shape = spec.shape()?;
    let net = folder::load_weights(dir, SlotMlp::zeros(shape.slots, &shape.bank, device))?;
    Ok(DqnModel { net, spec, shape })
}
