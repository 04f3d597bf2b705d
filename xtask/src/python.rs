//! The `python` suite of `cargo xtask test`: builds the binding with maturin,
//! installs it into a virtual environment under `target/` and runs its
//! pytest tests (PettingZoo's API, seed, max-cycles and render checks among
//! them).
//!
//! The suite needs nothing but `python3`: the virtual environment is made
//! on first use (with Debian's `python3-venv` installed through `apt-get`
//! when the interpreter lacks it), filled from PyPI once, and refilled only
//! when the requirement list below changes. The wheel is rebuilt every run
//! (cargo makes that a no-op when nothing changed) and reinstalled without
//! its dependencies.
//!
//! The wheel is built in the profile this program was built in ([`PROFILE`]):
//! `cargo xtask test` builds it in release, reusing xtask's release build;
//! `.ci/run` runs the suites from a dev build of xtask, so the module reuses
//! the dependencies `cargo test --workspace` compiled (the shared features
//! are unified by `pursuit-hack`).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

use crate::test::workspace_root;

/// What the tests need from PyPI; a change here refills the environment.
const REQUIREMENTS: &[&str] = &[
    "pettingzoo>=1.25",
    "gymnasium>=0.29",
    "numpy>=1.23",
    "pytest>=7",
    "maturin>=1.9,<2",
];

/// The cargo profile of the wheel: this program's own (`dev` when it was
/// built with debug assertions, as the dev profile is, else `release`).
const PROFILE: &str = if cfg!(debug_assertions) {
    "dev"
} else {
    "release"
};

/// Runs the suite.
pub fn suite() -> Result<()> {
    let root = workspace_root();
    let venv = root.join("target").join("python-venv");
    let python = venv.join("bin").join("python");
    if !python.exists() {
        create_venv(&venv)?;
    }
    let stamp = venv.join("pursuit-requirements.txt");
    let wanted = REQUIREMENTS.join("\n");
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        let mut args = vec!["-m", "pip", "install", "--quiet", "--upgrade"];
        args.extend(REQUIREMENTS);
        run(&python, &args, &root)?;
        std::fs::write(&stamp, &wanted).context("writing the requirements stamp")?;
    }
    let wheels = root.join("target").join("python-wheels");
    if wheels.exists() {
        std::fs::remove_dir_all(&wheels).context("clearing target/python-wheels")?;
    }
    let maturin = venv.join("bin").join("maturin");
    run(
        &maturin,
        &[
            "build",
            "--profile",
            PROFILE,
            "--quiet",
            "--manifest-path",
            "crates/python/Cargo.toml",
            "--interpreter",
            path_str(&python)?,
            "--out",
            path_str(&wheels)?,
        ],
        &root,
    )?;
    let wheel = only_wheel(&wheels)?;
    run(
        &python,
        &[
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--force-reinstall",
            path_str(&wheel)?,
        ],
        &root,
    )?;
    let xtask = std::env::current_exe().context("locating this xtask binary")?;
    let models = train_models(&xtask, &root)?;
    // pytest exits with 5 when it collected no test: that fails here too.
    run_with(
        &python,
        &[
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "crates/python/tests",
        ],
        &root,
        &[("PURSUIT_TEST_MODELS", &models), ("PURSUIT_XTASK", &xtask)],
    )
}

/// Trains the models that `tests/test_models.py` loads, with `xtask` (this
/// binary) and its `train` command, into `target/python-models/`: a fixed-slot MAPPO
/// model of 2 spiders × 2 flies and a set model (`--architecture set`, any
/// spider and fly count). A few thousand steps each, seconds: enough to load
/// and act, not to play well. Retrained every run, so they always come from
/// this build.
fn train_models(xtask: &Path, root: &Path) -> Result<PathBuf> {
    let dir = root.join("target").join("python-models");
    if dir.exists() {
        std::fs::remove_dir_all(&dir).context("clearing target/python-models")?;
    }
    let jobs: [(&str, &[&str]); 2] = [
        (
            "slots",
            &["--spiders", "2", "--flies", "2", "--steps", "2048"],
        ),
        ("set", &["--architecture", "set", "--steps", "4000"]),
    ];
    for (name, shape) in jobs {
        let out = dir.join(name);
        let mut args = vec![
            "train",
            "--method",
            "mappo",
            "--patience",
            "0",
            "--eval",
            "0",
        ];
        args.extend(shape);
        args.extend(["--out", path_str(&out)?]);
        run(xtask, &args, root)?;
    }
    Ok(dir)
}

/// `python3 -m venv`, installing Debian's venv support first when missing.
fn create_venv(venv: &Path) -> Result<()> {
    let make = || {
        Command::new("python3")
            .args(["-m", "venv"])
            .arg(venv)
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    };
    if make() {
        return Ok(());
    }
    eprintln!("python3 -m venv failed: installing python3-venv and python3-pip with apt-get");
    let _ = std::fs::remove_dir_all(venv);
    let apt = |args: &[&str]| -> Result<()> {
        let status = Command::new("apt-get")
            .args(args)
            .status()
            .context("could not start apt-get (python3 -m venv needs python3-venv)")?;
        if !status.success() {
            bail!("`apt-get {}` failed ({status})", args.join(" "));
        }
        Ok(())
    };
    apt(&["update", "-qq"])?;
    apt(&["install", "-y", "-qq", "python3-venv", "python3-pip"])?;
    if !make() {
        bail!(
            "python3 -m venv {} failed even with python3-venv installed",
            venv.display()
        );
    }
    Ok(())
}

fn only_wheel(dir: &Path) -> Result<PathBuf> {
    let wheels: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "whl"))
        .collect();
    match wheels.as_slice() {
        [one] => Ok(one.clone()),
        _ => bail!("expected one wheel in {}, found {wheels:?}", dir.display()),
    }
}

fn path_str(path: &Path) -> Result<&str> {
    path.to_str()
        .with_context(|| format!("{} is not valid UTF-8", path.display()))
}

fn run(program: &Path, args: &[&str], dir: &Path) -> Result<()> {
    run_with(program, args, dir, &[])
}

/// [`run`] with environment variables set for the program.
fn run_with(program: &Path, args: &[&str], dir: &Path, env: &[(&str, &Path)]) -> Result<()> {
    let status = Command::new(program)
        .args(args)
        .envs(env.iter().copied())
        .current_dir(dir)
        .status()
        .with_context(|| format!("could not start {}", program.display()))?;
    if !status.success() {
        bail!(
            "`{} {}` failed ({status})",
            program.display(),
            args.join(" ")
        );
    }
    Ok(())
}
