//! The crate's error type.

use std::path::PathBuf;

use pursuit_env::EnvError;
use thiserror::Error;

use crate::common::params::ParamsError;

/// Everything that can go wrong when training, saving, loading or serving a
/// learned policy.
#[derive(Debug, Error)]
pub enum LearnError {
    /// A learner's configuration was rejected; the message names the key.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The environment rejected a scenario, an observation setting or a step.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// A model file that does not exist.
    #[error("model file {} does not exist", path.display())]
    MissingModel {
        /// The path looked for.
        path: PathBuf,
    },
    /// Reading or writing a model folder failed.
    #[error("cannot access {}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A model description (`model.toml`) that does not parse or is inconsistent.
    #[error("invalid model description {}: {message}", path.display())]
    ModelToml {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Burn could not write or read the weights.
    #[error("model weights {}: {message}", path.display())]
    Weights {
        /// The file.
        path: PathBuf,
        /// Burn's message.
        message: String,
    },
    /// A model asked to serve a scenario it was not trained for.
    #[error("the model was trained for {trained}; it cannot serve {requested}: {why}")]
    Incompatible {
        /// The training scenario, in words.
        trained: String,
        /// The scenario asked for, in words.
        requested: String,
        /// The mismatch.
        why: String,
    },
}
