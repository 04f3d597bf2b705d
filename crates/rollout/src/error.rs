//! The planner's error type.

use thiserror::Error;

/// Why a rollout configuration cannot be used. Every message names the
/// configuration key at fault.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum RolloutError {
    /// `depth = 0`.
    #[error(
        "depth must be at least 1 (the base policy is simulated for `depth` steps after the \
         first joint step), got 0"
    )]
    ZeroDepth,
    /// `samples = 0`.
    #[error("samples must be at least 1 (the number of sampled fly futures K), got 0")]
    ZeroSamples,
    /// `samples` or `depth` above its limit ([`MAX_SAMPLES`](crate::MAX_SAMPLES),
    /// [`MAX_DEPTH`](crate::MAX_DEPTH)).
    #[error("{key} = {value} is too large: at most {limit}")]
    TooMany {
        /// The key.
        key: &'static str,
        /// The value given.
        value: u32,
        /// Its limit.
        limit: u32,
    },
    /// `search = "joint"` with more spiders than it can afford.
    #[error(
        "search = \"joint\" scores all {actions}^{spiders} joint actions and is limited to at \
         most {limit} spiders; this scenario has {spiders}: use search = \"agent-by-agent\""
    )]
    JointTooLarge {
        /// Spiders in the scenario.
        spiders: usize,
        /// Actions per spider.
        actions: usize,
        /// The largest spider count joint rollout accepts.
        limit: usize,
    },
    /// A configuration file that does not parse (unknown key, wrong type, bad syntax).
    #[error("invalid rollout configuration: {0}")]
    Toml(String),
}
