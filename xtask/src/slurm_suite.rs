//! The `slurm` suite of `cargo xtask test`: a real one-node Slurm
//! (`ci/slurm-cluster.sh`: Debian's slurm-wlm and munge, installed with apt
//! when missing), the smoke grid (`configs/cluster-smoke.toml`) submitted
//! through `cargo xtask slurm --submit` with arrays split by the cluster's
//! small `MaxArraySize`, the jobs followed with `scontrol -o show job`
//! until the merge job has written the run, and the merged run checked
//! against an unsharded run of the same configuration; then two units'
//! done markers are removed, `--rerun-failed --submit` runs just those, and
//! the check is repeated. The daemons this suite started are stopped
//! however it ends.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use pursuit_experiments::run_differences;

use crate::test::{run_command as run, workspace_root};

/// The smoke grid's configuration, relative to the workspace root.
const CONFIG: &str = "configs/cluster-smoke.toml";
/// Tasks per phase: more than the cluster's MaxArraySize (3), so arrays split.
const SHARDS: &str = "4";
/// The longest the jobs may take.
const LIMIT: Duration = Duration::from_secs(900);

/// Stops the daemons `ci/slurm-cluster.sh start` started, when dropped.
struct Cluster {
    script: PathBuf,
    state: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(&self.script)
            .arg("stop")
            .arg(&self.state)
            .status();
    }
}

/// Runs the suite.
pub fn suite() -> Result<()> {
    let root = workspace_root();
    let work = root.join("target").join("slurm-test");
    if work.exists() {
        fs::remove_dir_all(&work).with_context(|| format!("{}", work.display()))?;
    }
    let state = work.join("cluster");
    let sharded = work.join("sharded");
    let unsharded = work.join("unsharded");
    let script = root.join("ci").join("slurm-cluster.sh");
    run(Command::new("bash").arg(&script).arg("start").arg(&state))?;
    let _cluster = Cluster {
        script,
        state: state.clone(),
    };
    let conf = state.join("slurm.conf");
    let xtask = std::env::current_exe().context("the path of this program")?;
    let config = root.join(CONFIG);

    let submit = |more: &[&str]| -> Result<()> {
        let started = Instant::now();
        run(Command::new(&xtask)
            .env("SLURM_CONF", &conf)
            .arg("slurm")
            .arg("--config")
            .arg(&config)
            .arg("--out")
            .arg(&sharded)
            .args(["--shards", SHARDS, "--submit"])
            .args(more))?;
        let jobs = submitted_jobs(&sharded)?;
        wait_for(&conf, &jobs, &sharded)?;
        eprintln!(
            "slurm suite: every job completed {:.0} s after submission",
            started.elapsed().as_secs_f64()
        );
        Ok(())
    };
    submit(&[])?;
    run(Command::new(&xtask)
        .arg("experiments")
        .arg("--config")
        .arg(&config)
        .arg("--out")
        .arg(&unsharded))?;
    identical(&sharded, &unsharded)?;

    // What a failed task leaves: a training and an evaluation without their
    // done markers. `--rerun-failed` runs just those two again.
    for prefix in ["train-", "eval-mappo-"] {
        let marker = first_unit(&sharded, prefix)?.join(pursuit_experiments::DONE_FILE);
        fs::remove_file(&marker).with_context(|| format!("{}", marker.display()))?;
    }
    submit(&["--rerun-failed"])?;
    let rerun = fs::read_to_string(sharded.join("slurm").join("rerun-1.units"))
        .context("the rerun's unit list")?;
    if rerun.lines().count() != 2 {
        bail!("--rerun-failed listed {rerun:?}, not the two units left undone");
    }
    identical(&sharded, &unsharded)
}

/// Fails, listing them, if the runs differ apart from timing.
fn identical(sharded: &Path, unsharded: &Path) -> Result<()> {
    let differences = run_differences(sharded, unsharded);
    if !differences.is_empty() {
        for difference in &differences {
            eprintln!("  {difference}");
        }
        bail!(
            "the run merged on Slurm differs from the unsharded run in {} places",
            differences.len()
        );
    }
    eprintln!(
        "slurm suite: the run merged on Slurm ({}) is identical to the unsharded run apart \
         from timing",
        sharded.display()
    );
    Ok(())
}

/// The folder of the first unit (by name) whose id starts with `prefix`.
fn first_unit(run: &Path, prefix: &str) -> Result<PathBuf> {
    let units = run.join(pursuit_experiments::UNITS_DIR);
    let mut found: Vec<PathBuf> = fs::read_dir(&units)
        .with_context(|| format!("{}", units.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(prefix))
        })
        .collect();
    found.sort();
    found
        .into_iter()
        .next()
        .with_context(|| format!("no unit {prefix}… in {}", units.display()))
}

/// The job ids that `cargo xtask slurm --submit` recorded.
fn submitted_jobs(run: &Path) -> Result<Vec<String>> {
    let path = run.join("slurm").join("jobs.json");
    let text = fs::read_to_string(&path).with_context(|| format!("{}", path.display()))?;
    let jobs: Vec<serde_json::Value> =
        serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
    jobs.iter()
        .map(|job| {
            job["job"]
                .as_str()
                .map(str::to_owned)
                .with_context(|| format!("{}: a job without an id", path.display()))
        })
        .collect()
}

/// Waits until every task of every job in `jobs` has completed; fails,
/// with the tasks' logs, as soon as one ends otherwise.
fn wait_for(conf: &Path, jobs: &[String], run: &Path) -> Result<()> {
    let deadline = Instant::now() + LIMIT;
    loop {
        let mut pending = 0;
        for job in jobs {
            let output = Command::new("scontrol")
                .env("SLURM_CONF", conf)
                .args(["-o", "show", "job", job])
                .output()
                .context("could not start `scontrol`")?;
            if !output.status.success() {
                bail!(
                    "scontrol show job {job}: {}",
                    String::from_utf8_lossy(&output.stderr).trim()
                );
            }
            for line in String::from_utf8_lossy(&output.stdout).lines() {
                let state = field(line, "JobState").unwrap_or("UNKNOWN");
                match state {
                    "COMPLETED" => {}
                    "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING" => pending += 1,
                    _ => {
                        show_logs(run);
                        bail!(
                            "job {} ended {state} ({})",
                            field(line, "JobId").unwrap_or(job),
                            field(line, "Reason").unwrap_or("no reason given")
                        );
                    }
                }
            }
        }
        if pending == 0 {
            return Ok(());
        }
        if Instant::now() > deadline {
            show_logs(run);
            bail!("{pending} Slurm tasks still not done after {LIMIT:?}");
        }
        std::thread::sleep(Duration::from_secs(2));
    }
}

/// The value of `key=` in one line of `scontrol -o show job`.
fn field<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    line.split_whitespace()
        .find_map(|word| word.strip_prefix(key)?.strip_prefix('='))
}

fn show_logs(run: &Path) {
    let logs = run.join("slurm").join("logs");
    let Ok(entries) = fs::read_dir(&logs) else {
        return;
    };
    let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    paths.sort();
    for path in paths {
        let text = fs::read_to_string(&path).unwrap_or_default();
        let tail: Vec<&str> = text.lines().rev().take(15).collect();
        eprintln!("--- {} (last lines)", path.display());
        for line in tail.into_iter().rev() {
            eprintln!("{line}");
        }
    }
}
