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
    /// Fly slots; unset means the training scenario's fly count (or the
    /// largest of a fly mix). A model serves scenarios with up to this many
    /// flies.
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
    /// The fly slots of a model trained on `flies` flies, or on the counts of
    /// `fly_mix` (see `MappoConfig::fly_mix`): `max_flies` if set, else the
    /// largest count.
    pub fn slots_for(&self, flies: usize, fly_mix: &[usize]) -> usize {
        let most = fly_mix.iter().copied().max().unwrap_or(0);
        self.max_flies.unwrap_or(flies.max(most))
    }

    /// Whether every count of `fly_mix` is at least 1 and fits the fly slots.
    pub fn accepts_mix(&self, fly_mix: &[usize]) -> bool {
        fly_mix
            .iter()
            .all(|&m| m >= 1 && self.max_flies.is_none_or(|slots| m <= slots))
    }

    /// The environment's form of the switches.
    pub fn to_obs_config(self) -> ObsConfig {
        ObsConfig {
            max_flies: self.max_flies,
            parity: self.parity,
            blocked: self.blocked,
        }
    }
}
