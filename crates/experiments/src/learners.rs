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
use pursuit_learn::mappo::{MappoModel, Sampling};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, Experiment};
use crate::learned::MappoMethod;
use crate::method::{Method, MethodError};
use crate::training::{
    LearnerConfig, TrainError, TrainProgress, TrainSpec, Trained, TrainedModel, train_cell,
};

/// The method names that learn, in the order [`train_learned`] handles them.
pub const LEARNED: [&str; 1] = ["mappo"];

/// How learned methods get their models (`[training]`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingConfig {
    /// Training seed of every cell.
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

/// One cell's training in an experiment.
#[derive(Clone, Debug)]
pub struct CellTraining {
    /// The learned method.
    pub method: String,
    /// The cell.
    pub scenario: Scenario,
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

/// The folder of `method`'s models for `scenario` in a run folder.
pub fn cell_dir(out: &Path, method: &str, scenario: &Scenario) -> PathBuf {
    out.join("models")
        .join(method)
        .join(format!("{}x{}", scenario.spiders(), scenario.flies()))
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
            let dir = [models.join("models").join(name), models.join(name)]
                .into_iter()
                .find(|d| d.is_dir())
                .ok_or_else(|| {
                    MethodError::Other(format!(
                        "`training.models`: neither {0}/models/{name} nor {0}/{name} exists",
                        models.display()
                    ))
                })?;
            let method = MappoMethod::load(name, &[dir], config.training.sampling)?;
            for scenario in &experiment.scenarios {
                method.policy(scenario)?;
            }
            experiment.methods[i] = Box::new(method);
        }
        return Ok(Vec::new());
    }
    let mappo = config
        .params
        .mappo
        .clone()
        .check()
        .map_err(|e| ConfigError::Invalid {
            key: "params.mappo",
            why: e.to_string(),
        })?;
    let mut jobs: Vec<(String, Scenario)> = Vec::new();
    for &i in &learned {
        for &scenario in &experiment.scenarios {
            jobs.push((config.methods[i].clone(), scenario));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| ConfigError::Invalid {
            key: "threads",
            why: e.to_string(),
        })?;
    let trainings = pool.install(|| {
        jobs.par_iter()
            .enumerate()
            .map(|(index, (method, scenario))| {
                let dir = cell_dir(&config.out, method, scenario);
                let spec = TrainSpec {
                    learner: LearnerConfig::Mappo(mappo.clone()),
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
                    dir,
                    trained,
                })
            })
            .collect::<Result<Vec<_>, LearnersError>>()
    })?;
    for &i in &learned {
        let name = &config.methods[i];
        let models: Vec<(PathBuf, MappoModel)> = trainings
            .iter()
            .filter(|t| t.method == *name)
            .map(|t| {
                let TrainedModel::Mappo(model) = &t.trained.model;
                (t.dir.clone(), model.clone())
            })
            .collect();
        experiment.methods[i] = Box::new(MappoMethod::from_models(
            name,
            models,
            config.training.sampling,
        ));
    }
    experiment.trainings = trainings.clone();
    Ok(trainings)
}
