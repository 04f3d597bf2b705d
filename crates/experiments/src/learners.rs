//! Learned methods inside the experiment grid: which method names learn,
//! and the step that trains (or loads) their models before evaluation.
//!
//! Models of a run live in `<out>/models/<method>/<N>x<M>/`, one training
//! folder per cell (see [`crate::training`]); a cell whose folder already
//! holds its training is loaded, not trained again, so an interrupted run
//! resumes. `[training] models = DIR` loads models from another folder
//! instead (an earlier run folder, or any folder with `<method>/`
//! subfolders of model folders).

use std::path::{Path, PathBuf};

use pursuit_env::{Policy, Scenario};
use pursuit_learn::mappo::Sampling;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, Experiment};
use crate::learned::{LearnedMethod, Learner};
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
}

/// How learned methods get their models (`[training]`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingConfig {
    /// Which models to train.
    pub layout: Layout,
    /// Training seed of every model.
    pub seed: u64,
    /// Load models from this folder instead of training: a run folder
    /// (its `models/`) or a folder with one subfolder per learned method.
    pub models: Option<PathBuf>,
    /// Whether learned policies act greedily or sample.
    pub sampling: Sampling,
}

impl Default for TrainingConfig {
    fn default() -> Self {
        TrainingConfig {
            layout: Layout::PerSpiderCount,
            seed: 1,
            models: None,
            sampling: Sampling::Greedy,
        }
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

/// One training in an experiment: a cell's, or a spider count's.
#[derive(Clone, Debug)]
pub struct CellTraining {
    /// The learned method.
    pub method: String,
    /// The training scenario (per spider count: the largest fly count).
    pub scenario: Scenario,
    /// The fly counts trained on, one per training environment in turn
    /// (just the scenario's under `per-cell`).
    pub fly_mix: Vec<usize>,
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

/// The folder of a training of `method` in a run folder: `<N>x<M>` per
/// cell, `<N>x<first>-<last>` for a fly mix.
pub fn cell_dir(out: &Path, method: &str, scenario: &Scenario, fly_mix: &[usize]) -> PathBuf {
    let flies = match fly_mix {
        [] | [_] => scenario.flies().to_string(),
        [first, .., last] => format!("{first}-{last}"),
    };
    out.join("models")
        .join(method)
        .join(format!("{}x{flies}", scenario.spiders()))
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
    let learned: Vec<usize> = (0..config.methods.len())
        .filter(|&i| LEARNED.contains(&config.methods[i].as_str()))
        .collect();
    if learned.is_empty() {
        return Ok(Vec::new());
    }
    if let Some(models) = &config.training.models {
        for &i in &learned {
            let name = &config.methods[i];
            let learner = Learner::from_name(name).expect("a learned method's name");
            let method = LearnedMethod::load(
                name,
                learner,
                std::slice::from_ref(models),
                config.training.sampling,
            )?;
            for scenario in &experiment.scenarios {
                method.policy(scenario)?;
            }
            experiment.methods[i] = Box::new(method);
        }
        return Ok(Vec::new());
    }
    let jobs = jobs(experiment, &learned)?;
    let pool = crate::runner::pool(config.threads)?;
    let trainings = pool.install(|| {
        jobs.par_iter()
            .enumerate()
            .map(|(index, (method, scenario, fly_mix))| {
                let dir = cell_dir(&config.out, method, scenario, fly_mix);
                let learner = Learner::from_name(method).expect("a learned method's name");
                let spec = TrainSpec {
                    learner: learner_config(learner, &config.params, fly_mix)?,
                    scenario: *scenario,
                    seed: config.training.seed,
                };
                let trained = train_cell(&dir, &spec, &mut |p| progress.point(index, p)).map_err(
                    |source| LearnersError::Train {
                        method: method.clone(),
                        spiders: scenario.spiders(),
                        flies: scenario.flies(),
                        source,
                    },
                )?;
                progress.trained(index, &trained);
                Ok(CellTraining {
                    method: method.clone(),
                    scenario: *scenario,
                    fly_mix: fly_mix.clone(),
                    dir,
                    trained,
                })
            })
            .collect::<Result<Vec<_>, LearnersError>>()
    })?;
    for &i in &learned {
        let name = &config.methods[i];
        let models = trainings
            .iter()
            .filter(|t| t.method == *name)
            .map(|t| (t.dir.clone(), t.trained.model.clone()))
            .collect();
        experiment.methods[i] = Box::new(LearnedMethod::from_models(
            name,
            models,
            config.training.sampling,
        ));
    }
    experiment.trainings = trainings.clone();
    Ok(trainings)
}

/// Every training the grid needs: per learned method, a cell's or a spider
/// count's, in configuration order.
fn jobs(
    experiment: &Experiment,
    learned: &[usize],
) -> Result<Vec<(String, Scenario, Vec<usize>)>, ConfigError> {
    let config = &experiment.config;
    let mut jobs = Vec::new();
    for &i in learned {
        let method = &config.methods[i];
        match config.training.layout {
            Layout::PerCell => {
                for &scenario in &experiment.scenarios {
                    jobs.push((method.clone(), scenario, vec![scenario.flies()]));
                }
            }
            Layout::PerSpiderCount => {
                let most = config.flies.iter().copied().max().unwrap_or(1);
                for &n in &config.spiders {
                    let scenario = Scenario::new(experiment.rules, n, most).map_err(|source| {
                        ConfigError::Env {
                            key: "flies",
                            source,
                        }
                    })?;
                    jobs.push((method.clone(), scenario, config.flies.clone()));
                }
            }
        }
    }
    Ok(jobs)
}

/// The checked configuration of `learner` from `params`, training on
/// `fly_mix` when it holds more than one count.
pub(crate) fn learner_config(
    learner: Learner,
    params: &MethodParams,
    fly_mix: &[usize],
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
