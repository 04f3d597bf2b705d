//! Why a DQN configuration is rejected: the learners' shared
//! [`ParamsError`](crate::common::params::ParamsError), whose messages name
//! the offending key as written in the TOML file.

/// A DQN configuration that cannot be trained.
pub type DqnParamsError = crate::common::params::ParamsError;
