//! Why a DQN configuration is rejected.

use thiserror::Error;

/// A DQN configuration that cannot be trained; every variant names the
/// offending key as written in the TOML file.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DqnParamsError {
    /// The TOML text does not parse (syntax, unknown key, wrong type).
    #[error("invalid DQN configuration file: {0}")]
    Toml(String),
    /// A value outside its range.
    #[error("`{key}` = {value} is invalid: it must be {expected}")]
    Invalid {
        /// The key, dotted for nested tables (`obs.max_flies`).
        key: &'static str,
        /// The value given, as text.
        value: String,
        /// What the key accepts.
        expected: &'static str,
    },
}
