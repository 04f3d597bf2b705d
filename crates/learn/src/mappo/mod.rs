//! MAPPO (Yu et al., 2022) for Spiders and Flies, as the source paper uses
//! it: a decentralised actor per spider on its own observation (by
//! default one set of weights that every spider runs, see `ActorSharing`), one
//! centralised critic `V(s)` on the global state, PPO-clip with GAE(λ),
//! trained on the multi-component shaped reward with Hungarian allocation.
//!
//! The files follow one pattern that other learners repeat:
//! [`hyperparams`] (configuration and its checked form), [`errors`] (why a
//! configuration is rejected), [`algorithm`] (the training loop), [`loss`],
//! [`model`] (networks and model folders) and [`policy`] (serving a model).
//!
//! Actions are not masked. Masking moves into the grid edge would look
//! harmless, but under the `paper` rules a blocked move is the only way to
//! change the parity of a spider–fly distance (docs/DECISIONS.md, "the
//! parity trap"), so a masked spider could never catch a fly at even
//! distance alone. The observation's `blocked` bits tell the actor instead.

pub mod algorithm;
pub mod errors;
pub mod hyperparams;
pub mod loss;
pub mod model;
pub mod policy;
pub mod set;

pub use algorithm::train;
pub use errors::MappoParamsError;
pub use hyperparams::{
    ActorSharing, Architecture, Credit, MappoConfig, ObsSwitches, ValidMappoConfig,
};
pub use model::{ActorNet, MappoModel, MappoNet, ModelSpec, NetShape, architecture_of};
pub use policy::{MappoPolicy, Sampling};
pub use set::{SetModel, SetPolicy};
