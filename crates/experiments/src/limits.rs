//! Limits that protect memory and time, checked before any work starts.
//!
//! Every evaluation keeps one [`EpisodeResult`](crate::EpisodeResult) per
//! episode and every worker thread is a real thread, so a typo such as
//! `--episodes 4000000000` or `--threads 100000` would otherwise abort on
//! an allocation or spend minutes creating threads before the first
//! episode. The checks here name the key (or flag) and the limit.

use crate::config::ConfigError;

/// The fewest evaluation episodes per cell: with one episode no confidence
/// interval exists (the sample variance is undefined), so a report would
/// print `± 0` and call every difference significant.
pub const MIN_EPISODES: u64 = 2;

/// The most evaluation episodes per cell and method (40 MB of episode
/// records per cell; the paper uses 100, the default grid 1,000).
pub const MAX_EPISODES: u64 = 1_000_000;

/// The most worker threads: more than any machine this runs on has cores;
/// results do not depend on the count.
pub const MAX_THREADS: usize = 1024;

/// Checks an episode count against [`MIN_EPISODES`] and [`MAX_EPISODES`];
/// `key` names it in the error.
pub fn check_episodes(key: &'static str, episodes: u64) -> Result<(), ConfigError> {
    if !(MIN_EPISODES..=MAX_EPISODES).contains(&episodes) {
        return Err(ConfigError::Invalid {
            key,
            why: format!(
                "{episodes} episodes: must be between {MIN_EPISODES} (a confidence interval \
                 needs two) and {MAX_EPISODES}"
            ),
        });
    }
    Ok(())
}

/// Checks a thread count against [`MAX_THREADS`] (0 means every core).
pub fn check_threads(key: &'static str, threads: usize) -> Result<(), ConfigError> {
    if threads > MAX_THREADS {
        return Err(ConfigError::Invalid {
            key,
            why: format!("{threads} threads: at most {MAX_THREADS} (0: one per core)"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_inclusive_and_name_the_key() {
        assert!(check_episodes("episodes", 2).is_ok());
        assert!(check_episodes("episodes", MAX_EPISODES).is_ok());
        for bad in [0, 1, MAX_EPISODES + 1, 4_000_000_000, u64::MAX] {
            let message = check_episodes("episodes", bad).unwrap_err().to_string();
            assert!(message.contains("`episodes`"), "{message}");
        }
        assert!(check_threads("threads", MAX_THREADS).is_ok());
        assert!(
            check_threads("threads", 100_000)
                .unwrap_err()
                .to_string()
                .contains("`threads`")
        );
    }
}
