//! Which Burn backend runs the networks.

use burn::tensor::Device;
use serde::{Deserialize, Serialize};

/// A CPU backend of Burn, chosen in configuration (`backend = "ndarray"`).
///
/// Both run on the calling thread only: the workspace enables neither Burn's
/// `rayon` feature nor ndarray's `multi-threads`, because experiments run
/// one training per core and a thread pool per training would oversubscribe.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// `burn-ndarray` (deprecated upstream in Burn 0.22, still the fastest
    /// for this crate's small networks; see the `backends` example).
    #[default]
    Ndarray,
    /// `burn-flex`, Burn's pure-Rust CPU backend.
    Flex,
}

impl Backend {
    /// Every backend.
    pub const ALL: [Backend; 2] = [Backend::Ndarray, Backend::Flex];

    /// The backend's name in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Ndarray => "ndarray",
            Backend::Flex => "flex",
        }
    }

    /// The plain (inference) device; `.autodiff()` on it gives the training device.
    pub fn device(self) -> Device {
        match self {
            // Burn 0.22 deprecates the ndarray device in favour of flex; it
            // stays selectable (and the default) while it measures faster.
            #[allow(deprecated)]
            Backend::Ndarray => Device::ndarray(),
            Backend::Flex => Device::flex(),
        }
    }
}
