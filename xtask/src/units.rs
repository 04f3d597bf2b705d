//! The experiment grid as work units: `cargo xtask experiments --plan`
//! (the plan, with time estimates from an earlier run), `--shard I/N` (one
//! worker's units into a shared run folder) and `cargo xtask merge` (the run
//! folder's results from its units).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use pursuit_experiments::{
    Experiment, ExperimentConfig, Plan, Shard, ShardReport, Unit, UnitKind, UnitProgress,
    collect_units, lock_folder, run_differences, run_units, unit_seconds, write_run,
};

/// A kind of unit on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum KindArg {
    /// Trainings of the learned methods.
    Train,
    /// Evaluations of a method run on a cell.
    Eval,
    /// Exact optima of the small cells.
    Exact,
}

impl From<KindArg> for UnitKind {
    fn from(kind: KindArg) -> UnitKind {
        match kind {
            KindArg::Train => UnitKind::Train,
            KindArg::Eval => UnitKind::Eval,
            KindArg::Exact => UnitKind::Exact,
        }
    }
}

/// `I/N` for `--shard`.
pub fn shard(text: &str) -> Result<Shard, String> {
    text.parse()
        .map_err(|e: pursuit_experiments::UnitsError| e.to_string())
}

/// The kinds chosen (all when none is).
pub fn kinds(chosen: &[KindArg]) -> Vec<UnitKind> {
    if chosen.is_empty() {
        UnitKind::ALL.to_vec()
    } else {
        chosen.iter().map(|&k| k.into()).collect()
    }
}

/// Unit ids from a file, one per line (blank lines and `#` comments skipped).
pub fn read_unit_list(path: &Path) -> Result<Vec<String>> {
    let text = pursuit_env::read_config_file(path).context("--unit-list")?;
    Ok(text
        .lines()
        .map(str::trim)
        .filter(|line| !line.is_empty() && !line.starts_with('#'))
        .map(str::to_owned)
        .collect())
}

/// How many units of each kind `units` holds, as words.
fn counts(plan: &Plan, units: &[usize]) -> String {
    let count = |kind| {
        units
            .iter()
            .filter(|&&u| plan.units[u].kind == kind)
            .count()
    };
    format!(
        "{} trainings, {} evaluations, {} optima",
        count(UnitKind::Train),
        count(UnitKind::Eval),
        count(UnitKind::Exact)
    )
}

/// What `--plan` prints.
pub struct PlanRequest<'a> {
    /// One JSON object instead of text.
    pub json: bool,
    /// An earlier run folder in units whose unit times estimate this plan's.
    pub timings: Option<&'a Path>,
    /// Cores of the estimate's wall time.
    pub cores: usize,
}

/// Prints the plan of `experiment`.
pub fn print_plan(experiment: &Experiment, request: &PlanRequest<'_>) -> Result<()> {
    let plan = Plan::of(experiment)?;
    let every: Vec<usize> = (0..plan.units.len()).collect();
    let estimates = match request.timings {
        Some(dir) => Some(estimate(&plan, dir)?),
        None => None,
    };
    if request.json {
        let units: Vec<serde_json::Value> = plan
            .units
            .iter()
            .enumerate()
            .map(|(u, unit)| {
                let mut value = serde_json::to_value(unit).expect("units serialise");
                if let Some(estimates) = &estimates {
                    value["estimated_seconds"] = serde_json::json!(estimates.seconds[u]);
                }
                value
            })
            .collect();
        let mut out = serde_json::json!({
            "name": experiment.config.name,
            "out": experiment.config.out,
            "units": units,
        });
        if let Some(estimates) = &estimates {
            out["estimate"] = estimates.summary(request.cores);
        }
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "plan of `{}` into {}: {} units ({})",
        experiment.config.name,
        experiment.config.out.display(),
        plan.units.len(),
        counts(&plan, &every)
    );
    for (u, unit) in plan.units.iter().enumerate() {
        let estimate = estimates
            .as_ref()
            .and_then(|e| e.seconds[u])
            .map_or(String::new(), |s| format!("  ~{s:.0} s"));
        let after = if unit.depends_on.is_empty() {
            String::new()
        } else {
            format!("  after {}", unit.depends_on.join(", "))
        };
        println!("  {:<5} {}{estimate}{after}", unit.kind.name(), unit.id);
    }
    if let Some(estimates) = &estimates {
        let summary = estimates.summary(request.cores);
        println!(
            "estimated from the units of {}: {:.1} core-hours ({:.1} of trainings, {:.1} of \
             evaluations and optima); on {} cores, trainings then evaluations, {:.2} h of wall \
             time; {} units had no measured counterpart and count as 0",
            request
                .timings
                .expect("estimates come from a folder")
                .display(),
            summary["core_hours"].as_f64().unwrap_or(0.0),
            summary["training_core_hours"].as_f64().unwrap_or(0.0),
            summary["evaluation_core_hours"].as_f64().unwrap_or(0.0),
            request.cores,
            summary["wall_hours"].as_f64().unwrap_or(0.0),
            summary["unmeasured_units"]
        );
    }
    Ok(())
}

/// Estimated seconds of every unit of a plan.
struct Estimates {
    seconds: Vec<Option<f64>>,
    kinds: Vec<UnitKind>,
}

/// Each unit of `plan` estimated by the mean time of the done units of the
/// run folder `dir` that compute the same thing: same kind, method, spiders
/// and flies; for a training, else the same method and spider count (a
/// training's step budget does not depend on its fly counts).
fn estimate(plan: &Plan, dir: &Path) -> Result<Estimates> {
    let text = pursuit_env::read_config_file(&dir.join("config.toml")).context("--timings")?;
    let mut config = ExperimentConfig::from_toml(&text).context("--timings config.toml")?;
    config.out = dir.to_owned();
    let reference = Plan::of(&config.validate()?).context("--timings")?;
    let measured: Vec<(&Unit, f64)> = reference
        .units
        .iter()
        .zip(unit_seconds(&reference, dir))
        .filter_map(|(unit, seconds)| seconds.map(|s| (unit, s)))
        .collect();
    if measured.is_empty() {
        bail!(
            "--timings {}: no done unit there (a folder written by `--shard`)",
            dir.display()
        );
    }
    let mean = |keep: &dyn Fn(&Unit) -> bool| {
        let times: Vec<f64> = measured
            .iter()
            .filter(|(u, _)| keep(u))
            .map(|&(_, s)| s)
            .collect();
        (!times.is_empty()).then(|| times.iter().sum::<f64>() / times.len() as f64)
    };
    let seconds = plan
        .units
        .iter()
        .map(|unit| {
            let same = |u: &Unit| {
                u.kind == unit.kind && u.method == unit.method && u.spiders == unit.spiders
            };
            mean(&|u| same(u) && u.flies == unit.flies).or_else(|| {
                (unit.kind == UnitKind::Train)
                    .then(|| mean(&same))
                    .flatten()
            })
        })
        .collect();
    Ok(Estimates {
        seconds,
        kinds: plan.units.iter().map(|u| u.kind).collect(),
    })
}

impl Estimates {
    fn summary(&self, cores: usize) -> serde_json::Value {
        let phase = |train: bool| -> Vec<f64> {
            self.seconds
                .iter()
                .zip(&self.kinds)
                .filter(|(_, k)| (**k == UnitKind::Train) == train)
                .map(|(s, _)| s.unwrap_or(0.0))
                .collect()
        };
        let (train, rest) = (phase(true), phase(false));
        let hours = |v: &[f64]| v.iter().sum::<f64>() / 3600.0;
        serde_json::json!({
            "cores": cores,
            "core_hours": hours(&train) + hours(&rest),
            "training_core_hours": hours(&train),
            "evaluation_core_hours": hours(&rest),
            "wall_hours": (makespan(&train, cores) + makespan(&rest, cores)) / 3600.0,
            "unmeasured_units": self.seconds.iter().filter(|s| s.is_none()).count(),
        })
    }
}

/// The wall time of `jobs` on `cores` under longest-first list scheduling.
fn makespan(jobs: &[f64], cores: usize) -> f64 {
    let mut jobs = jobs.to_vec();
    jobs.sort_by(|a, b| b.total_cmp(a));
    let mut load = vec![0.0_f64; cores.max(1)];
    for job in jobs {
        let least = (0..load.len())
            .min_by(|&a, &b| load[a].total_cmp(&load[b]))
            .expect("at least one core");
        load[least] += job;
    }
    load.into_iter().fold(0.0, f64::max)
}

/// A bar over a shard's units, with a line per finished unit (what a
/// cluster's log file shows, where no bar is drawn).
struct UnitBar {
    bar: ProgressBar,
}

impl UnitProgress for UnitBar {
    fn started(&self, unit: &Unit) {
        self.bar.set_message(format!("running {}", unit.id));
    }

    fn finished(&self, unit: &Unit, seconds: f64) {
        self.bar.inc(1);
        let line = format!("done {} in {seconds:.1} s", unit.id);
        if self.bar.is_hidden() {
            // No terminal (a cluster task's log file): the bar draws nothing.
            println!("{line}");
        } else {
            self.bar.println(line);
        }
    }

    fn waiting(&self, units: usize) {
        self.bar.set_message(format!(
            "{units} evaluations wait for trainings run elsewhere"
        ));
    }
}

/// What `--shard` runs.
pub struct ShardRequest {
    /// The shard.
    pub shard: Shard,
    /// The kinds of unit.
    pub kinds: Vec<UnitKind>,
    /// Only these unit ids, if given.
    pub only: Option<Vec<String>>,
    /// How long evaluations wait for their trainings.
    pub wait: Duration,
}

/// Runs one shard's units of `experiment` into its run folder.
pub fn run_shard(experiment: &Experiment, request: &ShardRequest) -> Result<()> {
    let plan = Plan::of(experiment)?;
    let selected = plan.select(&request.kinds, request.only.as_deref(), request.shard)?;
    let shard = request.shard;
    println!(
        "shard {}/{}: {} of the plan's {} units ({}) into {}",
        shard.index,
        shard.count,
        selected.len(),
        plan.units.len(),
        counts(&plan, &selected),
        experiment.config.out.display()
    );
    let bar = ProgressBar::new(selected.len() as u64).with_style(
        ProgressStyle::with_template("units [{bar:30}] {pos}/{len} {elapsed} elapsed · {msg}")
            .expect("static template")
            .progress_chars("=> "),
    );
    let progress = UnitBar { bar };
    let started = Instant::now();
    let report = run_units(experiment, &plan, &selected, request.wait, &progress)?;
    progress.bar.finish_and_clear();
    summarise(&report, started.elapsed().as_secs_f64())
}

fn summarise(report: &ShardReport, seconds: f64) -> Result<()> {
    println!(
        "ran {} units in {seconds:.1} s; {} were done already",
        report.ran.len(),
        report.found_done.len()
    );
    if report.complete() {
        return Ok(());
    }
    for (id, why) in &report.failed {
        eprintln!("unit {id} failed: {why}");
    }
    if !report.waiting.is_empty() {
        eprintln!(
            "{} evaluations were not run: the trainings they evaluate are not done (run their \
             shards with --units train first, or give --wait SECONDS): {}",
            report.waiting.len(),
            report.waiting.join(", ")
        );
    }
    bail!(
        "{} units of this shard failed and {} wait for trainings; a rerun of the same shard \
         redoes only those",
        report.failed.len(),
        report.waiting.len()
    )
}

/// Arguments of `cargo xtask merge`.
#[derive(Args)]
pub struct MergeArgs {
    /// The run folder the units were written into.
    dir: PathBuf,
    /// Then check the merged results against this run folder (an unsharded
    /// run of the same configuration): identical apart from timing.
    #[arg(long)]
    against: Option<PathBuf>,
    /// Seconds to wait for units that other workers are still running
    /// (default 0: fail at once, naming them).
    #[arg(long, default_value_t = 0)]
    wait: u64,
}

/// The configuration saved in a run folder written by `--shard`, with the
/// folder as its output.
pub fn saved_experiment(dir: &Path) -> Result<Experiment> {
    let path = dir.join("config.toml");
    let text = pursuit_env::read_config_file(&path).with_context(|| {
        format!(
            "{} is not a run folder written by `cargo xtask experiments --shard`",
            dir.display()
        )
    })?;
    let mut config =
        ExperimentConfig::from_toml(&text).with_context(|| format!("{}", path.display()))?;
    config.out = dir.to_owned();
    Ok(config.validate()?)
}

/// Runs `cargo xtask merge`.
pub fn merge(args: &MergeArgs) -> Result<()> {
    let deadline = Instant::now() + Duration::from_secs(args.wait);
    // A merge started with its workers (a Kubernetes Job) waits for the
    // first of them to write the configuration, then for the units.
    while Instant::now() < deadline && !args.dir.join("config.toml").is_file() {
        std::thread::sleep(Duration::from_secs(2));
    }
    let mut experiment = saved_experiment(&args.dir)?;
    let plan = Plan::of(&experiment)?;
    while Instant::now() < deadline && !plan.not_done(&args.dir).is_empty() {
        std::thread::sleep(Duration::from_secs(2));
    }
    let lock = lock_folder(&args.dir).context("merge")?;
    let results = collect_units(&mut experiment, &plan)?;
    let unit_time: f64 = unit_seconds(&plan, &args.dir).into_iter().flatten().sum();
    let mut files = write_run(&args.dir, &experiment, &results, unit_time)?;
    let replays = pursuit_replay::write_run_replays(&args.dir, &experiment, &Default::default())?;
    pursuit_replay::link_replays(&args.dir, &replays)?;
    files.written.extend(replays.into_iter().map(|r| r.path));
    lock.complete()?;
    println!(
        "merged {} units ({}; {unit_time:.1} s of unit time) into {}:",
        plan.units.len(),
        counts(&plan, &(0..plan.units.len()).collect::<Vec<_>>()),
        args.dir.display()
    );
    for file in &files.written {
        println!("  {}", file.display());
    }
    if let Some(other) = &args.against {
        let differences = run_differences(&args.dir, other);
        if !differences.is_empty() {
            for difference in &differences {
                eprintln!("  {difference}");
            }
            bail!(
                "{} and {} differ in {} places (above), apart from timing",
                args.dir.display(),
                other.display(),
                differences.len()
            );
        }
        println!(
            "identical to {} apart from timing: results.csv, results.json, \
             results.marl-eval.json, config.toml, the length and profile figures, every model file",
            other.display()
        );
    }
    Ok(())
}
