//! Work units: an experiment grid as a plan of units that any number of
//! workers (the tasks of a Slurm job array, the indices of a Kubernetes
//! Indexed Job, or one process) run into one shared run folder, and that
//! [`collect_units`] turns into the same [`RunResults`] as an unsharded run
//! ([`train_and_run`](crate::train_and_run)) of the same configuration.
//!
//! A unit is one training (a learner, its layout group and a seed), one
//! evaluation (a method run on a cell) or one exact optimum. Its id names it
//! and ends with the first 12 hex digits of the SHA-256 of its content (the
//! training description, or the method, its parameters, the cell, the
//! rules, the reward, the episodes and seeds, and the ids of the trainings
//! it evaluates), so a unit computed for another configuration is never
//! taken for this one's.
//!
//! In the run folder:
//! - `config.toml`: the configuration, written by the first worker; every
//!   other worker checks that it runs the same one;
//! - `models/…`: the trainings' folders, where an unsharded run puts them;
//! - `units/<id>/outcome.json`: an evaluation's episodes and summary, an
//!   optimum, or what a training found;
//! - `units/<id>/done.json`: the done marker, written last, holding the
//!   size and SHA-256 of every file the unit wrote.
//!
//! A unit is done when its marker names it and every file it lists has its
//! size and checksum; anything else is redone. Every file is written under
//! a temporary name and renamed. While a unit runs its folder is locked
//! (`flock`, released by the kernel however the process ends), so two
//! workers given the same unit take turns and the second finds it done.

use std::collections::{BTreeSet, HashMap};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use pursuit_learn::CurvePoint;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use sha2::{Digest, Sha256};
use thiserror::Error;

use crate::config::{ConfigError, Experiment, ExperimentConfig};
use crate::eval::{CellResult, EpisodeResult};
use crate::learners::{
    CellTraining, LearnersError, TrainingJob, install_trainings, learned_methods, longest_first,
    training_jobs,
};
use crate::runner::{
    CellOutcome, Optimum, Progress, RunResults, evaluate_cell, method_names, rules_label,
    solve_optimum, wants_optimum,
};
use crate::training::{TrainSpec, load_cell, train_cell};

/// The folder of the units' records inside a run folder.
pub const UNITS_DIR: &str = "units";
/// A unit's done marker, inside its folder.
pub const DONE_FILE: &str = "done.json";
/// A unit's outcome, inside its folder.
pub const OUTCOME_FILE: &str = "outcome.json";

/// What a unit computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UnitKind {
    /// One training of a learned method.
    Train,
    /// One method run on one cell.
    Eval,
    /// The exact optimum of one cell.
    Exact,
}

impl UnitKind {
    /// Every kind, in the order a run needs them.
    pub const ALL: [UnitKind; 3] = [UnitKind::Train, UnitKind::Eval, UnitKind::Exact];

    /// The kind's name: `train`, `eval` or `exact`.
    pub fn name(self) -> &'static str {
        match self {
            UnitKind::Train => "train",
            UnitKind::Eval => "eval",
            UnitKind::Exact => "exact",
        }
    }
}

/// One unit of a plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    /// The stable id, derived from the unit's content.
    pub id: String,
    /// What it computes.
    pub kind: UnitKind,
    /// The method trained or evaluated (`None` for an optimum).
    pub method: Option<String>,
    /// The training seed of a training, or of the models an evaluation uses.
    pub training_seed: Option<u64>,
    /// Spiders of the cell (of the model, for a training).
    pub spiders: usize,
    /// Flies of the cell; for a training, the fly counts it trains on.
    pub flies: Vec<usize>,
    /// Units that must be done before this one runs.
    pub depends_on: Vec<String>,
}

/// What running a unit means, beside its public description.
#[derive(Clone, Debug)]
enum Work {
    /// Training job `jobs[i]`.
    Train(usize),
    /// Method run `run` of the experiment on scenario `scenario`.
    Eval { run: usize, scenario: usize },
    /// The optimum of scenario `scenario`.
    Exact { scenario: usize },
}

/// The units of an experiment, trainings first (in
/// [`training_jobs`] order), then the evaluations
/// (method runs in configuration order, cells in configuration order), then
/// the optima.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Every unit.
    pub units: Vec<Unit>,
    work: Vec<Work>,
    jobs: Vec<TrainingJob>,
    specs: Vec<TrainSpec>,
    /// Index of every training unit in longest-first order.
    longest: Vec<usize>,
}

/// A slice of the plan for one worker: `index` of `count`, counted from 0
/// (as `SLURM_ARRAY_TASK_ID` and `JOB_COMPLETION_INDEX` are).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This worker, `0..count`.
    pub index: usize,
    /// Workers in all.
    pub count: usize,
}

impl Shard {
    /// The one shard of an unsharded run.
    pub const ALL: Shard = Shard { index: 0, count: 1 };
}

impl FromStr for Shard {
    type Err = UnitsError;

    /// `I/N`, with `0 <= I < N`.
    fn from_str(text: &str) -> Result<Shard, UnitsError> {
        let bad = |why: &str| UnitsError::Shard {
            text: text.to_owned(),
            why: why.to_owned(),
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("write it I/N, with I counted from 0: 0/4 … 3/4"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| bad("I is not a whole number"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if count == 0 || count > MAX_SHARDS {
            return Err(bad(&format!("N must be between 1 and {MAX_SHARDS}")));
        }
        if index >= count {
            return Err(bad("I counts from 0, so it must be below N"));
        }
        Ok(Shard { index, count })
    }
}

/// The most shards a plan is dealt into.
pub const MAX_SHARDS: usize = 100_000;

/// Why units could not be planned, run or collected.
#[derive(Debug, Error)]
pub enum UnitsError {
    /// The configuration is unusable.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A training could not be run or loaded.
    #[error(transparent)]
    Learners(#[from] LearnersError),
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A shard that is not `I/N`.
    #[error("invalid shard {text:?}: {why}")]
    Shard {
        /// What was given.
        text: String,
        /// What is wrong.
        why: String,
    },
    /// The run folder holds another configuration's units.
    #[error(
        "{} holds the units of another configuration (its config.toml differs from this \
         one's): choose another output folder, or run the configuration saved there \
         (--config {}/config.toml)",
        dir.display(), dir.display()
    )]
    OtherConfiguration {
        /// The run folder.
        dir: PathBuf,
    },
    /// A unit id that is not in the plan.
    #[error("unit {id:?} is not in this configuration's plan (see `--plan`)")]
    UnknownUnit {
        /// The id.
        id: String,
    },
    /// Units that a merge needs are not done.
    #[error(
        "{} of {total} units are not done, so there is nothing to merge yet ({}); run their \
         shards again (a rerun skips what is done)",
        missing.len(), list(missing)
    )]
    NotDone {
        /// Their ids.
        missing: Vec<String>,
        /// Units in the plan.
        total: usize,
    },
    /// A unit's outcome file does not read back.
    #[error("unit {id}: {why}")]
    Outcome {
        /// The unit.
        id: String,
        /// What is wrong.
        why: String,
    },
    /// `training.models` in a sharded run.
    #[error(
        "`training.models`: a run in units trains its own models; evaluate loaded models \
         with an unsharded run"
    )]
    LoadedModels,
}

fn list(ids: &[String]) -> String {
    const SHOWN: usize = 5;
    let mut text = ids[..ids.len().min(SHOWN)].join(", ");
    if ids.len() > SHOWN {
        text.push_str(&format!(" and {} more", ids.len() - SHOWN));
    }
    text
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> UnitsError + '_ {
    move |source| UnitsError::Io {
        path: path.to_owned(),
        source,
    }
}

/// The first 12 hex digits of the SHA-256 of `content`'s JSON.
fn digest(content: &Value) -> String {
    let text = serde_json::to_string(content).expect("JSON values serialise");
    hex(&Sha256::digest(text.as_bytes()))[..12].to_owned()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A training's fly counts in its id: `3`, `1to10` for a run of counts,
/// `1_3` otherwise.
fn flies_label(flies: &[usize]) -> String {
    let contiguous = flies.windows(2).all(|w| w[1] == w[0] + 1);
    match flies {
        [first, .., last] if contiguous => format!("{first}to{last}"),
        _ => flies
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join("_"),
    }
}

impl Plan {
    /// The plan of `experiment`.
    pub fn of(experiment: &Experiment) -> Result<Plan, UnitsError> {
        let config = &experiment.config;
        if config.training.models.is_some() {
            return Err(UnitsError::LoadedModels);
        }
        let jobs = training_jobs(experiment)?;
        let mut units = Vec::new();
        let mut work = Vec::new();
        let mut specs = Vec::new();
        for (j, job) in jobs.iter().enumerate() {
            let spec = job.spec(&config.params)?;
            let hash = digest(&json!({
                "kind": "train",
                "method": job.method,
                "description": spec.to_toml(),
            }));
            let flies = job_flies(job);
            units.push(Unit {
                id: format!(
                    "train-{}-seed{}-{}x{}-{hash}",
                    job.method,
                    job.seed,
                    job.scenario.spiders(),
                    flies_label(&flies)
                ),
                kind: UnitKind::Train,
                method: Some(job.method.clone()),
                training_seed: Some(job.seed),
                spiders: job.scenario.spiders(),
                flies,
                depends_on: Vec::new(),
            });
            work.push(Work::Train(j));
            specs.push(spec);
        }
        let common = json!({
            "version": env!("CARGO_PKG_VERSION"),
            "rules": experiment.rules,
            "reward": config.reward,
            "episodes": config.episodes,
            "seed": config.seed,
            "label": rules_label(experiment),
        });
        for (run, method_run) in experiment.methods.iter().enumerate() {
            let name = method_run.name();
            let params = match name.as_str() {
                "rollout" | "rollout-joint" => json!(config.params.rollout),
                "optimal" => json!(config.params.exact),
                _ => Value::Null,
            };
            for (s, scenario) in experiment.scenarios.iter().enumerate() {
                let depends_on: Vec<String> = match method_run.seed {
                    None => Vec::new(),
                    Some(seed) => jobs
                        .iter()
                        .enumerate()
                        .filter(|(_, job)| {
                            job.method == name
                                && job.seed == seed
                                && job.serves(config.training.layout, scenario)
                        })
                        .map(|(j, _)| units[j].id.clone())
                        .collect(),
                };
                let hash = digest(&json!({
                    "kind": "eval",
                    "method": name,
                    "training_seed": method_run.seed,
                    "params": params,
                    "sampling": config.training.sampling,
                    "checkpoint": config.training.checkpoint,
                    "cell": [scenario.spiders(), scenario.flies()],
                    "common": common,
                    "trainings": depends_on,
                }));
                let seed = method_run
                    .seed
                    .map_or(String::new(), |s| format!("-seed{s}"));
                units.push(Unit {
                    id: format!(
                        "eval-{name}{seed}-{}x{}-{hash}",
                        scenario.spiders(),
                        scenario.flies()
                    ),
                    kind: UnitKind::Eval,
                    method: Some(name.clone()),
                    training_seed: method_run.seed,
                    spiders: scenario.spiders(),
                    flies: vec![scenario.flies()],
                    depends_on,
                });
                work.push(Work::Eval { run, scenario: s });
            }
        }
        for (s, scenario) in experiment.scenarios.iter().enumerate() {
            if !wants_optimum(experiment, scenario) {
                continue;
            }
            let hash = digest(&json!({
                "kind": "exact",
                "version": env!("CARGO_PKG_VERSION"),
                "rules": experiment.rules,
                "exact": config.params.exact,
                "cell": [scenario.spiders(), scenario.flies()],
            }));
            units.push(Unit {
                id: format!("exact-{}x{}-{hash}", scenario.spiders(), scenario.flies()),
                kind: UnitKind::Exact,
                method: None,
                training_seed: None,
                spiders: scenario.spiders(),
                flies: vec![scenario.flies()],
                depends_on: Vec::new(),
            });
            work.push(Work::Exact { scenario: s });
        }
        let longest = longest_first(&jobs);
        Ok(Plan {
            units,
            work,
            jobs,
            specs,
            longest,
        })
    }

    /// The index of the unit `id`.
    pub fn position(&self, id: &str) -> Option<usize> {
        self.units.iter().position(|u| u.id == id)
    }

    /// The units of shard `shard` among those of `kinds` (and, if `only` is
    /// given, among those ids): the units of each kind are dealt round-robin
    /// to the shards, trainings longest first, so that every shard gets a
    /// like share of each. Returns unit indices in plan order.
    pub fn select(
        &self,
        kinds: &[UnitKind],
        only: Option<&[String]>,
        shard: Shard,
    ) -> Result<Vec<usize>, UnitsError> {
        let only: Option<BTreeSet<usize>> = match only {
            None => None,
            Some(ids) => Some(
                ids.iter()
                    .map(|id| {
                        self.position(id)
                            .ok_or_else(|| UnitsError::UnknownUnit { id: id.clone() })
                    })
                    .collect::<Result<_, _>>()?,
            ),
        };
        let mut chosen = Vec::new();
        for &kind in kinds {
            let dealt: Vec<usize> = match kind {
                UnitKind::Train => self.longest.clone(),
                _ => (0..self.units.len())
                    .filter(|&u| self.units[u].kind == kind)
                    .collect(),
            };
            chosen.extend(
                dealt
                    .into_iter()
                    .filter(|u| only.as_ref().is_none_or(|only| only.contains(u)))
                    .enumerate()
                    .filter(|(k, _)| k % shard.count == shard.index)
                    .map(|(_, u)| u),
            );
        }
        chosen.sort_unstable();
        chosen.dedup();
        Ok(chosen)
    }

    /// The folder a training unit writes its models into.
    fn training_dir(&self, out: &Path, unit: usize) -> Option<PathBuf> {
        match self.work[unit] {
            Work::Train(j) => Some(self.jobs[j].dir(out)),
            _ => None,
        }
    }

    /// Whether unit `unit` is done in the run folder `out`.
    pub fn state(&self, out: &Path, unit: usize) -> UnitState {
        let id = &self.units[unit].id;
        let path = unit_dir(out, id).join(DONE_FILE);
        let text = match fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return UnitState::Missing,
            Err(e) => return UnitState::Invalid(format!("{}: {e}", path.display())),
        };
        let marker: Marker = match serde_json::from_str(&text) {
            Ok(marker) => marker,
            Err(e) => return UnitState::Invalid(format!("{}: {e}", path.display())),
        };
        if marker.id != *id {
            return UnitState::Invalid(format!("{} names unit {}", path.display(), marker.id));
        }
        for file in &marker.files {
            let path = out.join(&file.path);
            match fs::read(&path) {
                Ok(bytes) if bytes.len() as u64 == file.bytes && sha256(&bytes) == file.sha256 => {}
                Ok(_) => {
                    return UnitState::Invalid(format!(
                        "{} does not match its checksum",
                        path.display()
                    ));
                }
                Err(e) => return UnitState::Invalid(format!("{}: {e}", path.display())),
            }
        }
        UnitState::Done {
            seconds: marker.seconds,
        }
    }

    /// The ids of the units of `out` that are not done, in plan order.
    pub fn not_done(&self, out: &Path) -> Vec<String> {
        (0..self.units.len())
            .filter(|&u| !self.state(out, u).is_done())
            .map(|u| self.units[u].id.clone())
            .collect()
    }
}

/// The fly counts of a training job: its mix, or its cell's.
fn job_flies(job: &TrainingJob) -> Vec<usize> {
    if job.fly_mix.is_empty() {
        vec![job.scenario.flies()]
    } else {
        job.fly_mix.clone()
    }
}

/// The record folder of unit `id` in the run folder `out`.
pub fn unit_dir(out: &Path, id: &str) -> PathBuf {
    out.join(UNITS_DIR).join(id)
}

/// Whether a unit is done.
#[derive(Clone, Debug, PartialEq)]
pub enum UnitState {
    /// Its marker and every file it lists check out.
    Done {
        /// Seconds the unit took when it ran.
        seconds: f64,
    },
    /// No marker: never run, still running, or killed.
    Missing,
    /// A marker that does not check out: why.
    Invalid(String),
}

impl UnitState {
    /// Whether the unit is done.
    pub fn is_done(&self) -> bool {
        matches!(self, UnitState::Done { .. })
    }
}

/// A done marker.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Marker {
    id: String,
    kind: UnitKind,
    /// Seconds the unit took.
    seconds: f64,
    files: Vec<FileSum>,
}

/// One file a unit wrote.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSum {
    /// Relative to the run folder, with `/` between names.
    path: String,
    bytes: u64,
    sha256: String,
}

fn sha256(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// An evaluation unit's outcome.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EvalOutcome {
    result: CellResult,
    episodes: Vec<EpisodeResult>,
}

/// A training unit's outcome.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrainOutcome {
    /// Whether the unit found the training done in its folder (after a
    /// worker was killed between the training and its marker).
    reused: bool,
}

/// What a run of units reports as it goes; nothing by default.
pub trait UnitProgress: Sync {
    /// A unit starts.
    fn started(&self, _unit: &Unit) {}
    /// A unit finished (or was found done by another worker meanwhile).
    fn finished(&self, _unit: &Unit, _seconds: f64) {}
    /// A training unit finished an update.
    fn training_point(&self, _unit: &Unit, _point: &CurvePoint) {}
    /// Some evaluations wait for trainings that other workers run.
    fn waiting(&self, _units: usize) {}
}

impl UnitProgress for crate::Silent {}

/// What [`run_units`] did with the units it was given.
#[derive(Clone, Debug, Default)]
pub struct ShardReport {
    /// Units run now, with their seconds.
    pub ran: Vec<(String, f64)>,
    /// Units that were done already.
    pub found_done: Vec<String>,
    /// Units whose dependencies are not done (run by other workers).
    pub waiting: Vec<String>,
    /// Units that failed, with why.
    pub failed: Vec<(String, String)>,
}

impl ShardReport {
    /// Whether every unit given is done.
    pub fn complete(&self) -> bool {
        self.waiting.is_empty() && self.failed.is_empty()
    }
}

/// Checks that `out` holds `experiment`'s configuration, writing it if the
/// folder has none yet, and marks the folder incomplete until a merge.
pub fn prepare_folder(experiment: &Experiment) -> Result<(), UnitsError> {
    let out = &experiment.config.out;
    fs::create_dir_all(out.join(UNITS_DIR)).map_err(io(out))?;
    // Workers that start together take turns at the folder's own files.
    let _lock = hold(&out.join(UNITS_DIR).join(crate::LOCK_FILE))?;
    let path = out.join("config.toml");
    let text = experiment.config.to_toml();
    // The same configuration, wherever each worker was told the folder is
    // and however many threads it was given (results do not depend on them).
    let same = |existing: &str| {
        ExperimentConfig::from_toml(existing).is_ok_and(|mut saved| {
            saved.out.clone_from(out);
            saved.threads = experiment.config.threads;
            saved.to_toml() == text
        })
    };
    match fs::read_to_string(&path) {
        Ok(existing) if same(&existing) => {}
        Ok(_) => return Err(UnitsError::OtherConfiguration { dir: out.clone() }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            crate::output::write_atomic(&path, text.as_bytes()).map_err(io(&path))?;
        }
        Err(e) => return Err(io(&path)(e)),
    }
    crate::lock::mark_incomplete(
        out,
        "a run in units (`--shard`) that no merge has completed",
    )
    .map_err(io(out))
}

/// Runs the units `selected` (indices into `plan`) of `experiment` into its
/// run folder: trainings first, side by side on the configured threads,
/// longest first; then the evaluations and optima whose dependencies are
/// done, waiting up to `wait` for trainings that other workers run. A unit
/// that is done is skipped; one whose marker does not check out is redone.
/// A failing unit does not stop the others: it is reported.
pub fn run_units(
    experiment: &Experiment,
    plan: &Plan,
    selected: &[usize],
    wait: Duration,
    progress: &dyn UnitProgress,
) -> Result<ShardReport, UnitsError> {
    prepare_folder(experiment)?;
    let out = &experiment.config.out;
    let pool = crate::runner::pool(experiment.config.threads)?;
    let report = Mutex::new(ShardReport::default());
    let record = |unit: usize, outcome: Result<Option<f64>, UnitsError>| {
        let id = plan.units[unit].id.clone();
        let mut report = report.lock().expect("no worker panics holding it");
        match outcome {
            Ok(Some(seconds)) => {
                progress.finished(&plan.units[unit], seconds);
                report.ran.push((id, seconds));
            }
            Ok(None) => report.found_done.push(id),
            Err(e) => report.failed.push((id, e.to_string())),
        }
    };
    // Trainings, longest first, one per worker thread.
    let rank = |u: &usize| plan.longest.iter().position(|l| l == u);
    let mut trainings: Vec<usize> = selected
        .iter()
        .copied()
        .filter(|&u| plan.units[u].kind == UnitKind::Train)
        .collect();
    trainings.sort_by_key(rank);
    let next = AtomicUsize::new(0);
    pool.broadcast(|_| {
        while let Some(&unit) = trainings.get(next.fetch_add(1, Ordering::Relaxed)) {
            record(unit, run_training(experiment, plan, unit, progress));
        }
    });
    // Evaluations and optima, once what they evaluate is trained.
    let rest: Vec<usize> = selected
        .iter()
        .copied()
        .filter(|&u| plan.units[u].kind != UnitKind::Train)
        .collect();
    let deadline = Instant::now() + wait;
    let (ready_units, waiting) = loop {
        // Each training's files are checked once per pass, not once per
        // evaluation of its models.
        let mut trained: HashMap<usize, bool> = HashMap::new();
        let (ready_units, waiting): (Vec<usize>, Vec<usize>) =
            rest.iter().copied().partition(|&u| {
                plan.units[u].depends_on.iter().all(|d| {
                    let d = plan.position(d).expect("dependencies are in the plan");
                    *trained
                        .entry(d)
                        .or_insert_with(|| plan.state(out, d).is_done())
                })
            });
        if waiting.is_empty() || Instant::now() >= deadline {
            break (ready_units, waiting);
        }
        progress.waiting(waiting.len());
        std::thread::sleep(Duration::from_secs(2).min(wait));
    };
    report
        .lock()
        .expect("no worker panics holding it")
        .waiting
        .extend(waiting.iter().map(|&u| plan.units[u].id.clone()));
    let evaluated = experiment_with_models(experiment, plan, &ready_units)?;
    let label = rules_label(experiment);
    let silent = crate::Silent;
    pool.install(|| {
        ready_units.par_iter().for_each(|&unit| {
            record(
                unit,
                run_evaluation(&evaluated, plan, unit, &label, &silent, progress),
            );
        });
    });
    Ok(report.into_inner().expect("no worker panics holding it"))
}

/// Holds unit `id`'s folder lock: blocks while another worker holds it.
fn lock_unit(out: &Path, id: &str) -> Result<fs::File, UnitsError> {
    let dir = unit_dir(out, id);
    fs::create_dir_all(&dir).map_err(io(&dir))?;
    let file = hold(&dir.join(crate::LOCK_FILE))?;
    // What a killed worker left half-written.
    crate::lock::remove_partial(&dir).map_err(io(&dir))?;
    Ok(file)
}

/// Holds the lock file `path`, blocking while another process holds it; the
/// kernel releases it when the file is closed, however the process ends.
fn hold(path: &Path) -> Result<fs::File, UnitsError> {
    let mut file = fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(io(path))?;
    file.lock().map_err(io(path))?;
    file.set_len(0)
        .and_then(|()| writeln!(file, "{}", std::process::id()))
        .map_err(io(path))?;
    Ok(file)
}

/// Writes unit `unit`'s done marker over `files` (relative to `out`).
fn mark_done(out: &Path, unit: &Unit, files: &[PathBuf], seconds: f64) -> Result<(), UnitsError> {
    let mut sums = Vec::with_capacity(files.len());
    for file in files {
        let path = out.join(file);
        let bytes = fs::read(&path).map_err(io(&path))?;
        sums.push(FileSum {
            path: file
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect::<Vec<_>>()
                .join("/"),
            bytes: bytes.len() as u64,
            sha256: sha256(&bytes),
        });
    }
    let marker = Marker {
        id: unit.id.clone(),
        kind: unit.kind,
        seconds,
        files: sums,
    };
    pursuit_fault::point("unit-written-unmarked");
    let path = unit_dir(out, &unit.id).join(DONE_FILE);
    let text = serde_json::to_string_pretty(&marker).expect("markers serialise");
    crate::output::write_atomic(&path, text.as_bytes()).map_err(io(&path))
}

/// Every file below `dir`, relative to `base`, sorted.
fn files_below(base: &Path, dir: &Path) -> Result<Vec<PathBuf>, UnitsError> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(folder) = stack.pop() {
        for entry in fs::read_dir(&folder).map_err(io(&folder))? {
            let entry = entry.map_err(io(&folder))?;
            let path = entry.path();
            if entry.file_type().map_err(io(&path))?.is_dir() {
                stack.push(path);
            } else {
                out.push(path.strip_prefix(base).expect("below the base").to_owned());
            }
        }
    }
    out.sort();
    Ok(out)
}

fn relative_outcome(id: &str) -> PathBuf {
    Path::new(UNITS_DIR).join(id).join(OUTCOME_FILE)
}

fn write_outcome(out: &Path, id: &str, value: &impl Serialize) -> Result<PathBuf, UnitsError> {
    let relative = relative_outcome(id);
    let path = out.join(&relative);
    let text = serde_json::to_string(value).expect("outcomes serialise");
    crate::output::write_atomic(&path, text.as_bytes()).map_err(io(&path))?;
    Ok(relative)
}

/// Runs one training unit; `None` when it was done.
fn run_training(
    experiment: &Experiment,
    plan: &Plan,
    unit: usize,
    progress: &dyn UnitProgress,
) -> Result<Option<f64>, UnitsError> {
    let out = &experiment.config.out;
    let description = &plan.units[unit];
    let _lock = lock_unit(out, &description.id)?;
    let dir = plan.training_dir(out, unit).expect("a training unit");
    match plan.state(out, unit) {
        UnitState::Done { .. } => return Ok(None),
        UnitState::Invalid(_) => {
            // Whatever is there is suspect: train again from nothing.
            if dir.exists() {
                fs::remove_dir_all(&dir).map_err(io(&dir))?;
            }
        }
        UnitState::Missing => {}
    }
    progress.started(description);
    let start = Instant::now();
    let Work::Train(j) = plan.work[unit] else {
        unreachable!("a training unit")
    };
    let job = &plan.jobs[j];
    let trained = train_cell(&dir, &plan.specs[j], &mut |p| {
        progress.training_point(description, p)
    })
    .map_err(|source| job.error(source))?;
    let mut files = files_below(out, &dir)?;
    files.push(write_outcome(
        out,
        &description.id,
        &TrainOutcome {
            reused: trained.reused,
        },
    )?);
    let seconds = start.elapsed().as_secs_f64();
    mark_done(out, description, &files, seconds)?;
    Ok(Some(seconds))
}

/// The training of a done training unit, loaded from its folder.
fn load_training(
    experiment: &Experiment,
    plan: &Plan,
    unit: usize,
) -> Result<CellTraining, UnitsError> {
    let out = &experiment.config.out;
    let Work::Train(j) = plan.work[unit] else {
        unreachable!("a training unit")
    };
    let job = &plan.jobs[j];
    let dir = plan.training_dir(out, unit).expect("a training unit");
    let id = &plan.units[unit].id;
    let mut trained = load_cell(&dir, &plan.specs[j])
        .map_err(|source| job.error(source))?
        .ok_or_else(|| UnitsError::Outcome {
            id: id.clone(),
            why: format!("{} does not hold its training", dir.display()),
        })?;
    let outcome: TrainOutcome = read_outcome(out, id)?;
    trained.reused = outcome.reused;
    Ok(job.finished(dir, trained))
}

fn read_outcome<T: for<'de> Deserialize<'de>>(out: &Path, id: &str) -> Result<T, UnitsError> {
    let path = out.join(relative_outcome(id));
    let text = fs::read_to_string(&path).map_err(io(&path))?;
    serde_json::from_str(&text).map_err(|e| UnitsError::Outcome {
        id: id.to_owned(),
        why: format!("{}: {e}", path.display()),
    })
}

/// A copy of `experiment` whose learned runs serve what `units` evaluate:
/// their dependencies' models, loaded from the run folder.
fn experiment_with_models(
    experiment: &Experiment,
    plan: &Plan,
    units: &[usize],
) -> Result<Experiment, UnitsError> {
    let mut needed: BTreeSet<usize> = BTreeSet::new();
    for &u in units {
        for d in &plan.units[u].depends_on {
            needed.insert(plan.position(d).expect("dependencies are in the plan"));
        }
    }
    let trainings = needed
        .into_iter()
        .map(|t| load_training(experiment, plan, t))
        .collect::<Result<Vec<_>, _>>()?;
    let mut copy = experiment.config.validate()?;
    let learned = learned_methods(&copy.config);
    install_trainings(&mut copy, &learned, trainings);
    Ok(copy)
}

/// Runs one evaluation or optimum unit; `None` when it was done.
fn run_evaluation(
    experiment: &Experiment,
    plan: &Plan,
    unit: usize,
    label: &str,
    cell_progress: &dyn Progress,
    progress: &dyn UnitProgress,
) -> Result<Option<f64>, UnitsError> {
    let out = &experiment.config.out;
    let description = &plan.units[unit];
    let _lock = lock_unit(out, &description.id)?;
    if plan.state(out, unit).is_done() {
        return Ok(None);
    }
    progress.started(description);
    let start = Instant::now();
    let file = match plan.work[unit] {
        Work::Eval { run, scenario } => {
            let cell = evaluate_cell(
                experiment,
                run,
                experiment.scenarios[scenario],
                label,
                cell_progress,
            )
            .map_err(|e| UnitsError::Learners(e.into()))?;
            write_outcome(
                out,
                &description.id,
                &EvalOutcome {
                    result: cell.result,
                    episodes: cell.episodes,
                },
            )?
        }
        Work::Exact { scenario } => {
            let optimum = solve_optimum(experiment, &experiment.scenarios[scenario])?;
            write_outcome(out, &description.id, &optimum)?
        }
        Work::Train(_) => unreachable!("not an evaluation"),
    };
    let seconds = start.elapsed().as_secs_f64();
    mark_done(out, description, &[file], seconds)?;
    Ok(Some(seconds))
}

/// Everything the run folder's units computed, as [`RunResults`] (and
/// `experiment`'s trainings and learned methods, for the report and the
/// replays): what [`train_and_run`](crate::train_and_run) would have
/// returned. Fails, naming them, if any unit of the plan is not done.
pub fn collect_units(experiment: &mut Experiment, plan: &Plan) -> Result<RunResults, UnitsError> {
    let out = experiment.config.out.clone();
    let missing = plan.not_done(&out);
    if !missing.is_empty() {
        return Err(UnitsError::NotDone {
            missing,
            total: plan.units.len(),
        });
    }
    let trainings = (0..plan.units.len())
        .filter(|&u| plan.units[u].kind == UnitKind::Train)
        .map(|u| load_training(experiment, plan, u))
        .collect::<Result<Vec<_>, _>>()?;
    let learned = learned_methods(&experiment.config);
    install_trainings(experiment, &learned, trainings);
    let mut cells = Vec::new();
    let mut optima = Vec::new();
    for (unit, description) in plan.units.iter().enumerate() {
        match plan.work[unit] {
            Work::Train(_) => {}
            Work::Eval { run, scenario } => {
                let outcome: EvalOutcome = read_outcome(&out, &description.id)?;
                cells.push(CellOutcome {
                    method: run,
                    seed: experiment.methods[run].seed,
                    scenario: experiment.scenarios[scenario],
                    episodes: outcome.episodes,
                    result: outcome.result,
                });
            }
            Work::Exact { .. } => optima.push(read_outcome::<Optimum>(&out, &description.id)?),
        }
    }
    Ok(RunResults {
        methods: method_names(experiment),
        cells,
        optima,
    })
}

/// The seconds each done unit of `out` took, by unit index (`None`: not done).
pub fn unit_seconds(plan: &Plan, out: &Path) -> Vec<Option<f64>> {
    (0..plan.units.len())
        .map(|u| match plan.state(out, u) {
            UnitState::Done { seconds } => Some(seconds),
            _ => None,
        })
        .collect()
}
