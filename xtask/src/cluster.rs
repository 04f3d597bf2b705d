//! `cargo xtask slurm` and `cargo xtask k8s`: an experiment's work units on
//! a cluster. The scripts and manifests come from `pursuit-cluster`; this
//! module reads the configuration, plans the units, writes the files, and
//! (with `--submit`) hands the scripts to `sbatch`.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use clap::Args;
use pursuit_cluster::{Grid, Phase, Worker, k8s, slurm};
use pursuit_experiments::{Experiment, ExperimentConfig, Plan, UnitKind, prepare_folder};
use pursuit_replay::write_atomic;

use crate::experiments::read_config;

/// Slurm's `MaxArraySize` when a cluster does not say otherwise.
const SLURM_DEFAULT_MAX_ARRAY_SIZE: usize = 1001;

/// Arguments of `cargo xtask slurm`.
#[derive(Args)]
pub struct SlurmArgs {
    /// The experiment TOML (default: the built-in defaults).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The run folder, on a file system every node shares (default: the
    /// configuration's `out`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// At most this many tasks per job array (fewer when a phase has fewer units).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    shards: u64,
    /// The partition to submit to (default: the cluster's).
    #[arg(long)]
    partition: Option<String>,
    /// Time limit of each task, as sbatch reads it (`30`, `2:00:00`).
    #[arg(long)]
    time: Option<String>,
    /// Cores of each task: its worker's threads.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1024))]
    cpus_per_task: u64,
    /// Split arrays above this size (default: the cluster's MaxArraySize
    /// from `scontrol show config`, else Slurm's default, 1001).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4_000_000))]
    max_array_size: Option<u64>,
    /// Submit the scripts with sbatch and print the job ids.
    #[arg(long)]
    submit: bool,
    /// Write (and with --submit, submit) jobs for only the units of the run
    /// folder that are not done.
    #[arg(long)]
    rerun_failed: bool,
}

/// The experiment of `config` (or the defaults) with `out` as its run
/// folder, made absolute: cluster tasks start in other folders.
fn experiment(config: Option<&Path>, out: Option<&Path>) -> Result<Experiment> {
    let mut config = match config {
        Some(path) => read_config(path, false)?,
        None => ExperimentConfig::default(),
    };
    if let Some(out) = out {
        config.out = out.to_owned();
    }
    config.out = std::path::absolute(&config.out)
        .with_context(|| format!("--out {}", config.out.display()))?;
    Ok(config.validate()?)
}

/// The units of `plan` that the jobs run: all, or (rerunning) those of the
/// run folder that are not done.
fn grid(plan: &Plan, ids: Option<&[String]>) -> Grid {
    let chosen = |kind: UnitKind| {
        plan.units
            .iter()
            .filter(|u| u.kind == kind && ids.is_none_or(|ids| ids.contains(&u.id)))
            .count()
    };
    Grid {
        trainings: chosen(UnitKind::Train),
        evaluations: chosen(UnitKind::Eval) + chosen(UnitKind::Exact),
    }
}

/// Runs `cargo xtask slurm`.
pub fn slurm(args: &SlurmArgs) -> Result<()> {
    let experiment = experiment(args.config.as_deref(), args.out.as_deref())?;
    let plan = Plan::of(&experiment)?;
    let run_dir = experiment.config.out.clone();
    prepare_folder(&experiment)?;
    let folder = run_dir.join("slurm");
    let logs = folder.join("logs");
    fs::create_dir_all(&logs).with_context(|| format!("{}", logs.display()))?;
    let rerun = if args.rerun_failed {
        let missing = plan.not_done(&run_dir);
        if missing.is_empty() {
            println!(
                "every one of the {} units of {} is done: nothing to rerun (merge with `cargo \
                 xtask merge {}`)",
                plan.units.len(),
                run_dir.display(),
                run_dir.display()
            );
            return Ok(());
        }
        let path = (1..)
            .map(|k| folder.join(format!("rerun-{k}.units")))
            .find(|p| !p.exists())
            .expect("a free name");
        write_atomic(&path, (missing.join("\n") + "\n").as_bytes())?;
        println!(
            "{} of {} units are not done; their ids are in {}",
            missing.len(),
            plan.units.len(),
            path.display()
        );
        Some((path, missing))
    } else {
        None
    };
    let grid = grid(&plan, rerun.as_ref().map(|(_, ids)| ids.as_slice()));
    let max_array_size = match args.max_array_size {
        Some(size) => size as usize,
        None => cluster_max_array_size(args.submit)?,
    };
    let spec = slurm::Spec {
        name: job_name(&experiment.config.name),
        worker: Worker {
            program: std::env::current_exe().context("the path of this program")?,
            config: run_dir.join("config.toml"),
            run_dir: run_dir.clone(),
            threads: args.cpus_per_task as usize,
        },
        shards: args.shards as usize,
        partition: args.partition.clone(),
        time: args.time.clone(),
        max_array_size,
        logs,
        unit_list: rerun.map(|(path, _)| path),
    };
    let scripts = slurm::scripts(&spec, &grid)?;
    // The folder holds the latest submission's scripts only.
    for entry in fs::read_dir(&folder).with_context(|| format!("{}", folder.display()))? {
        let path = entry?.path();
        if path.extension().is_some_and(|e| e == "sbatch") {
            fs::remove_file(&path).with_context(|| format!("{}", path.display()))?;
        }
    }
    for script in &scripts {
        write_atomic(&folder.join(&script.file_name), script.text.as_bytes())?;
    }
    let submit = folder.join("submit.sh");
    write_atomic(&submit, slurm::submit_script(&scripts).as_bytes())?;
    println!(
        "{} units ({} trainings, {} evaluations and optima) as {} jobs in {} (MaxArraySize {}):",
        grid.trainings + grid.evaluations,
        grid.trainings,
        grid.evaluations,
        scripts.len(),
        folder.display(),
        max_array_size
    );
    let mut ids: Vec<String> = Vec::new();
    let mut submitted = Vec::new();
    for script in &scripts {
        let what = describe(script);
        if !args.submit {
            println!("  {:<16} {what}", script.file_name);
            continue;
        }
        let after: Vec<String> = script.after.iter().map(|&a| ids[a].clone()).collect();
        let id = sbatch(&folder.join(&script.file_name), &after)?;
        println!("  {:<16} job {id:<8} {what}", script.file_name);
        submitted.push(serde_json::json!({
            "script": script.file_name,
            "job": id,
            "phase": script.phase.map(Phase::name),
            "tasks": script.array.map(|a| a.tasks),
            "after": after,
        }));
        ids.push(id);
    }
    if args.submit {
        let jobs = folder.join("jobs.json");
        write_atomic(&jobs, serde_json::to_string_pretty(&submitted)?.as_bytes())?;
        println!(
            "submitted; the merge ({}) writes the results into {}; follow the jobs with \
             `scontrol -o show job ID` and the tasks in {}",
            ids.last().expect("a merge job"),
            run_dir.display(),
            spec.logs.display()
        );
    } else {
        println!("submit them with `bash {}`", submit.display());
    }
    Ok(())
}

fn describe(script: &slurm::Script) -> String {
    match (script.phase, script.array) {
        (Some(phase), Some(array)) => format!(
            "{} array of {} tasks: shards {}..{} of {}{}",
            phase.name(),
            array.tasks,
            array.offset,
            array.offset + array.tasks - 1,
            array.shards,
            if script.after.is_empty() {
                ""
            } else {
                ", after the trainings"
            }
        ),
        _ => "merge, after the evaluations".to_owned(),
    }
}

/// A Slurm job name from an experiment's name.
fn job_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    if clean.is_empty() {
        "pursuit".to_owned()
    } else {
        format!("pursuit-{clean}")
    }
}

/// `MaxArraySize` from `scontrol show config`; Slurm's default when there
/// is no `scontrol` and nothing is submitted.
fn cluster_max_array_size(submitting: bool) -> Result<usize> {
    let output = match Command::new("scontrol").args(["show", "config"]).output() {
        Ok(output) if output.status.success() => output,
        Ok(output) if submitting => bail!(
            "`scontrol show config` failed ({}): {}; is the cluster up?",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        ),
        Err(e) if submitting => {
            bail!("--submit needs Slurm's commands, and `scontrol` could not start: {e}")
        }
        _ => {
            println!(
                "no cluster answers `scontrol show config`: arrays are split at Slurm's default \
                 MaxArraySize, {SLURM_DEFAULT_MAX_ARRAY_SIZE} (give --max-array-size otherwise)"
            );
            return Ok(SLURM_DEFAULT_MAX_ARRAY_SIZE);
        }
    };
    let text = String::from_utf8_lossy(&output.stdout);
    let size = text
        .lines()
        .find_map(|line| {
            let (key, value) = line.split_once('=')?;
            (key.trim() == "MaxArraySize").then(|| value.trim().parse::<usize>().ok())?
        })
        .unwrap_or(SLURM_DEFAULT_MAX_ARRAY_SIZE);
    Ok(size)
}

/// Submits `script` after the jobs `after`; its job id.
fn sbatch(script: &Path, after: &[String]) -> Result<String> {
    let output = Command::new("sbatch")
        .args(slurm::sbatch_args(script, after))
        .output()
        .context("could not start `sbatch`")?;
    let printed = String::from_utf8_lossy(&output.stdout);
    if !output.status.success() {
        bail!(
            "sbatch {} failed ({}): {}",
            script.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        );
    }
    slurm::parse_job_id(&printed).with_context(|| {
        format!(
            "sbatch {} printed {printed:?}, not a job id",
            script.display()
        )
    })
}

/// Arguments of `cargo xtask k8s`.
#[derive(Args)]
pub struct K8sArgs {
    /// The experiment TOML (default: the built-in defaults).
    #[arg(long)]
    config: Option<PathBuf>,
    /// At most this many indices per Indexed Job.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    shards: u64,
    /// The image with `xtask` on its PATH (built from the repository's Dockerfile).
    #[arg(long, default_value = "pursuit:latest")]
    image: String,
    /// The run's name: prefix of every object's name (default: from the
    /// configuration's name).
    #[arg(long)]
    name: Option<String>,
    /// An existing ReadWriteMany PersistentVolumeClaim for the run folders.
    #[arg(long, default_value = "pursuit-runs")]
    claim: String,
    /// Where the claim is mounted in every pod; the run folder is MOUNT/NAME.
    #[arg(long, default_value = "/runs")]
    mount: PathBuf,
    /// Cores of each pod: its worker's threads and its CPU request.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1024))]
    cpus_per_task: u64,
    /// Retries of each index before it counts as failed.
    #[arg(long, default_value_t = 3)]
    backoff_limit_per_index: u32,
    /// Seconds that evaluation pods wait for the trainings, and the merge
    /// for the evaluations (Jobs have no dependencies between them).
    #[arg(long, default_value_t = 86_400)]
    wait: u64,
    /// The manifest file (default: `k8s-NAME.json`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `cargo xtask k8s`.
pub fn k8s(args: &K8sArgs) -> Result<()> {
    let experiment = experiment(args.config.as_deref(), None)?;
    let plan = Plan::of(&experiment)?;
    let grid = grid(&plan, None);
    let name = args.name.clone().unwrap_or_else(|| {
        job_name(&experiment.config.name)
            .to_ascii_lowercase()
            .replace('_', "-")
    });
    let spec = k8s::Spec {
        name: name.clone(),
        image: args.image.clone(),
        config_toml: ExperimentConfig {
            out: args.mount.join(&name),
            ..experiment.config.clone()
        }
        .to_toml(),
        claim: args.claim.clone(),
        mount: args.mount.clone(),
        shards: args.shards as usize,
        threads: args.cpus_per_task as usize,
        backoff_limit_per_index: args.backoff_limit_per_index,
        wait_seconds: args.wait,
    };
    let manifest = k8s::manifests(&spec, &grid)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("k8s-{name}.json")));
    write_atomic(&out, serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    println!(
        "{} units ({} trainings, {} evaluations and optima) as Indexed Jobs of {} and {} \
         indices and a merge Job, in {}; apply with `kubectl apply -f {}`",
        grid.trainings + grid.evaluations,
        grid.trainings,
        grid.evaluations,
        grid.shards(Phase::Train, spec.shards),
        grid.shards(Phase::Evaluate, spec.shards),
        out.display(),
        out.display()
    );
    Ok(())
}
