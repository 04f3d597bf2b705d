//! The `browser` test suite: a generated replay page (`pursuit-replay`)
//! driven in headless Debian Chromium through playwright-core, by the node
//! test in `crates/replay/tests/browser/`. The suite installs Chromium (and
//! Node.js) with apt when they are missing, writes the page and its record
//! into `target/browser-test/`, and leaves a screenshot there.

use std::path::Path;
use std::process::Command;

use anyhow::{Result, bail};
use pursuit_env::Scenario;
use pursuit_experiments::{Method, MethodParams, builtin};
use pursuit_replay::{EpisodeSpec, html, record, write_atomic};
use pursuit_reward::RewardConfig;

use crate::test::{run_command as run, workspace_root};

/// The methods the page shows side by side: a heuristic pair and the planner.
const METHODS: [&str; 3] = ["closest", "hungarian-greedy", "rollout"];

/// Runs the suite.
pub fn suite() -> Result<()> {
    let root = workspace_root();
    ensure("chromium", &["chromium"])?;
    ensure("node", &["nodejs", "npm"])?;
    ensure("npm", &["npm"])?;
    let out = root.join("target").join("browser-test");
    let (page, json) = (out.join("replay.html"), out.join("replay.json"));
    write_page(&page, &json)?;
    let tests = root
        .join("crates")
        .join("replay")
        .join("tests")
        .join("browser");
    run(Command::new("npm")
        .args(["ci", "--no-audit", "--no-fund"])
        .current_dir(&tests))?;
    let screenshot = out.join("replay-4x10.png");
    run(Command::new("node")
        .args(["--test", "replay.test.mjs"])
        .current_dir(&tests)
        .env("REPLAY_HTML", &page)
        .env("REPLAY_JSON", &json)
        .env("SCREENSHOT", &screenshot))?;
    eprintln!("browser suite: screenshot {}", screenshot.display());
    Ok(())
}

/// A 4 × 10 replay of three methods, as the page and as its record.
fn write_page(page: &Path, json: &Path) -> Result<()> {
    let scenario = Scenario::paper(4, 10)?;
    let methods = METHODS
        .iter()
        .map(|name| builtin(name, &MethodParams::default()))
        .collect::<Result<Vec<_>, _>>()?;
    let methods: Vec<&dyn Method> = methods.iter().map(|m| m.as_ref()).collect();
    let spec = EpisodeSpec {
        rules: "paper".into(),
        reward: RewardConfig::default(),
        seed: 0,
        episode: 0,
        episodes: 1,
    };
    let replay = record(&scenario, &methods, &spec)?;
    write_atomic(page, html(&replay)?.as_bytes())?;
    write_atomic(json, serde_json::to_string(&replay)?.as_bytes())?;
    Ok(())
}

/// Installs the Debian `packages` with apt when `program` is not on the PATH.
fn ensure(program: &str, packages: &[&str]) -> Result<()> {
    if on_path(program) {
        return Ok(());
    }
    eprintln!(
        "browser suite: {program} is missing; installing {}",
        packages.join(" ")
    );
    run(Command::new("apt-get").args(["update", "-qq"]))?;
    run(Command::new("apt-get")
        .args(["install", "-y", "-qq"])
        .args(packages)
        .env("DEBIAN_FRONTEND", "noninteractive"))?;
    if !on_path(program) {
        bail!(
            "{program} is still missing after installing {}",
            packages.join(" ")
        );
    }
    Ok(())
}

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|path| std::env::split_paths(&path).any(|dir| dir.join(program).is_file()))
}
