//! `E` copies of one scenario stepped in lockstep: `pursuit-vecenv`'s
//! [`VecEnv`], which needs no learning framework and is shared with the
//! Python binding. MAPPO uses [`VecEnv::observe`] and [`VecEnv::step`]
//! (actor observations and global states), the independent learners
//! [`VecEnv::observe_local`] and [`VecEnv::step_local`] (SPEC section 5's
//! local view for DQN); both lay observations out agent-major
//! (`[N, E, len]`), one contiguous block per network of a bank.

pub use pursuit_vecenv::{EpisodeStats, VecEnv};
