//! Pieces every learner shares: the optimiser, backends, networks, vectorised
//! environments, the rollout buffer (MAPPO) and the replay buffer (DQN),
//! GAE, gradient clipping, seeds, observation switches, configuration
//! checks, model folders and learning curves.

pub mod adam;
pub mod backend;
pub mod buffer;
pub mod clip;
pub mod curve;
pub mod folder;
pub mod gae;
pub(crate) mod gradient;
pub(crate) mod inference;
pub mod network;
pub mod obs;
pub mod params;
pub mod replay;
pub mod seed;
pub(crate) mod trainer;
pub mod vec_env;
