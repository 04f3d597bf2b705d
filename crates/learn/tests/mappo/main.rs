//! The MAPPO learner's tests: one binary (Burn makes every test binary
//! large to link), one module per concern.

mod config;
mod gae;
mod loss;
mod model;
mod plumbing;
mod set;
#[path = "../support/mod.rs"]
mod support;
mod training;

pub use support::scenario;

use pursuit_learn::mappo::{MappoConfig, ValidMappoConfig};

/// A configuration small enough for tests: `total_steps` environment steps
/// in updates of 256, with a learning rate raised to learn in few updates.
pub fn small_config(total_steps: u64) -> ValidMappoConfig {
    MappoConfig {
        envs: 8,
        steps_per_update: 256,
        epochs: 4,
        minibatch: 64,
        total_steps,
        learning_rate: 1e-3,
        actor_hidden: vec![32, 32],
        critic_hidden: vec![32, 32],
        ..MappoConfig::default()
    }
    .check()
    .expect("a valid test configuration")
}
