//! Learned Spiders-and-Flies policies (SPEC section 6) on the Burn
//! deep-learning framework: MAPPO ([`mappo`]) and independent DQN learners
//! ([`dqn`]), built from shared machinery ([`common`]).
//!
//! A key design decision of this crate is that Burn sees only a few large
//! tensor operations: `E` environments × `N` spiders go through the actors
//! in one forward pass (one shared actor over all `E × N` rows, or the `N`
//! dedicated actors as one *bank* of stacked weights: one batched matrix
//! product per layer, whatever `N` is), and
//! everything small (action sampling, GAE, minibatch gathers) runs on the
//! host in plain loops. On CPU backends Burn's per-operation overhead, not
//! arithmetic, bounds the speed of networks this small.
//!
//! The actors read their observation through a *fly-slot encoder*
//! ([`common::network::SlotEncoder`]): one small layer shared by every fly
//! slot and summed over them, so that a rule learnt about one fly ("my
//! assigned fly is to my right, at odd distance") holds for all ten slots.
//! On 4 spiders × 10 flies it is the difference between a policy slower
//! than the `closest` heuristic and one twice as fast (see
//! `MappoConfig::fly_encoder`).
//!
//! Observations, allocations and rewards come from `pursuit-env` and
//! `pursuit-reward`; nothing here re-derives them. Every random source is
//! a `SimRng` seeded from the run's seed (network initialisation included:
//! weights are drawn on the host, not by Burn's process-wide generator),
//! so a training run is reproducible bit for bit. Nothing here prints.
//!
//! Speed notes: the `flex` backend (the default) trains about 1.6 times faster than
//! `ndarray` here (see the `backends` example); and training starts by
//! raising glibc's heap-trim threshold (`keep_freed_memory` in
//! [`common::backend`]), without which a quarter of a run went to page
//! faults on memory the allocator had returned to the kernel.
//!
//! ```no_run
//! use pursuit_env::Scenario;
//! use pursuit_learn::mappo::{self, Sampling, ValidMappoConfig};
//!
//! let config = ValidMappoConfig::paper();
//! let scenario = Scenario::paper(4, 10)?;
//! let training = mappo::train(&config, scenario, 7, &mut |_| {})?;
//! let model = training.best; // `training.last` is the last model
//! model.save("runs/mappo-4x10")?;
//! let policy = model.policy(&scenario, Sampling::Greedy)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod common;
pub mod dqn;
mod error;
pub mod mappo;

pub use common::backend::{Backend, kernels};
pub use common::curve::{CurvePoint, Timing, Training};
pub use common::folder::{CHECKSUM_FILE, OtherRules, PARTIAL_SUFFIX, Versions};
pub use error::LearnError;
pub use mappo::{MappoConfig, MappoModel, MappoPolicy, ValidMappoConfig, train};
