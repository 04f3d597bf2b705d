//! Exact answers for small Spiders-and-Flies scenarios: the optimal expected
//! number of steps to capture every fly, from every joint state and on
//! average over resets, and the exact expected episode length of any
//! stationary deterministic policy, so that every method can be measured
//! against the optimum.
//!
//! A key design decision of this crate is that it contains no rules. The
//! step's outcomes are enumerated with the environment's own pieces
//! ([`pursuit_env::spider_phase`], [`pursuit_env::FlyOutcomes`],
//! [`pursuit_env::landing_capture`]), the same functions
//! [`pursuit_env::step`] samples from, so any rule set a [`pursuit_env::Rules`]
//! can express is solved as simulated. What the crate adds is a dense
//! numbering of the joint state (spider cells by identity, free fly cells,
//! captured flies dropped) with the reductions the dynamics allow (flies are
//! interchangeable; the grid's mirror images and rotations are equivalent),
//! and value iteration split at the step's deterministic middle, which makes a
//! sweep cost `actions^N + moves^M` look-ups per state instead of their
//! product.
//!
//! What the reductions save on 10 × 10 (states stored, `paper`): 1 spider ×
//! 2 flies 1,020,000 → 515,000 with interchangeable flies → 64,650 with the
//! eight grid symmetries; 2 × 1 990,000 → 123,975; 2 × 2 100,980,000 →
//! 50,985,000 → 6,375,600; 1 × 3 103,030,000 → 17,685,000 → 2,212,575
//! (`pursuit-experiments`'s `examples/exact_figures.rs` prints them). Spider identities are never merged:
//! under collision rules the identity order decides who is blocked.
//!
//! The optimal value ([`solve`](fn@solve)) is an expected time to capture on an
//! infinite horizon: `max_steps` is ignored. The expected length of the
//! episode truncated at `max_steps` is never larger; [`Solution::evaluate`]
//! computes it for the optimal policy and [`evaluate_policy`] for any other
//! (for `paper` heuristics caught in the parity trap only the truncated length
//! is finite). For the optimal policy the two differ by `E[(T − max_steps)⁺]`,
//! which on the 10 × 10 presets is below the solver's tolerance: the
//! probability that an optimal episode is still running at `max_steps` is
//! under 1e-11 in every scenario measured.
//!
//! ```
//! use pursuit_env::{Preset, Rules, Scenario};
//! use pursuit_exact::{ExactConfig, Horizon, solve};
//!
//! let rules = Rules { width: 4, height: 4, ..Preset::Paper.rules() };
//! let scenario = Scenario::new(rules, 1, 1)?;
//! let solution = solve(&scenario, &ExactConfig::default())?;
//! assert!(solution.mean_over_resets > 1.0);
//! assert!(solution.mean_over_resets <= solution.mean_upper_bound);
//! let truncated = solution.evaluate(Horizon::Steps(rules.max_steps), &ExactConfig::default())?;
//! assert!(truncated.mean_over_resets <= solution.mean_upper_bound);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod chain;
mod config;
mod error;
mod evaluate;
mod flies;
mod group;
mod model;
mod policy;
mod resets;
mod solve;
mod space;
mod sweep;

pub use config::{ExactConfig, Horizon, Symmetry};
pub use error::ExactError;
pub use evaluate::{PolicyValue, evaluate_policy};
pub use policy::OptimalPolicy;
pub use solve::{Size, Solution, SolveProgress, size, solve, solve_with_progress};
