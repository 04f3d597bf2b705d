//! `cargo xtask test`: every test suite of the project, in one command. The
//! README names it and `.ci/run` calls it, so what a developer runs is what
//! CI runs. Each suite is a function here; a suite that needs something from
//! outside the Rust toolchain (a Python environment, a browser, a cluster)
//! sets it up itself or says what is missing.

use std::process::Command;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};

/// Arguments of `cargo xtask test`.
#[derive(Args)]
pub struct TestArgs {
    /// Run only these suites (comma-separated); all of them by default.
    #[arg(long, value_delimiter = ',')]
    suite: Vec<Suite>,
}

/// A test suite.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Suite {
    /// `cargo test --workspace`: every crate's unit, integration and doc tests.
    Rust,
    /// The Python binding's pytest tests (PettingZoo's checks among them), in
    /// a virtual environment under `target/` that the suite makes and fills.
    Python,
    /// A generated replay page in headless Chromium (installed with apt when
    /// missing), driven by playwright-core: see `xtask/src/browser.rs`.
    Browser,
    /// The smoke grid on a real one-node Slurm (slurm-wlm and munge,
    /// installed with apt when missing), merged and checked against an
    /// unsharded run: see `xtask/src/slurm_suite.rs`.
    Slurm,
}

impl Suite {
    fn run(self) -> anyhow::Result<()> {
        match self {
            Suite::Rust => command("cargo", &["test", "--workspace"]),
            Suite::Python => crate::python::suite(),
            Suite::Browser => crate::browser::suite(),
            Suite::Slurm => crate::slurm_suite::suite(),
        }
    }
}

/// Runs the selected suites in order, stopping at the first that fails, and
/// prints how long each took.
pub fn run(args: &TestArgs) -> anyhow::Result<()> {
    let suites = if args.suite.is_empty() {
        Suite::value_variants().to_vec()
    } else {
        args.suite.clone()
    };
    let mut times = Vec::new();
    for suite in suites {
        let name = suite.to_possible_value().expect("no skipped suites");
        eprintln!("== cargo xtask test: suite {} ==", name.get_name());
        let start = Instant::now();
        suite
            .run()
            .with_context(|| format!("test suite {}", name.get_name()))?;
        times.push((name.get_name().to_owned(), start.elapsed().as_secs_f64()));
    }
    for (name, seconds) in &times {
        eprintln!("suite {name}: passed in {seconds:.0} s");
    }
    Ok(())
}

/// Runs `program args` from the workspace root, failing if it fails.
pub(crate) fn command(program: &str, args: &[&str]) -> anyhow::Result<()> {
    let status = Command::new(program)
        .args(args)
        .current_dir(workspace_root())
        .status()
        .with_context(|| format!("could not start `{program}`"))?;
    if !status.success() {
        bail!("`{program} {}` failed ({status})", args.join(" "));
    }
    Ok(())
}

/// Runs `command`, failing with the command line if it fails.
pub(crate) fn run_command(command: &mut Command) -> anyhow::Result<()> {
    let shown = format!("{command:?}");
    let status = command
        .status()
        .with_context(|| format!("could not start {shown}"))?;
    if !status.success() {
        bail!("{shown} failed ({status})");
    }
    Ok(())
}

/// The workspace root (the parent of this crate's folder).
pub(crate) fn workspace_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the workspace root")
        .to_owned()
}
