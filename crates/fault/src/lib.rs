//! Named fault points for crash tests.
//!
//! Code that writes files others read calls [`point`] at the moments where
//! a crash would hurt most (between two files that belong together, before
//! a folder is published). Normally that does nothing but compare a string.
//! A process started with `PURSUIT_FAULT=<name>` (or `<name>@<k>`: the
//! `k`-th time the point is reached, counting from 1) kills itself there
//! with `SIGKILL`, exactly as `kill -9` would: no destructor runs and no
//! buffer is flushed. The fault tests (`xtask/tests/faults.rs`) use it to
//! stop a training or an experiment at chosen points, run it again, and
//! compare with an uninterrupted run.
//!
//! A key design decision: the points are always compiled in, with no
//! feature flag, so the binary under test is the binary users run. The
//! `fail` crate's actions (panic, return, sleep) cannot stand in for a
//! `SIGKILL`, which is the crash these tests are about.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// The environment variable naming the point to crash at.
pub const VAR: &str = "PURSUIT_FAULT";

struct Plan {
    name: String,
    nth: u64,
    seen: AtomicU64,
}

fn plan() -> Option<&'static Plan> {
    static PLAN: OnceLock<Option<Plan>> = OnceLock::new();
    PLAN.get_or_init(|| {
        let text = std::env::var(VAR).ok()?;
        let (name, nth) = match text.split_once('@') {
            Some((name, nth)) => (name.to_owned(), nth.parse().ok()?),
            None => (text, 1),
        };
        Some(Plan {
            name,
            nth,
            seen: AtomicU64::new(0),
        })
    })
    .as_ref()
}

/// A fault point called `name`: kills the process with `SIGKILL` if
/// `PURSUIT_FAULT` names it (and this is the chosen occurrence).
pub fn point(name: &str) {
    let Some(plan) = plan() else { return };
    if plan.name != name || plan.seen.fetch_add(1, Ordering::SeqCst) + 1 != plan.nth {
        return;
    }
    // `kill -9` on ourselves: the workspace forbids unsafe code, so no libc.
    let pid = std::process::id().to_string();
    let _ = std::process::Command::new("kill")
        .args(["-9", &pid])
        .status();
    // The signal is delivered before `kill` returns; never go on regardless.
    loop {
        std::thread::park();
    }
}
