//! What the solver may use and how far it may go.

use serde::{Deserialize, Serialize};

use crate::error::ExactError;

/// Which reductions of the joint state the computation may use.
///
/// Both are exact for the dynamics of every preset: flies never interact, so
/// only the multiset of free fly cells matters, and every rule treats all
/// directions alike, so a state and its mirror image or rotation are worth the
/// same. Spider identities are never merged, because under collision rules the
/// identity order decides who is blocked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Symmetry {
    /// Store the free flies as a sorted multiset instead of by identity.
    pub flies: bool,
    /// Store one state per orbit of the grid's symmetry group (8 transformations
    /// on a square grid, 4 on a rectangle).
    pub grid: bool,
}

impl Symmetry {
    /// Both reductions.
    pub const ALL: Symmetry = Symmetry {
        flies: true,
        grid: true,
    };
    /// Neither: every joint state is stored.
    pub const NONE: Symmetry = Symmetry {
        flies: false,
        grid: false,
    };
    /// Interchangeable flies only.
    pub const FLIES: Symmetry = Symmetry {
        flies: true,
        grid: false,
    };
}

impl Default for Symmetry {
    fn default() -> Self {
        Symmetry::ALL
    }
}

/// Tolerance, sweep budget, size limits and reductions of a computation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExactConfig {
    /// Value iteration stops when no value changed by more than this in a
    /// sweep (the *residual*). Values then satisfy
    /// `v ≤ v* ≤ v / (1 − residual)` (see [`Solution::mean_upper_bound`](crate::Solution::mean_upper_bound)).
    pub tolerance: f64,
    /// The most sweeps per layer (a layer is the set of states with the same
    /// free flies). The 10 × 10 presets need at most a few hundred; values that
    /// keep growing by 1 per sweep mean a state from which no capture is possible.
    pub max_sweeps: u32,
    /// Refuse scenarios whose joint state space is larger than this.
    pub max_states: u64,
    /// Refuse computations whose arrays need more bytes than this. Optional
    /// look-up tables that would not fit are skipped (slower, same result).
    pub max_bytes: u64,
    /// The reductions to use. For [`solve`](fn@crate::solve) any of them is exact.
    /// [`evaluate_policy`](crate::evaluate_policy) uses only those the policy
    /// respects, which it checks state by state.
    pub symmetry: Symmetry,
}

impl Default for ExactConfig {
    fn default() -> Self {
        ExactConfig {
            tolerance: 1e-9,
            max_sweeps: 10_000,
            max_states: 200_000_000,
            max_bytes: 4 << 30,
            symmetry: Symmetry::ALL,
        }
    }
}

impl ExactConfig {
    /// Checks the values on their own.
    pub fn validate(&self) -> Result<(), ExactError> {
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(ExactError::Config(format!(
                "tolerance must lie in (0, 1), got {}",
                self.tolerance
            )));
        }
        if self.max_sweeps == 0 {
            return Err(ExactError::Config("max_sweeps must be at least 1".into()));
        }
        Ok(())
    }
}

/// How long an evaluated episode may last.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Horizon {
    /// Until every fly is captured, however long that takes (the expected
    /// time to capture; infinite where the policy may never finish).
    Infinite,
    /// Truncated after this many steps, as an episode is at `max_steps`: the
    /// expected length of the truncated episode, which is what Monte-Carlo
    /// evaluation measures.
    Steps(u32),
}
