//! `cargo xtask experiments`: the paper's grid of cells for every method,
//! written to a run folder.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use pursuit_experiments::{
    CellResult, Checkpoint, Experiment, ExperimentConfig, LEARNED, Progress, Shard, TrainProgress,
    Trained, check_episodes, check_threads, lock_folder, train_and_run, training_jobs,
    unstated_keys, write_run,
};
use pursuit_learn::CurvePoint;

use crate::cli;
use crate::units;

/// Arguments of `cargo xtask experiments`; each flag overrides the configuration.
#[derive(Args)]
pub struct ExperimentsArgs {
    /// The experiment TOML (default: the built-in defaults, identical to configs/paper.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Methods, comma-separated.
    #[arg(long)]
    methods: Option<String>,
    /// Spider counts: `4`, `1,2`, `1-4`.
    #[arg(long)]
    spiders: Option<String>,
    /// Fly counts: `10`, `1,5`, `1-10`.
    #[arg(long)]
    flies: Option<String>,
    /// Episodes per cell and method (2 to 1,000,000).
    #[arg(long)]
    episodes: Option<u64>,
    /// Evaluation seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (0: every core). Results do not depend on it. At most 1,024.
    #[arg(long)]
    threads: Option<usize>,
    /// The run folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Load learned methods' models from this folder (an earlier run folder,
    /// or one with a subfolder per learned method) instead of training.
    #[arg(long)]
    models: Option<PathBuf>,
    /// Training seeds of the learned methods, comma-separated.
    #[arg(long, value_delimiter = ',')]
    seeds: Option<Vec<u64>>,
    /// Which model of each training to evaluate: `best` (by the
    /// early-stopping criterion) or `last`.
    #[arg(long, value_parser = checkpoint)]
    checkpoint: Option<Checkpoint>,
    /// Print the plan of work units (trainings, evaluations, optima, with
    /// their ids and dependencies) and exit.
    #[arg(long)]
    plan: bool,
    /// With --plan: one JSON object.
    #[arg(long, requires = "plan")]
    json: bool,
    /// With --plan: estimate every unit's time from the done units of this
    /// earlier run folder (one written by --shard on the same machine).
    #[arg(long, requires = "plan")]
    timings: Option<PathBuf>,
    /// With --plan --timings: the cores the estimated wall time is for.
    #[arg(long, requires = "timings", default_value_t = 100)]
    cores: usize,
    /// Run only shard I of N (I counted from 0) of the plan's units into the
    /// run folder, which several workers can share; `cargo xtask merge
    /// RUN_DIR` then writes the results.
    #[arg(long, value_parser = units::shard)]
    shard: Option<Shard>,
    /// With --shard: the kinds of unit to run (train, eval, exact), comma-separated; all by default.
    #[arg(long, value_delimiter = ',', requires = "shard")]
    units: Vec<units::KindArg>,
    /// With --shard: only the units whose ids this file lists, one per line
    /// (what `cargo xtask slurm --rerun-failed` writes).
    #[arg(long, requires = "shard")]
    unit_list: Option<PathBuf>,
    /// With --shard: seconds that evaluations wait for trainings run by
    /// other workers (default 0: they are left for a rerun).
    #[arg(long, requires = "shard", default_value_t = 0)]
    wait: u64,
    /// Not a flag: the fuzz harness checks configurations without printing.
    #[arg(skip)]
    pub quiet: bool,
}

fn checkpoint(text: &str) -> Result<Checkpoint, String> {
    match text {
        "best" => Ok(Checkpoint::Best),
        "last" => Ok(Checkpoint::Last),
        other => Err(format!("{other:?} is not a checkpoint: best or last")),
    }
}

/// The experiment configuration in `path`, saying (unless `quiet`) which
/// keys it leaves at their defaults (on standard error: `--plan --json`
/// prints only JSON).
pub fn read_config(path: &Path, quiet: bool) -> Result<ExperimentConfig> {
    let text = pursuit_env::read_config_file(path).context("--config")?;
    let config = ExperimentConfig::from_toml(&text)
        .with_context(|| format!("--config {}", path.display()))?;
    let unstated = unstated_keys::<ExperimentConfig>(&text);
    if !unstated.is_empty() && !quiet {
        eprintln!(
            "{} leaves at their defaults: {}",
            path.display(),
            unstated.join(", ")
        );
    }
    Ok(config)
}

impl ExperimentsArgs {
    fn config(&self) -> Result<ExperimentConfig> {
        let mut config = match &self.config {
            Some(path) => read_config(path, self.quiet)?,
            None => ExperimentConfig::default(),
        };
        if let Some(methods) = &self.methods {
            config.methods = methods.split(',').map(|m| m.trim().to_owned()).collect();
            if !config.methods.contains(&config.reference) {
                config.reference = config.methods[0].clone();
            }
        }
        if let Some(spiders) = &self.spiders {
            config.spiders = cli::counts(spiders).context("--spiders")?;
        }
        if let Some(flies) = &self.flies {
            config.flies = cli::counts(flies).context("--flies")?;
        }
        config.episodes = self.episodes.unwrap_or(config.episodes);
        config.seed = self.seed.unwrap_or(config.seed);
        config.threads = self.threads.unwrap_or(config.threads);
        config.out = self.out.clone().unwrap_or(config.out);
        if self.models.is_some() {
            config.training.models = self.models.clone();
        }
        if let Some(seeds) = &self.seeds {
            config.training.seeds = seeds.clone();
        }
        if let Some(checkpoint) = self.checkpoint {
            config.training.checkpoint = checkpoint;
        }
        Ok(config)
    }
}

/// A progress bar over episodes that also counts finished cells.
struct Bar {
    bar: ProgressBar,
    cells: AtomicUsize,
    total_cells: usize,
}

impl Progress for Bar {
    fn episode_done(&self) {
        self.bar.inc(1);
    }

    fn cell_done(&self, result: &CellResult) {
        let done = self.cells.fetch_add(1, Ordering::Relaxed) + 1;
        self.bar.set_message(format!(
            "cells {done}/{} (last: {} {}×{})",
            self.total_cells, result.method, result.spiders, result.flies
        ));
    }
}

/// One bar over every cell's training steps.
struct TrainingBar {
    bar: ProgressBar,
    steps: Vec<AtomicU64>,
    done: AtomicUsize,
}

impl TrainProgress for TrainingBar {
    fn point(&self, index: usize, point: &CurvePoint) {
        self.steps[index].store(point.steps, Ordering::Relaxed);
        self.bar
            .set_position(self.steps.iter().map(|s| s.load(Ordering::Relaxed)).sum());
    }

    fn trained(&self, index: usize, trained: &Trained) {
        if let Some(last) = trained.curve.last() {
            self.point(index, last);
        }
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        self.bar
            .set_message(format!("trainings {done}/{}", self.steps.len()));
    }
}

/// The bar over the trainings' steps, or `None` when the run trains nothing
/// (no learned method, or models loaded with `--models`).
fn training_bar(experiment: &Experiment, bars: &MultiProgress) -> Result<Option<TrainingBar>> {
    let config = &experiment.config;
    if config.training.models.is_some() {
        return Ok(None);
    }
    let planned = training_jobs(experiment)?;
    if planned.is_empty() {
        return Ok(None);
    }
    let jobs = planned.len();
    let budget: u64 = planned
        .iter()
        .map(|job| match job.method.as_str() {
            "dqn" => config.params.dqn.total_steps,
            _ => config.params.mappo.total_steps,
        })
        .sum();
    let bar = bars.add(ProgressBar::new(budget)).with_style(
        ProgressStyle::with_template(
            "training   [{bar:30}] {percent}% {elapsed} elapsed, ETA {eta} · {msg}",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    bar.set_message(format!("trainings 0/{jobs}"));
    Ok(Some(TrainingBar {
        bar,
        steps: (0..jobs).map(|_| AtomicU64::new(0)).collect(),
        done: AtomicUsize::new(0),
    }))
}

/// Checks every flag and the configuration and builds the methods; runs
/// nothing and writes nothing.
pub fn prepare(args: &ExperimentsArgs) -> Result<Experiment> {
    // The flags first, so that the message names the flag, not the key.
    if let Some(episodes) = args.episodes {
        check_episodes("--episodes", episodes)?;
    }
    if let Some(threads) = args.threads {
        check_threads("--threads", threads)?;
    }
    let config = args.config()?;
    if args.models.is_some() && !config.methods.iter().any(|m| LEARNED.contains(&m.as_str())) {
        bail!(
            "--models is read only by the learned methods (mappo, dqn), and the methods are {}",
            config.methods.join(",")
        );
    }
    Ok(config.validate()?)
}

/// Runs the command: trains the learned methods while the planners are
/// evaluated, then evaluates the trained models, and writes the run folder.
pub fn run_command(args: &ExperimentsArgs) -> Result<()> {
    let mut experiment = prepare(args)?;
    if args.plan {
        let request = units::PlanRequest {
            json: args.json,
            timings: args.timings.as_deref(),
            cores: args.cores,
        };
        return units::print_plan(&experiment, &request);
    }
    if let Some(shard) = args.shard {
        let request = units::ShardRequest {
            shard,
            kinds: units::kinds(&args.units),
            only: match &args.unit_list {
                Some(path) => Some(units::read_unit_list(path)?),
                None => None,
            },
            wait: std::time::Duration::from_secs(args.wait),
        };
        return units::run_shard(&experiment, &request);
    }
    let config = experiment.config.clone();
    // Before any work: the folder is writable and no other run writes it.
    let lock = lock_folder(&config.out).context("--out")?;
    lock.mark_incomplete("a `cargo xtask experiments` run")?;
    let bars = MultiProgress::new();
    let training = training_bar(&experiment, &bars)?;
    let total_cells = experiment.methods.len() * experiment.scenarios.len();
    let bar = bars
        .add(ProgressBar::new(total_cells as u64 * config.episodes))
        .with_style(
            ProgressStyle::with_template(
                "evaluation [{bar:30}] {percent}% {elapsed} elapsed, ETA {eta} · {msg}",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
    bar.set_message(format!("cells 0/{total_cells}"));
    let progress = Bar {
        bar,
        cells: AtomicUsize::new(0),
        total_cells,
    };
    let (started, cpu_started) = (Instant::now(), pursuit_experiments::process_cpu_seconds());
    // With nothing to train (no learned method, or `--models`), `train_and_run`
    // loads the models and runs everything; the training bar then stays out.
    let silent = pursuit_experiments::Silent;
    let training_progress: &dyn TrainProgress = match &training {
        Some(bar) => bar,
        None => &silent,
    };
    let results = train_and_run(&mut experiment, training_progress, &progress)?;
    let wall = started.elapsed().as_secs_f64();
    let cpu = cpu_started
        .zip(pursuit_experiments::process_cpu_seconds())
        .map_or(String::new(), |(from, to)| {
            let cpu = to - from;
            format!(
                " ({cpu:.1} s of CPU time: {:.2} cores busy)",
                cpu / wall.max(1e-9)
            )
        });
    if let Some(training) = &training {
        training.bar.finish_and_clear();
    }
    progress.bar.finish_and_clear();
    if !experiment.trainings.is_empty() {
        let records = pursuit_experiments::training_records(&experiment);
        let reused = records.iter().filter(|t| t.reused).count();
        let seconds: f64 = records.iter().map(|t| t.wall_seconds).sum();
        let cpu_seconds = pursuit_experiments::new_trainings_cpu_seconds(&records)
            .map_or(String::new(), |cpu| {
                format!(" ({cpu:.1} s of CPU time on the threads of those run now)")
            });
        println!(
            "{} trainings ({reused} found done in {}), {seconds:.1} s of training in all{cpu_seconds}",
            records.len(),
            experiment.config.out.join("models").display(),
        );
        let here = pursuit_learn::kernels();
        let other = records.iter().filter(|t| t.other_kernels(&here)).count();
        if other > 0 {
            eprintln!(
                "warning: {other} of {} trainings were made where Burn's kernels differ from \
                 this machine's `{here}` (report.md lists them): training them here would give \
                 other models",
                records.len()
            );
        }
    }
    let mut files = write_run(&config.out, &experiment, &results, wall)?;
    // A few cells' first episodes as HTML replays, linked from report.md.
    let replays = pursuit_replay::write_run_replays(&config.out, &experiment, &Default::default())?;
    pursuit_replay::link_replays(&config.out, &replays)?;
    files.written.extend(replays.into_iter().map(|r| r.path));
    pursuit_fault::point("run-written-unmarked");
    lock.complete()?;
    println!(
        "{} method runs × {} cells × {} episodes, trainings included, in {wall:.1} s{cpu}; wrote {}:",
        experiment.methods.len(),
        experiment.scenarios.len(),
        config.episodes,
        config.out.display()
    );
    for file in &files.written {
        println!("  {}", file.display());
    }
    Ok(())
}
