//! The environment's error type.

use thiserror::Error;

/// Everything that can go wrong when building or driving a world.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum EnvError {
    /// A grid side is zero.
    #[error("the grid {width}×{height} is empty: width and height must be at least 1")]
    EmptyGrid {
        /// Requested width.
        width: u16,
        /// Requested height.
        height: u16,
    },
    /// More pieces than cells to start them on.
    #[error(
        "{pieces} pieces (spiders + flies) cannot start on distinct cells: only {cells} start cells"
    )]
    TooManyPieces {
        /// Spiders plus flies.
        pieces: usize,
        /// Cells a reset may use.
        cells: usize,
    },
    /// A preset name that does not exist.
    #[error("unknown rule preset {0:?}: expected one of \"paper\", \"contact\", \"ma-gym\"")]
    UnknownPreset(String),
    /// A rules file that does not parse (unknown key, wrong type, bad syntax).
    #[error("invalid rules file: {0}")]
    Toml(String),
    /// Any other inconsistent setting; the message names it.
    #[error("{0}")]
    Invalid(String),
    /// A step was given the wrong number of actions.
    #[error("expected one action per spider ({expected}), got {got}")]
    ActionCount {
        /// Number of spiders.
        expected: usize,
        /// Number of actions given.
        got: usize,
    },
    /// `Stay` under rules without it.
    #[error("spider {spider} chose Stay, but these rules have no stay action")]
    StayNotAllowed {
        /// The offending spider.
        spider: usize,
    },
    /// A step after the episode ended.
    #[error("the episode has ended (t = {t}); reset before stepping again")]
    EpisodeOver {
        /// The final time.
        t: u32,
    },
    /// A state whose shape or contents do not fit the scenario.
    #[error("state does not fit the scenario: {0}")]
    BadState(String),
}
