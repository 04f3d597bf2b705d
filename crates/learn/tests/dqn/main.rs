//! The DQN learner's tests: one binary (Burn makes every test binary large
//! to link), one module per concern.

mod config;
mod loss;
mod model;
mod replay;
#[path = "../support/mod.rs"]
mod support;
mod training;

pub use support::scenario;

use pursuit_learn::dqn::{DqnConfig, ValidDqnConfig};

/// A configuration small enough for tests: `total_steps` environment steps
/// on 8 environments, exploring for the first half, with a small buffer,
/// early learning and frequent target updates.
pub fn small_config(total_steps: u64) -> ValidDqnConfig {
    DqnConfig {
        envs: 8,
        total_steps,
        learning_starts: 256,
        buffer_size: 10_000,
        batch_size: 64,
        train_every: 4,
        target_update: 256,
        exploration_fraction: 0.5,
        steps_per_point: 256,
        learning_rate: 1e-3,
        hidden: vec![32, 32],
        ..DqnConfig::default()
    }
    .check()
    .expect("a valid test configuration")
}
