//! The Rollout planner of SPEC section 6: Bertsekas's agent-by-agent
//! (multiagent) rollout over a heuristic base policy.
//!
//! Spiders decide in identity order. Spider `i` scores each of its actions
//! with the earlier spiders' choices fixed and the later spiders on the base
//! policy, by simulating the base policy for every spider for `depth` steps
//! after that first joint step over `K` sampled fly futures; a score is the
//! mean number of steps until every fly is captured plus a terminal estimate
//! for the flies still free at the horizon. That costs about `|A|·N`
//! candidates per decision, not `|A|^N` (which [`Search::Joint`] scores, for
//! comparison, up to [`JOINT_MAX_SPIDERS`] spiders).
//!
//! A key design decision of this crate is that candidates are compared on
//! *common random numbers*: the `K` sample generators are seeded once per
//! decision from the policy's generator, and sample `k` replays the same
//! generator for every candidate of every spider, so the difference between
//! two candidates' scores is the effect of the action, not sampling noise.
//! With identical simulations the score of "spider `i` on its base action" is
//! exactly the score spider `i − 1` chose, so it is reused, not recomputed.
//! Ties keep the base policy's action (which preserves rollout's
//! cost-improvement property over its base policy), then the lowest action
//! index. Simulations run the environment's own [`pursuit_env::step`] on
//! reused buffers and allocate nothing.
//!
//! The default terminal estimate is the sum over free flies of the nearest
//! spider's *effective distance*: the Manhattan distance, plus, when it is
//! even under rules where parity is invariant (the `paper` rules), the steps
//! that spider needs to bump the nearest wall. A spider at even distance
//! cannot capture until it is blocked once (the parity trap of
//! `docs/DECISIONS.md`), and this is what lets the planner see that bumping
//! a wall now is worth a step. The crate README gives the measurements
//! behind the choice.
//!
//! ```
//! use pursuit_env::{Action, Policy, Scenario, SimRng, State};
//! use pursuit_rollout::{Rollout, RolloutConfig};
//! use rand::SeedableRng;
//!
//! let scenario = Scenario::paper(2, 3)?;
//! let config = RolloutConfig { samples: 4, ..RolloutConfig::default() }.validate()?;
//! let mut planner = Rollout::new(config, &scenario)?;
//! let mut rng = SimRng::seed_from_u64(1);
//! let state = State::random(&scenario, &mut rng);
//! let mut actions = [Action::Up; 2];
//! planner.act(&scenario, &state, &mut rng, &mut actions);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod base;
mod config;
mod error;
mod planner;
mod simulate;
mod terminal;

pub use config::{
    BasePolicy, DEFAULT_SAMPLES, Horizon, JOINT_MAX_SPIDERS, Parity, RolloutConfig, Search,
    Terminal, ValidRolloutConfig,
};
pub use error::RolloutError;
pub use planner::Rollout;
pub use terminal::parity_is_invariant;

#[cfg(test)]
mod tests;
