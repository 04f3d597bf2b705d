//! Empty: a build script makes cargo build the `[build-dependencies]`, whose
//! features are unified with the other host (proc-macro) builds.

fn main() {}
