//! Watchable episodes of the Spiders-and-Flies benchmark: a versioned JSON
//! record of an episode ([`Replay`], schema in `docs/replay-schema.md`), a
//! self-contained HTML player for it ([`html`](fn@html)), an animated SVG of it
//! ([`animated_svg`]) and the replays of a run folder ([`write_run_replays`]).
//!
//! A key design decision of this crate is that it has no episode loop of its
//! own: a record is made by observing `pursuit_experiments`'
//! `run_episode_observed`, the loop evaluation runs, so a recorded episode
//! is exactly the episode that `cargo xtask eval` counts for the same seed
//! and episode index. The second is that the player is a template file
//! (`assets/player.html`, inline JavaScript and CSS) into which the record is
//! injected as JSON: the page needs no network and can be tested on its own
//! in a browser. The crate prints nothing and parses no command line.

mod html;
mod record;
mod run;
mod svg;

use std::path::{Path, PathBuf};

use pursuit_experiments::MethodError;
use thiserror::Error;

pub use html::{PLAYER_TEMPLATE, html};
pub use record::{
    EpisodeSpec, Event, Frame, Replay, Reward, SCHEMA_VERSION, StepRecord, Track, Xy, record,
    record_track,
};
pub use run::{
    REPLAY_DIR, ReplayLink, RunReplays, link_replays, replays_markdown, write_run_replays,
};
pub use svg::{SvgConfig, animated_svg};

/// Why a replay could not be recorded or written.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// A method could not serve the scenario.
    #[error(transparent)]
    Method(#[from] MethodError),
    /// The episode index is not in the evaluation.
    #[error("episode {episode} is past the run: an evaluation of {episodes} episodes has episodes 0 to {}", episodes.saturating_sub(1))]
    EpisodePastRun {
        /// The index asked for.
        episode: u64,
        /// Episodes in the evaluation.
        episodes: u64,
    },
    /// No method to record.
    #[error("a replay needs at least one method")]
    NoMethod,
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The record could not be encoded.
    #[error("encoding the record: {0}")]
    Json(#[from] serde_json::Error),
}

/// Writes `contents` to `path` atomically: to a temporary name beside it,
/// then renamed, so a reader never sees half a file. Creates missing folders.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), ReplayError> {
    let io = |source| ReplayError::Io {
        path: path.to_owned(),
        source,
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(io)?;
    }
    let mut temporary = path.as_os_str().to_owned();
    // The suffix every partial file of a run folder has, so that the next
    // run into the folder removes what a killed one left
    // (`pursuit_experiments::remove_partial`).
    temporary.push(".tmp");
    let temporary = PathBuf::from(temporary);
    std::fs::write(&temporary, contents).map_err(io)?;
    std::fs::rename(&temporary, path).map_err(io)
}
