//! Nothing to use: this crate exists for its `Cargo.toml`, which enables on
//! the dependencies shared by `xtask`, `pursuit-python` and the workspace's
//! dev-dependencies every feature that any of them enables, so that all
//! build them identically and one build per profile serves all (see the
//! manifest).
