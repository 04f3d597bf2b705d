//! The Spiders-and-Flies world as a reinforcement-learning environment, with
//! no learning framework attached: [`World`] is one world with the allocation
//! and the reward a learner sees, and [`VecEnv`] is `E` copies of it stepped
//! in lockstep, resetting themselves, writing into flat caller buffers.
//!
//! A key design decision of this crate is that it arranges and computes
//! nothing of its own: the step, the encoders and the allocation are
//! `pursuit-env`'s, the rewards `pursuit-reward`'s. It exists so that every
//! consumer (the Burn learners, the Python binding) drives the world in the
//! same order (allocate on the state at the start of a step, step, reward,
//! allocate again), and so that none of them needs Burn to do it.
//!
//! Each copy of a [`VecEnv`] owns its generator and its scratch buffers, so
//! stepping copies in parallel ([`Exec::Parallel`]) gives bit-for-bit the
//! results of stepping them one after another.
//!
//! ```
//! use pursuit_env::{Action, ObsConfig, Scenario, Status};
//! use pursuit_reward::RewardConfig;
//! use pursuit_vecenv::World;
//!
//! let scenario = Scenario::paper(2, 3)?;
//! let mut world = World::new(scenario, ObsConfig::default(), RewardConfig::default(), 7)?;
//! let status = world.step(&[Action::Up, Action::Left])?;
//! assert_eq!(status, Status::Running);
//! assert_eq!(world.rewards().len(), 2);
//! # Ok::<(), pursuit_env::EnvError>(())
//! ```

mod vec_env;
mod world;

pub use vec_env::{EpisodeStats, Exec, Final, Layout, VecEnv, View, episode_seed};
pub use world::World;
