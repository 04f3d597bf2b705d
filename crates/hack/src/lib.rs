//! Nothing to use: this crate exists for its `Cargo.toml`, which enables on
//! the dependencies shared by `xtask` and `pursuit-python` every feature that
//! either enables, so that both build them identically and one release build
//! serves both (see the manifest).
