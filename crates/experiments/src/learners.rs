//! Learned methods inside the experiment grid: which method names learn,
//! and the step that trains (or loads) their models before evaluation.
//!
//! Every learned method is trained once per training seed (`[training]
//! seeds`), and each seed's models are one more entry of the evaluation, so
//! the report can give seed-level statistics. Models of a run live in
//! `<out>/models/<method>/seed-<s>/<N>x<M>/`, one training folder per cell or
//! spider count (see [`crate::training`]); a folder that already holds its
//! training is loaded, not trained again, so an interrupted run resumes.
//! `[training] models = DIR` loads models from another folder instead (an
//! earlier run folder, or any folder with `<method>/` subfolders of model
//! folders, with or without `seed-<s>/` levels).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use pursuit_env::{Policy, Scenario};
use pursuit_learn::mappo::{Architecture, Sampling};
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, Experiment, ExperimentConfig, MethodRun};
use crate::learned::{Checkpoint, LearnedMethod, Learner};
use crate::method::{Method, MethodError, MethodParams};
use crate::training::{LearnerConfig, TrainError, TrainProgress, TrainSpec, Trained, train_cell};

/// The method names that learn.
pub const LEARNED: [&str; 2] = ["mappo", "dqn"];

/// Which models a learned method trains for the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// One model per cell, trained on that cell (the paper's reading).
    PerCell,
    /// One model per spider count, trained on a mix of the grid's fly
    /// counts (one count per training environment) and serving them all,
    /// which SPEC section 5's variable-object representation allows; the
    /// default (docs/DECISIONS.md says why).
    PerSpiderCount,
    /// One MAPPO model for the whole grid, under the set architecture
    /// (`[params.mappo] architecture = "set"`), trained on a mix of every
    /// spider and fly count of the grid and serving every cell; a learner
    /// without such an architecture (DQN) trains per spider count.
    OneModel,
}

impl Layout {
    /// The layout `learner` trains under when the grid asks for `self`:
    /// `OneModel` is MAPPO's (its set architecture), and every other learner
    /// trains per spider count under it.
    pub fn for_learner(self, learner: Learner) -> Layout {
        match (self, learner) {
            (Layout::OneModel, Learner::Mappo) => Layout::OneModel,
            (Layout::OneModel, _) => Layout::PerSpiderCount,
            (layout, _) => layout,
        }
    }
}

/// How learned methods get their models (`[training]`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingConfig {
    /// Which models to train.
    pub layout: Layout,
    /// Training seeds: every learned method is trained (and evaluated) once
    /// per seed, in the configured layout.
    pub seeds: Vec<u64>,
    /// Load models from this folder instead of training: a run folder
    /// (its `models/`) or a folder with one subfolder per learned method.
    pub models: Option<PathBuf>,
    /// Whether learned policies act greedily or sample.
    pub sampling: Sampling,
    /// Which model of each training is evaluated: the best by the
    /// early-stopping criterion (the default) or the last.
    pub checkpoint: Checkpoint,
}

impl Default for TrainingConfig {
    fn default() -> Self {
        TrainingConfig {
            layout: Layout::PerSpiderCount,
            seeds: vec![1, 2, 3, 4, 5],
            models: None,
            sampling: Sampling::Greedy,
            checkpoint: Checkpoint::Best,
        }
    }
}

impl TrainingConfig {
    /// Checks the seeds: at least one, none twice.
    pub fn check(&self) -> Result<(), ConfigError> {
        let invalid = |why: String| ConfigError::Invalid {
            key: "training.seeds",
            why,
        };
        if self.seeds.is_empty() {
            return Err(invalid(
                "the list is empty: give at least one training seed".into(),
            ));
        }
        if let Some((i, seed)) = self
            .seeds
            .iter()
            .enumerate()
            .find(|(i, s)| self.seeds[..*i].contains(s))
        {
            return Err(invalid(format!(
                "seed {seed} is listed twice (position {i})"
            )));
        }
        Ok(())
    }
}

/// A learned method before its models exist: refuses every scenario.
pub(crate) struct Untrained {
    pub(crate) name: String,
}

impl Method for Untrained {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn policy(&self, scenario: &Scenario) -> Result<Box<dyn Policy + Send>, MethodError> {
        Err(MethodError::Unsupported {
            method: self.name.clone(),
            spiders: scenario.spiders(),
            flies: scenario.flies(),
            why: "its models are not trained yet (call `train_learned` before `run`)".into(),
        })
    }
}

/// One training in an experiment: a cell's, or a spider count's, with one seed.
#[derive(Clone, Debug)]
pub struct CellTraining {
    /// The learned method.
    pub method: String,
    /// The training seed.
    pub seed: u64,
    /// The training scenario (per spider count: the largest fly count).
    pub scenario: Scenario,
    /// The fly counts trained on, one per training environment in turn
    /// (just the scenario's under `per-cell`).
    pub fly_mix: Vec<usize>,
    /// The spider counts trained on (`one-model`); empty: the scenario's.
    pub spider_mix: Vec<usize>,
    /// Its training folder.
    pub dir: PathBuf,
    /// The training (loaded if it was already done).
    pub trained: Trained,
}

/// Why learned methods could not get their models.
#[derive(Debug, thiserror::Error)]
pub enum LearnersError {
    /// A training failed.
    #[error("training {method} on {spiders} spiders × {flies} flies: {source}")]
    Train {
        /// The method.
        method: String,
        /// Spiders of the cell.
        spiders: usize,
        /// Flies of the cell.
        flies: usize,
        /// The cause.
        source: TrainError,
    },
    /// Models could not be loaded, or the configuration is unusable.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Loaded models cannot serve the grid.
    #[error(transparent)]
    Method(#[from] MethodError),
}

/// The folder of a training of `method` with `seed` in a run folder:
/// `models/<method>/seed-<seed>/` and then `<N>x<M>` per cell,
/// `<N>x<first>-<last>` for a fly mix, `<first>-<last>x<first>-<last>`
/// for a spider mix too.
pub fn cell_dir(
    out: &Path,
    method: &str,
    seed: u64,
    scenario: &Scenario,
    fly_mix: &[usize],
    spider_mix: &[usize],
) -> PathBuf {
    let range = |mix: &[usize], own: usize| match mix {
        [] | [_] => own.to_string(),
        [first, .., last] => format!("{first}-{last}"),
    };
    let flies = range(fly_mix, scenario.flies());
    let spiders = range(spider_mix, scenario.spiders());
    seed_dir(&out.join("models").join(method), seed).join(format!("{spiders}x{flies}"))
}

/// The folder of one training seed's models below a method's folder.
pub fn seed_dir(method_dir: &Path, seed: u64) -> PathBuf {
    method_dir.join(format!("seed-{seed}"))
}

/// One training the grid needs.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingJob {
    /// The learned method.
    pub method: String,
    /// The training seed.
    pub seed: u64,
    /// The training scenario (per spider count: the largest fly count).
    pub scenario: Scenario,
    /// The fly counts trained on (just the scenario's under `per-cell`).
    pub fly_mix: Vec<usize>,
    /// The spider counts trained on (`one-model`); empty: the scenario's.
    pub spider_mix: Vec<usize>,
}

impl TrainingJob {
    /// What the job trains, from the experiment's learner parameters.
    pub(crate) fn spec(&self, params: &MethodParams) -> Result<TrainSpec, ConfigError> {
        let learner = Learner::from_name(&self.method).expect("a learned method's name");
        Ok(TrainSpec {
            learner: learner_config(learner, params, &self.fly_mix, &self.spider_mix)?,
            scenario: self.scenario,
            seed: self.seed,
        })
    }

    /// The job's training folder in the run folder `out` (see [`cell_dir`]).
    pub fn dir(&self, out: &Path) -> PathBuf {
        cell_dir(
            out,
            &self.method,
            self.seed,
            &self.scenario,
            &self.fly_mix,
            &self.spider_mix,
        )
    }

    /// Whether the job's model is the one that serves `scenario` under
    /// `layout` (the layout the experiment gives all learners; see
    /// [`Layout::for_learner`]).
    pub(crate) fn serves(&self, layout: Layout, scenario: &Scenario) -> bool {
        let learner = Learner::from_name(&self.method).expect("a learned method's name");
        match layout.for_learner(learner) {
            Layout::PerCell => self.scenario == *scenario,
            Layout::PerSpiderCount => self.scenario.spiders() == scenario.spiders(),
            Layout::OneModel => self.spider_mix.contains(&scenario.spiders()),
        }
    }

    /// A failure of the job's training, naming the job.
    pub(crate) fn error(&self, source: TrainError) -> LearnersError {
        LearnersError::Train {
            method: self.method.clone(),
            spiders: self.scenario.spiders(),
            flies: self.scenario.flies(),
            source,
        }
    }

    /// The job's training, done into `dir`.
    pub(crate) fn finished(&self, dir: PathBuf, trained: Trained) -> CellTraining {
        CellTraining {
            method: self.method.clone(),
            seed: self.seed,
            scenario: self.scenario,
            fly_mix: self.fly_mix.clone(),
            spider_mix: self.spider_mix.clone(),
            dir,
            trained,
        }
    }
}

/// Trains every learned method on every cell of `experiment` (cells side by
/// side on the configured threads; finished cells are loaded), or loads
/// them from `[training] models`, and puts the methods in place for
/// [`run`](crate::run). Returns the trainings in order (also kept in
/// `experiment.trainings` for the report), empty when loading.
pub fn train_learned(
    experiment: &mut Experiment,
    progress: &dyn TrainProgress,
) -> Result<Vec<CellTraining>, LearnersError> {
    let config = experiment.config.clone();
    let learned = learned_methods(&config);
    if learned.is_empty() {
        return Ok(Vec::new());
    }
    if let Some(models) = &config.training.models {
        // The models of an interrupted run are not served, unless they are
        // this run's own folder (evaluating again what it trained).
        let own = |a: &std::path::Path, b: &std::path::Path| {
            a.canonicalize()
                .ok()
                .is_some_and(|a| b.canonicalize().ok() == Some(a))
        };
        if models.join(crate::INCOMPLETE_FILE).is_file() && !own(models, &config.out) {
            return Err(MethodError::Other(format!(
                "{} is incomplete (it holds {}): the run writing it is still going or was \
                 interrupted, and its models are not served; run it again to complete it",
                models.display(),
                crate::INCOMPLETE_FILE
            ))
            .into());
        }
        for name in learned {
            let learner = Learner::from_name(&name).expect("a learned method's name");
            let mut runs = Vec::new();
            for (seed, folder) in seed_folders(models, learner, &config.training.seeds)? {
                let method = LearnedMethod::load_at(
                    &name,
                    learner,
                    std::slice::from_ref(&folder),
                    config.training.sampling,
                    config.training.checkpoint,
                )?;
                for scenario in &experiment.scenarios {
                    method.policy(scenario)?;
                }
                runs.push(MethodRun {
                    method: Box::new(method),
                    seed,
                });
            }
            replace_runs(experiment, &name, runs);
        }
        return Ok(Vec::new());
    }
    let pool = crate::runner::pool(experiment.config.threads)?;
    let trainings = train_models(experiment, &pool, progress, &|_, _| {}, Backfill::NONE)?;
    install_trainings(experiment, &learned, trainings.clone());
    Ok(trainings)
}

/// The configured methods that are learned, in configuration order.
pub(crate) fn learned_methods(config: &ExperimentConfig) -> Vec<String> {
    config
        .methods
        .iter()
        .filter(|m| LEARNED.contains(&m.as_str()))
        .cloned()
        .collect()
}

/// Puts the learned methods' trained models in place of their runs: one
/// run per configured seed, each where `validate` put that seed's untrained
/// run, so every run keeps its index in `experiment.methods`.
pub(crate) fn install_trainings(
    experiment: &mut Experiment,
    learned: &[String],
    trainings: Vec<CellTraining>,
) {
    let config = experiment.config.clone();
    for name in learned {
        let runs = config
            .training
            .seeds
            .iter()
            .map(|&seed| {
                let own = trainings
                    .iter()
                    .filter(|t| t.method == *name && t.seed == seed);
                learned_run(&config, name, seed, own)
            })
            .collect();
        replace_runs(experiment, name, runs);
    }
    experiment.trainings = trainings;
}

/// The run of learned method `name` with training seed `seed` that
/// `trainings` (that method's, with that seed) serve: the model of each
/// that the configured checkpoint picks.
pub(crate) fn learned_run<'a>(
    config: &ExperimentConfig,
    name: &str,
    seed: u64,
    trainings: impl IntoIterator<Item = &'a CellTraining>,
) -> MethodRun {
    let models = trainings
        .into_iter()
        .map(|t| {
            let model = match config.training.checkpoint {
                Checkpoint::Best => &t.trained.model,
                Checkpoint::Last => &t.trained.last,
            };
            (t.dir.clone(), model.clone())
        })
        .collect();
    let method = LearnedMethod::from_models(name, models, config.training.sampling);
    MethodRun::learned(Box::new(method), seed)
}

/// Work for the trainings' workers once no training is left to take:
/// `run(k)` for `k` in `0..jobs`, each by the first worker free. Jobs taken
/// this way share the trainings' cores instead of running beside them on
/// cores of their own, which would put more threads than cores to work.
#[derive(Clone, Copy)]
pub(crate) struct Backfill<'a> {
    /// How many jobs.
    pub(crate) jobs: usize,
    /// Does job `k`.
    pub(crate) run: &'a (dyn Fn(usize) + Sync),
}

impl Backfill<'static> {
    /// No work after the trainings.
    pub(crate) const NONE: Backfill<'static> = Backfill {
        jobs: 0,
        run: &|_| {},
    };
}

/// Trains every learned method's models of `experiment` (see
/// [`train_learned`]), reading the experiment only. The jobs run on `pool`,
/// longest first (more spiders first, DQN before
/// MAPPO), each worker taking the next job as soon as it is free, so that
/// no core idles while long trainings remain (greedy longest-processing-time
/// scheduling). The order changes no result: a training depends only on its
/// own configuration and seed. The trainings are returned in job order.
/// `after` runs on the worker that did a job, as soon as it is done (or
/// loaded), with the job and its training. Once every training has been
/// taken, the workers take `backfill`'s jobs the same way (see [`Backfill`]);
/// after a failed training they take none.
pub(crate) fn train_models(
    experiment: &Experiment,
    pool: &rayon::ThreadPool,
    progress: &dyn TrainProgress,
    after: &(dyn Fn(&TrainingJob, &CellTraining) + Sync),
    backfill: Backfill<'_>,
) -> Result<Vec<CellTraining>, LearnersError> {
    let config = &experiment.config;
    let jobs = training_jobs(experiment)?;
    let order = longest_first(&jobs);
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<Result<CellTraining, LearnersError>>>> =
        jobs.iter().map(|_| Mutex::new(None)).collect();
    let train_one = |index: usize| -> Result<CellTraining, LearnersError> {
        let job = &jobs[index];
        let dir = job.dir(&config.out);
        let spec = job.spec(&config.params)?;
        let trained = train_cell(&dir, &spec, &mut |p| progress.point(index, p))
            .map_err(|source| job.error(source))?;
        progress.trained(index, &trained);
        let training = job.finished(dir, trained);
        after(job, &training);
        Ok(training)
    };
    let total = order.len() + backfill.jobs;
    pool.broadcast(|_| {
        loop {
            let taken = next.fetch_add(1, Ordering::Relaxed);
            if taken >= total {
                break;
            }
            let Some(&index) = order.get(taken) else {
                (backfill.run)(taken - order.len());
                continue;
            };
            let outcome = train_one(index);
            let failed = outcome.is_err();
            *slots[index].lock().expect("no worker panics holding it") = Some(outcome);
            if failed {
                // The other workers finish their current job and take no new one.
                next.store(total, Ordering::Relaxed);
            }
        }
    });
    let mut trainings = Vec::with_capacity(jobs.len());
    // A job skipped after another failed has no outcome; the failure is returned.
    for outcome in slots
        .into_iter()
        .filter_map(|slot| slot.into_inner().expect("no worker panics holding it"))
    {
        trainings.push(outcome?);
    }
    Ok(trainings)
}

/// Job indices from the longest expected training to the shortest: more
/// spiders first, then DQN (slower per step than MAPPO here), then job order.
pub(crate) fn longest_first(jobs: &[TrainingJob]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&i| {
        let job = &jobs[i];
        (
            std::cmp::Reverse(job.scenario.spiders()),
            job.method != "dqn",
            i,
        )
    });
    order
}

/// Puts `runs` in place of every run of the method `name`, where its first was.
fn replace_runs(experiment: &mut Experiment, name: &str, runs: Vec<MethodRun>) {
    let first = experiment
        .methods
        .iter()
        .position(|r| r.name() == name)
        .expect("the method is in the experiment");
    experiment.methods.retain(|r| r.name() != name);
    experiment.methods.splice(first..first, runs);
}

/// The folders to load each seed's models of `learner` from, below
/// `models`: `seed-<s>/` for every configured seed when the method's folder
/// has such subfolders (a run folder of this workspace), else the whole
/// folder as the models of one unknown seed.
fn seed_folders(
    models: &Path,
    learner: Learner,
    seeds: &[u64],
) -> Result<Vec<(Option<u64>, PathBuf)>, LearnersError> {
    let root = [
        models.join("models").join(learner.name()),
        models.join(learner.name()),
    ]
    .into_iter()
    .find(|dir| dir.is_dir());
    if let Some(root) = root {
        let seeded: Vec<(Option<u64>, PathBuf)> = seeds
            .iter()
            .map(|&seed| (Some(seed), seed_dir(&root, seed)))
            .collect();
        if seeded.iter().any(|(_, dir)| dir.is_dir()) {
            if let Some((seed, dir)) = seeded.iter().find(|(_, dir)| !dir.is_dir()) {
                return Err(LearnersError::Config(ConfigError::Invalid {
                    key: "training.models",
                    why: format!(
                        "{} has models of some training seeds but not of seed {} ({} is missing)",
                        root.display(),
                        seed.expect("seeded"),
                        dir.display()
                    ),
                }));
            }
            return Ok(seeded);
        }
    }
    Ok(vec![(None, models.to_owned())])
}

/// Every training the grid needs: per learned method and training seed, a
/// cell's or a spider count's, in configuration order.
pub fn training_jobs(experiment: &Experiment) -> Result<Vec<TrainingJob>, ConfigError> {
    let config = &experiment.config;
    let most = config.flies.iter().copied().max().unwrap_or(1);
    // A mix's scenario: `n` spiders and the most flies of the grid.
    let mixed = |n: usize| {
        Scenario::new(experiment.rules, n, most).map_err(|source| ConfigError::Env {
            key: "flies",
            source,
        })
    };
    let mut jobs = Vec::new();
    for (method, learner) in config
        .methods
        .iter()
        .filter_map(|m| Some((m, Learner::from_name(m)?)))
    {
        for &seed in &config.training.seeds {
            let job =
                |scenario: Scenario, fly_mix: Vec<usize>, spider_mix: Vec<usize>| TrainingJob {
                    method: method.clone(),
                    seed,
                    scenario,
                    fly_mix,
                    spider_mix,
                };
            match config.training.layout.for_learner(learner) {
                Layout::PerCell => {
                    for &scenario in &experiment.scenarios {
                        jobs.push(job(scenario, vec![scenario.flies()], Vec::new()));
                    }
                }
                Layout::PerSpiderCount => {
                    for &n in &config.spiders {
                        jobs.push(job(mixed(n)?, config.flies.clone(), Vec::new()));
                    }
                }
                Layout::OneModel => {
                    let spiders = config.spiders.iter().copied().max().unwrap_or(1);
                    jobs.push(job(
                        mixed(spiders)?,
                        config.flies.clone(),
                        config.spiders.clone(),
                    ));
                }
            }
        }
    }
    Ok(jobs)
}

/// The checked configuration of `learner` from `params`, training on
/// `fly_mix` when it holds more than one count, and on `spider_mix` when
/// it is not empty (MAPPO's set architecture only).
pub(crate) fn learner_config(
    learner: Learner,
    params: &MethodParams,
    fly_mix: &[usize],
    spider_mix: &[usize],
) -> Result<LearnerConfig, ConfigError> {
    let mix = if fly_mix.len() > 1 {
        fly_mix.to_vec()
    } else {
        Vec::new()
    };
    match learner {
        Learner::Mappo => {
            let mut config = params.mappo.clone();
            config.fly_mix = mix;
            if !spider_mix.is_empty() {
                if config.architecture != Architecture::Set {
                    return Err(ConfigError::Invalid {
                        key: "params.mappo",
                        why: "`[training] layout = \"one-model\"` needs `architecture = \"set\"` \
                              (the slots architecture serves one spider count; see \
                              configs/mappo-set.toml)"
                            .into(),
                    });
                }
                config.spider_mix = spider_mix.to_vec();
            }
            config
                .check()
                .map(LearnerConfig::Mappo)
                .map_err(|e| ConfigError::Invalid {
                    key: "params.mappo",
                    why: e.to_string(),
                })
        }
        Learner::Dqn => {
            let mut config = params.dqn.clone();
            config.fly_mix = mix;
            config
                .check()
                .map(LearnerConfig::Dqn)
                .map_err(|e| ConfigError::Invalid {
                    key: "params.dqn",
                    why: e.to_string(),
                })
        }
    }
}
