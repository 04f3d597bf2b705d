//! Evaluation and experiments for the Spiders-and-Flies benchmark: methods
//! by name, Monte-Carlo evaluation on paired initial states, and the metrics
//! of SPEC section 7 with their confidence intervals.
//!
//! A key design decision of this crate is pairing: every method evaluated
//! with the same seed meets the same initial states ([`episode_seed`]), and
//! each episode runs on its own generators, so comparisons can be made
//! episode by episode and results never depend on the thread count. The crate
//! prints nothing and parses no command line; `xtask` does both.

mod eval;
mod method;
mod stats;

pub use eval::{
    CellResult, EpisodeResult, Summary, episode_rngs, episode_seed, evaluate, run_episode,
};
pub use method::{BUILTIN, Method, MethodError, builtin};
pub use stats::{Estimate, Z95};
