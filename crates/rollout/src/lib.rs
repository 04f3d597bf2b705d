//! The Rollout planner of SPEC section 6: Bertsekas's agent-by-agent
//! (multiagent) rollout over a heuristic base policy.
//!
//! Spiders decide in identity order. Spider `i` scores each of its actions
//! with the earlier spiders' choices fixed and the later spiders on the base
//! policy, by simulating the base policy for every spider for `depth` steps
//! after that first joint step over `K` sampled fly futures; a score is the
//! number of steps until every fly is captured, plus a terminal estimate for
//! the flies still free at the horizon, summed over the samples (the mean
//! times `K`). That costs about `|A|·N` candidates per decision, not `|A|^N`
//! (which [`Search::Joint`] scores, for comparison, up to
//! [`JOINT_MAX_SPIDERS`] spiders).
//!
//! A key design decision of this crate is that candidates are compared on
//! *common random numbers*: `K` sample generators are seeded once per
//! decision from `K` draws of the policy's generator (sample `k` is
//! `SimRng::seed_from_u64(next_u64())` with its first `u32` drawn, which
//! primes its buffer), and sample `k` replays the same generator from that
//! point for every candidate of every spider, so the difference
//! between two candidates' scores is the effect of the action, not sampling
//! noise. Two consequences are exploited, neither of which changes a
//! decision: the score of "spider `i` on its base action" is exactly the
//! score spider `i − 1` chose, so it is reused, not recomputed; and since
//! scores are whole numbers of steps with a known lower bound per sample, a
//! candidate is abandoned as soon as it can no longer beat the best so far.
//! Actions whose first step leaves the spiders on the same cells (off-grid
//! moves, `Stay`, a move blocked by another spider) are scored once.
//!
//! **Ties** keep the base policy's action (which preserves rollout's
//! cost-improvement property over its base policy), then the lowest action
//! index (for the joint search: the lowest joint index, spider 0 most
//! significant).
//!
//! Simulations run the environment's own [`pursuit_env::step`] on reused
//! buffers and allocate nothing; the `closest` base policy is computed for
//! all spiders at once by an exact re-statement of
//! `pursuit_heuristics::closest_action` (a test checks that they agree).
//!
//! **The terminal estimate** (default [`Terminal::SumMin`] with
//! [`Parity::Wall`]) is the sum over free flies of the nearest spider's
//! *effective distance*: the Manhattan distance, plus, when it is even under
//! rules where parity is invariant (the `paper` rules; see
//! [`parity_is_invariant`]), the steps that spider needs to bump the nearest
//! wall (its distance to the edge plus one), since from even distance a
//! spider cannot capture until it is blocked once (the parity trap of
//! `docs/DECISIONS.md`). It is capped by the steps left before `max_steps`.
//! The crate README gives the measurements behind the choice and behind the
//! default `K` ([`DEFAULT_SAMPLES`]).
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
    BasePolicy, DEFAULT_SAMPLES, Horizon, JOINT_MAX_SPIDERS, MAX_DEPTH, MAX_SAMPLES, Parity,
    RolloutConfig, Search, Terminal, ValidRolloutConfig,
};
pub use error::RolloutError;
pub use planner::Rollout;
pub use terminal::parity_is_invariant;

#[cfg(test)]
mod tests;
