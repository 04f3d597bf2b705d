//! The crate's error type.

use std::path::PathBuf;

use pursuit_env::EnvError;
use thiserror::Error;

use crate::common::folder::Versions;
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
    /// A model folder whose files are not the ones saved together
    /// (`checksums.toml` records other checksums, or is unreadable).
    #[error("model folder file {}: {why}", path.display())]
    Checksum {
        /// The file that does not match.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// Burn could not write or read the weights.
    #[error("model weights {}: {message}", path.display())]
    Weights {
        /// The file.
        path: PathBuf,
        /// Burn's message.
        message: String,
    },
    /// A model made by code of other semantic versions.
    #[error(
        "model {} was made under versions {found}, this code is {current}: its environment, reward or training meant something else; train it again",
        path.display()
    )]
    Version {
        /// The model description.
        path: PathBuf,
        /// Its versions.
        found: Versions,
        /// This code's.
        current: Versions,
    },
    /// A model asked to serve a scenario under rules it was not trained
    /// for, without the caller allowing it.
    #[error(
        "the model was trained for {trained} under other rules: {differences}; allow it explicitly to serve it anyway (`OtherRules::Allow`, `--allow-other-rules`)"
    )]
    OtherRules {
        /// The training scenario, in words.
        trained: String,
        /// Each rule that differs, trained and requested.
        differences: String,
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
