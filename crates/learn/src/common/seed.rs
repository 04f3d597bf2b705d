//! Seed derivation: every random source of a training run is a [`SimRng`]
//! whose seed is mixed from the run's seed and the source's role, so that two
//! sources never share a stream and a run is reproducible from one number.

use pursuit_env::SimRng;
use rand::SeedableRng;

/// What a derived generator is for; part of the seed mix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// An environment's resets and fly moves (one seed per episode).
    Episode = 1,
    /// Action sampling during rollouts.
    Actions = 2,
    /// Network initialisation.
    Init = 3,
    /// Minibatch shuffling.
    Shuffle = 4,
    /// Replay-buffer sampling (DQN).
    Replay = 5,
}

/// SplitMix64's finaliser: a bijective mix of 64 bits (the workspace's one
/// seed mix, from `pursuit-env`).
pub use pursuit_env::splitmix64 as mix;

/// The seed of `stream`'s generator number `index` in the run seeded `seed`.
pub fn derive(seed: u64, stream: Stream, index: u64) -> u64 {
    mix(mix(mix(seed) ^ stream as u64) ^ index)
}

/// A generator for `stream`'s number `index` in the run seeded `seed`.
pub fn rng(seed: u64, stream: Stream, index: u64) -> SimRng {
    SimRng::seed_from_u64(derive(seed, stream, index))
}

/// The seed of episode `episode` of parallel environment `env`: both indices
/// go through the mix, so environments never replay each other's episodes.
/// It lives beside the vectorised environment in `pursuit-vecenv`; it is
/// [`derive()`] on [`Stream::Episode`] (a test checks it).
pub use pursuit_vecenv::episode_seed;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episode_seeds_are_the_episode_stream() {
        for (seed, env, episode) in [(0, 0, 0), (7, 3, 11), (u64::MAX, 1023, 5)] {
            assert_eq!(
                episode_seed(seed, env, episode),
                derive(seed, Stream::Episode, mix(env as u64) ^ episode)
            );
        }
    }

    #[test]
    fn streams_and_indices_differ() {
        let seeds = [
            derive(1, Stream::Episode, 0),
            derive(1, Stream::Actions, 0),
            derive(1, Stream::Episode, 1),
            derive(2, Stream::Episode, 0),
            episode_seed(1, 0, 1),
            episode_seed(1, 1, 0),
        ];
        for (i, a) in seeds.iter().enumerate() {
            assert!(!seeds[..i].contains(a), "{seeds:?}");
        }
    }
}
