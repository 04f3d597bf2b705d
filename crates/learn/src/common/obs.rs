//! The observation switches the learners share.

use pursuit_env::ObsConfig;
use serde::{Deserialize, Serialize};

/// The observation switches of SPEC section 5 (`pursuit_env::ObsConfig`)
/// with the learners' defaults: the parity and blocked bits on, because the
/// parity trap (docs/DECISIONS.md) is what a network fed coordinates finds
/// hardest. A table of its own so that `[obs] parity = false` keeps the
/// other switches at these defaults, not at `ObsConfig`'s.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObsSwitches {
    /// Fly slots; unset means the training scenario's fly count. A model
    /// serves scenarios with up to this many flies.
    pub max_flies: Option<usize>,
    /// Per fly slot, the parity of the spider–fly distance.
    pub parity: bool,
    /// Per action, whether the move is blocked right now.
    pub blocked: bool,
}

impl Default for ObsSwitches {
    fn default() -> Self {
        ObsSwitches {
            max_flies: None,
            parity: true,
            blocked: true,
        }
    }
}

impl ObsSwitches {
    /// The environment's form of the switches.
    pub fn to_obs_config(self) -> ObsConfig {
        ObsConfig {
            max_flies: self.max_flies,
            parity: self.parity,
            blocked: self.blocked,
        }
    }
}
