//! Why a MAPPO configuration is rejected: the learners' shared
//! [`ParamsError`](crate::common::params::ParamsError), whose messages name
//! the offending key as written in the TOML file.

/// A MAPPO configuration that cannot be trained.
pub type MappoParamsError = crate::common::params::ParamsError;
