//! Learned methods: policies served by models that `pursuit-learn` trained,
//! loaded from model folders.

use std::path::{Path, PathBuf};

use pursuit_env::{Policy, Scenario};
use pursuit_learn::dqn::DqnModel;
use pursuit_learn::mappo::{self, Architecture, MappoModel, Sampling, SetModel};
use pursuit_learn::{LearnError, OtherRules};

use crate::method::{Method, MethodError};
use crate::training::{MODEL_DIR, TRAIN_FILE};

/// The file that marks a model folder.
const MODEL_MARKER: &str = "model.toml";

/// Which learner made a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Learner {
    /// MAPPO (`pursuit_learn::mappo`).
    Mappo,
    /// Independent DQN (`pursuit_learn::dqn`).
    Dqn,
}

impl Learner {
    /// Every learner.
    pub const ALL: [Learner; 2] = [Learner::Mappo, Learner::Dqn];

    /// The method name of the learner's policies.
    pub fn name(self) -> &'static str {
        match self {
            Learner::Mappo => "mappo",
            Learner::Dqn => "dqn",
        }
    }

    /// The learner of a method name.
    pub fn from_name(name: &str) -> Option<Learner> {
        Learner::ALL.into_iter().find(|l| l.name() == name)
    }
}

/// A trained model of either learner.
#[derive(Clone, Debug)]
pub enum LearnedModel {
    /// A MAPPO model.
    Mappo(MappoModel),
    /// A set-architecture MAPPO model: one model for any spider and fly
    /// count and any grid of its action set.
    MappoSet(Box<SetModel>),
    /// A DQN model.
    Dqn(DqnModel),
}

impl LearnedModel {
    /// Loads the model folder `dir`, made by `learner`.
    pub fn load(learner: Learner, dir: &Path) -> Result<LearnedModel, LearnError> {
        Ok(match learner {
            Learner::Mappo => match mappo::architecture_of(dir)? {
                Architecture::Slots => LearnedModel::Mappo(MappoModel::load(dir)?),
                Architecture::Set => LearnedModel::MappoSet(Box::new(SetModel::load(dir)?)),
            },
            Learner::Dqn => LearnedModel::Dqn(DqnModel::load(dir)?),
        })
    }

    /// Spiders and flies of the training scenario.
    pub fn trained_on(&self) -> (usize, usize) {
        match self {
            LearnedModel::Mappo(m) => (m.spec.spiders, m.spec.flies),
            LearnedModel::MappoSet(m) => (m.spec.spiders, m.spec.flies),
            LearnedModel::Dqn(m) => (m.spec.spiders, m.spec.flies),
        }
    }

    /// Whether the model can serve `scenario` under its training rules, or why not.
    pub fn check(&self, scenario: &Scenario) -> Result<(), LearnError> {
        self.check_with(scenario, OtherRules::Refuse)
    }

    /// [`LearnedModel::check`], accepting other rules if `other_rules`
    /// allows it (`pursuit_learn`'s `ModelSpec::check_with`).
    pub fn check_with(
        &self,
        scenario: &Scenario,
        other_rules: OtherRules,
    ) -> Result<(), LearnError> {
        match self {
            LearnedModel::Mappo(m) => m.spec.check_with(scenario, other_rules),
            LearnedModel::MappoSet(m) => m.spec.check_with(scenario, other_rules),
            LearnedModel::Dqn(m) => m.spec.check_with(scenario, other_rules),
        }
    }

    /// A policy for `scenario` under the model's training rules; DQN's is
    /// always greedy.
    pub fn policy(
        &self,
        scenario: &Scenario,
        sampling: Sampling,
    ) -> Result<Box<dyn Policy + Send>, LearnError> {
        self.policy_with(scenario, sampling, OtherRules::Refuse)
    }

    /// [`LearnedModel::policy`], serving other rules if `other_rules` allows it.
    pub fn policy_with(
        &self,
        scenario: &Scenario,
        sampling: Sampling,
        other_rules: OtherRules,
    ) -> Result<Box<dyn Policy + Send>, LearnError> {
        Ok(match self {
            LearnedModel::Mappo(m) => Box::new(m.policy_with(scenario, sampling, other_rules)?),
            LearnedModel::MappoSet(m) => {
                Box::new(m.policy_with(scenario, sampling, other_rules)?)
            }
            LearnedModel::Dqn(m) => Box::new(m.policy_with(scenario, other_rules)?),
        })
    }
}

/// Which model of a training folder serves: the best by the early-stopping
/// criterion (`model/`, the default) or the last (`last/`).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Checkpoint {
    /// The networks at the best mean training reward.
    #[default]
    Best,
    /// The networks at the end of the training.
    Last,
}

impl Checkpoint {
    /// The folder of this checkpoint inside a training folder.
    pub fn dir(self) -> &'static str {
        match self {
            Checkpoint::Best => MODEL_DIR,
            Checkpoint::Last => crate::training::LAST_DIR,
        }
    }
}

/// Every model folder for `learner` at or below `path`, sorted: `path` itself
/// if it holds a `model.toml`; else, if `path/models/<name>` or
/// `path/<name>` exists (a run folder, or a folder of learners), the model
/// folders below that; else every model folder below `path`. Of a training
/// folder (`train.toml`), only the best model (`model/`) is taken.
pub fn model_folders(path: &Path, learner: Learner) -> Result<Vec<PathBuf>, MethodError> {
    model_folders_at(path, learner, Checkpoint::Best)
}

/// [`model_folders`], taking `checkpoint` of every training folder.
pub fn model_folders_at(
    path: &Path,
    learner: Learner,
    checkpoint: Checkpoint,
) -> Result<Vec<PathBuf>, MethodError> {
    if !path.exists() {
        return Err(MethodError::Other(format!(
            "model path {} does not exist (train one with `cargo xtask train`)",
            path.display()
        )));
    }
    if path.join(crate::INCOMPLETE_FILE).is_file() {
        return Err(MethodError::Other(format!(
            "{} is incomplete (it holds {}): the run writing it is still going or was \
             interrupted, and its models are not served; run it again to complete it",
            path.display(),
            crate::INCOMPLETE_FILE
        )));
    }
    let root = [
        path.join("models").join(learner.name()),
        path.join(learner.name()),
    ]
    .into_iter()
    .find(|dir| !path.join(MODEL_MARKER).is_file() && dir.is_dir())
    .unwrap_or_else(|| path.to_owned());
    let mut found = Vec::new();
    collect(&root, checkpoint, &mut found)
        .map_err(|e| MethodError::Other(format!("reading {}: {e}", root.display())))?;
    if found.is_empty() {
        return Err(MethodError::Other(format!(
            "no model folder (one holding {MODEL_MARKER}) at or below {}",
            root.display()
        )));
    }
    found.sort();
    Ok(found)
}

fn collect(dir: &Path, checkpoint: Checkpoint, found: &mut Vec<PathBuf>) -> std::io::Result<()> {
    // A folder still being written, or whose writer was killed, serves
    // nothing: its models may be a training's intermediate best.
    if dir.join(crate::INCOMPLETE_FILE).is_file() {
        return Ok(());
    }
    // A training folder holds the best model (`model/`, served by default)
    // beside the last (`last/`).
    let chosen = dir.join(checkpoint.dir());
    if dir.join(TRAIN_FILE).is_file() && chosen.join(MODEL_MARKER).is_file() {
        found.push(chosen);
        return Ok(());
    }
    if dir.join(MODEL_MARKER).is_file() {
        found.push(dir.to_owned());
        return Ok(());
    }
    if dir.is_dir() {
        for entry in std::fs::read_dir(dir)? {
            let entry = entry?;
            // A model folder still being written (or the previous one
            // being replaced) is never served.
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name.ends_with(pursuit_learn::PARTIAL_SUFFIX) || name.ends_with(".old") {
                continue;
            }
            if entry.file_type()?.is_dir() {
                collect(&entry.path(), checkpoint, found)?;
            }
        }
    }
    Ok(())
}

/// A learned method: a set of trained models, each serving the scenarios
/// its description allows; a scenario goes to the model trained on exactly
/// its shape if there is one, else to the first that can serve it.
pub struct LearnedMethod {
    name: String,
    models: Vec<(PathBuf, LearnedModel)>,
    sampling: Sampling,
    other_rules: OtherRules,
}

impl LearnedMethod {
    /// Loads every model folder of `learner` at or below each of `paths`
    /// (see [`model_folders`]).
    pub fn load(
        name: impl Into<String>,
        learner: Learner,
        paths: &[PathBuf],
        sampling: Sampling,
    ) -> Result<LearnedMethod, MethodError> {
        LearnedMethod::load_at(name, learner, paths, sampling, Checkpoint::Best)
    }

    /// [`LearnedMethod::load`], serving `checkpoint` of every training folder.
    pub fn load_at(
        name: impl Into<String>,
        learner: Learner,
        paths: &[PathBuf],
        sampling: Sampling,
        checkpoint: Checkpoint,
    ) -> Result<LearnedMethod, MethodError> {
        let name = name.into();
        let mut models = Vec::new();
        for path in paths {
            for dir in model_folders_at(path, learner, checkpoint)? {
                let model = LearnedModel::load(learner, &dir).map_err(|e| {
                    MethodError::Other(format!("{name}: loading {}: {e}", dir.display()))
                })?;
                models.push((dir, model));
            }
        }
        Ok(LearnedMethod::from_models(name, models, sampling))
    }

    /// A method over models already in memory, each with the folder it came
    /// from (used in messages only).
    pub fn from_models(
        name: impl Into<String>,
        models: Vec<(PathBuf, LearnedModel)>,
        sampling: Sampling,
    ) -> LearnedMethod {
        LearnedMethod {
            name: name.into(),
            models,
            sampling,
            other_rules: OtherRules::Refuse,
        }
    }

    /// The method serving scenarios under rules its models were not trained
    /// for when `other_rules` allows it (by default it refuses them: see
    /// `pursuit_learn`'s `ModelSpec::check_with`).
    pub fn with_other_rules(mut self, other_rules: OtherRules) -> LearnedMethod {
        self.other_rules = other_rules;
        self
    }

    /// The model that serves `scenario`: the one trained on its exact shape,
    /// else the first whose description accepts it.
    fn model_for(&self, scenario: &Scenario) -> Result<&LearnedModel, MethodError> {
        let shape = (scenario.spiders(), scenario.flies());
        let exact = self.models.iter().find(|(_, m)| {
            m.trained_on() == shape && m.check_with(scenario, self.other_rules).is_ok()
        });
        if let Some((_, model)) = exact {
            return Ok(model);
        }
        let mut reasons = Vec::new();
        for (dir, model) in &self.models {
            match model.check_with(scenario, self.other_rules) {
                Ok(()) => return Ok(model),
                Err(e) => reasons.push(format!("{}: {e}", dir.display())),
            }
        }
        Err(MethodError::Unsupported {
            method: self.name.clone(),
            spiders: scenario.spiders(),
            flies: scenario.flies(),
            why: if reasons.is_empty() {
                "no model was given".into()
            } else {
                reasons.join("; ")
            },
        })
    }
}

impl Method for LearnedMethod {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn policy(&self, scenario: &Scenario) -> Result<Box<dyn Policy + Send>, MethodError> {
        self.model_for(scenario)?
            .policy_with(scenario, self.sampling, self.other_rules)
            .map_err(|e| MethodError::Unsupported {
                method: self.name.clone(),
                spiders: scenario.spiders(),
                flies: scenario.flies(),
                why: e.to_string(),
            })
    }
}
