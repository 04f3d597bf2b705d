//! The crate's error type.

use pursuit_env::EnvError;
use thiserror::Error;

/// Everything that can stop an exact solution or evaluation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ExactError {
    /// The joint state space is larger than [`ExactConfig::max_states`](crate::ExactConfig::max_states).
    #[error(
        "the scenario has {states} joint states, more than the limit of {limit} \
         (raise ExactConfig::max_states, or solve a smaller grid or fewer pieces)"
    )]
    TooManyStates {
        /// States the scenario needs (index space, before dropping unreachable ones).
        states: u64,
        /// The configured limit.
        limit: u64,
    },
    /// The arrays the computation needs exceed [`ExactConfig::max_bytes`](crate::ExactConfig::max_bytes).
    #[error(
        "the computation needs {needed} bytes of memory, more than the limit of {limit} \
         (raise ExactConfig::max_bytes, or solve a smaller scenario)"
    )]
    TooMuchMemory {
        /// Bytes needed.
        needed: u64,
        /// The configured limit.
        limit: u64,
    },
    /// More spiders or flies than the solver's fixed-size buffers hold.
    #[error("{spiders} spiders × {flies} flies: the exact solver supports at most {max} of each")]
    TooManyPieces {
        /// Spiders in the scenario.
        spiders: usize,
        /// Flies in the scenario.
        flies: usize,
        /// The most of either.
        max: usize,
    },
    /// A configuration value out of range; the message names it.
    #[error("invalid exact-solver configuration: {0}")]
    Config(String),
    /// Value iteration reached the sweep limit before the tolerance.
    #[error(
        "value iteration stopped after {sweeps} sweeps with a residual of {residual:e}, \
         above the tolerance {tolerance:e} (raise ExactConfig::max_sweeps)"
    )]
    NotConverged {
        /// Sweeps done in the layer that did not converge.
        sweeps: u32,
        /// Its largest change in the last sweep.
        residual: f64,
        /// The configured tolerance.
        tolerance: f64,
    },
    /// A solution used for a scenario other than the one it solved.
    #[error("the solution was computed for {solved}, not for {given}")]
    ScenarioMismatch {
        /// The solved scenario.
        solved: String,
        /// The scenario it was used for.
        given: String,
    },
    /// A policy whose action depends on its random generator.
    #[error(
        "the policy is not deterministic: it chose different actions for the same state \
         with different generators ({state}); only deterministic policies have an action table"
    )]
    NotDeterministic {
        /// The state, in words.
        state: String,
    },
    /// The environment rejected a state or an action (a state that does not
    /// fit the scenario, or a policy's `Stay` under rules without it).
    #[error("rejected by the environment: {0}")]
    Env(#[from] EnvError),
}
