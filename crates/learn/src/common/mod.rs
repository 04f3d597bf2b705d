//! Pieces every learner shares: backends, networks, vectorised
//! environments, the rollout buffer, GAE, gradient clipping, seeds and
//! learning curves.

pub mod backend;
pub mod buffer;
pub mod clip;
pub mod curve;
pub mod gae;
pub mod network;
pub mod seed;
pub mod vec_env;
