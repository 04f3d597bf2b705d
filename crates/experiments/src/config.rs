//! The experiment configuration: a TOML file deserialised freely
//! ([`ExperimentConfig`]) and a checked form ([`Experiment`]) that the runner
//! accepts, so an invalid configuration never reaches an evaluation.

use std::path::PathBuf;

use pursuit_env::{Preset, Rules, RulesFile, Scenario};
use pursuit_reward::RewardConfig;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::bootstrap::Bootstrap;
use crate::learners::{LEARNED, TrainingConfig, Untrained};
use crate::method::{Method, MethodError, MethodParams, builtin};

/// An experiment as written in TOML. Every key has a default except what
/// makes sense to state; unknown keys are errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// A name for the run, used in the report's title.
    pub name: String,
    /// The rules: a preset to start from and any field overrides.
    pub rules: RulesFile,
    /// Spider counts of the grid.
    pub spiders: Vec<usize>,
    /// Fly counts of the grid.
    pub flies: Vec<usize>,
    /// Methods to evaluate, by name (see [`crate::BUILTIN`]).
    pub methods: Vec<String>,
    /// Evaluation episodes per cell and method.
    pub episodes: u64,
    /// Evaluation seed: every method meets the same initial states.
    pub seed: u64,
    /// Worker threads; 0 means every core. Results do not depend on it.
    pub threads: usize,
    /// The method that paired comparisons in the report are made against.
    pub reference: String,
    /// More methods to compare every other method against, each in a
    /// section of its own (names not among `methods` are skipped, so the
    /// default can name learned methods that a run leaves out).
    pub extra_references: Vec<String>,
    /// Where the run folder goes.
    pub out: PathBuf,
    /// The reward that scores every method's episodes.
    pub reward: RewardConfig,
    /// Parameters of the methods that have any, one table per method.
    pub params: MethodParams,
    /// Exact optima for the cells small enough to solve.
    pub optimum: OptimumConfig,
    /// How learned methods (`mappo`) get their models.
    pub training: TrainingConfig,
    /// How the report's seed-level intervals are resampled.
    pub statistics: Bootstrap,
}

/// Which cells get an exact optimum (`pursuit-exact`) beside the methods, so
/// that the report can give every method's optimality gap.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimumConfig {
    /// Whether to solve any cell.
    pub enabled: bool,
    /// Solve only cells whose joint state space (after symmetry reductions)
    /// has at most this many states.
    pub max_states: u64,
}

impl Default for OptimumConfig {
    fn default() -> Self {
        OptimumConfig {
            enabled: true,
            max_states: 1_000_000,
        }
    }
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        ExperimentConfig {
            name: "paper".into(),
            rules: RulesFile {
                preset: Some(Preset::Paper),
                ..RulesFile::default()
            },
            spiders: (1..=4).collect(),
            flies: (1..=10).collect(),
            methods: [
                "random",
                "closest",
                "hungarian-greedy",
                "rollout",
                "mappo",
                "dqn",
            ]
            .map(String::from)
            .into(),
            episodes: 1000,
            seed: 2024,
            threads: 0,
            reference: "closest".into(),
            extra_references: vec!["mappo".into()],
            out: PathBuf::from("runs/paper"),
            reward: RewardConfig::default(),
            params: MethodParams::default(),
            optimum: OptimumConfig::default(),
            training: TrainingConfig::default(),
            statistics: Bootstrap::default(),
        }
    }
}

/// Why a configuration was rejected; every message names the key.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// TOML syntax, an unknown key or a wrongly typed value.
    #[error("invalid experiment configuration: {0}")]
    Toml(String),
    /// A value that parses but makes no sense.
    #[error("invalid value for `{key}`: {why}")]
    Invalid {
        /// The offending key.
        key: &'static str,
        /// What is wrong with it.
        why: String,
    },
    /// The rules, or a cell that cannot exist under them.
    #[error("`{key}`: {source}")]
    Env {
        /// The key whose value failed.
        key: &'static str,
        /// The environment's reason.
        source: pursuit_env::EnvError,
    },
    /// A method that does not exist or cannot be built.
    #[error("`methods`: {0}")]
    Method(#[from] MethodError),
}

impl ExperimentConfig {
    /// Parses a configuration file's text.
    pub fn from_toml(text: &str) -> Result<ExperimentConfig, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Toml(e.to_string()))
    }

    /// The configuration as TOML, with every default filled in and the rules
    /// written out in full: what a run folder saves.
    pub fn to_toml(&self) -> String {
        let resolved = ExperimentConfig {
            rules: RulesFile::from(self.rules.resolve()),
            ..self.clone()
        };
        toml::to_string(&resolved).expect("configurations always serialise")
    }

    /// Checks everything and builds the methods.
    pub fn validate(&self) -> Result<Experiment, ConfigError> {
        let invalid = |key, why: &str| ConfigError::Invalid {
            key,
            why: why.to_owned(),
        };
        let rules = self.rules.resolve();
        rules.validate().map_err(|source| ConfigError::Env {
            key: "rules",
            source,
        })?;
        if self.spiders.is_empty() {
            return Err(invalid("spiders", "the list is empty"));
        }
        if self.flies.is_empty() {
            return Err(invalid("flies", "the list is empty"));
        }
        if self.methods.is_empty() {
            return Err(invalid("methods", "the list is empty"));
        }
        crate::limits::check_episodes("episodes", self.episodes)?;
        crate::limits::check_threads("threads", self.threads)?;
        for (key, counts) in [("spiders", &self.spiders), ("flies", &self.flies)] {
            if let Some(i) = (1..counts.len()).find(|&i| counts[..i].contains(&counts[i])) {
                return Err(invalid(key, &format!("{} is listed twice", counts[i])));
            }
        }
        if let Some(dup) = first_duplicate(&self.methods) {
            return Err(invalid("methods", &format!("{dup:?} is listed twice")));
        }
        self.training.check()?;
        if self.training.models.is_some()
            && !self.methods.iter().any(|m| LEARNED.contains(&m.as_str()))
        {
            return Err(invalid(
                "training.models",
                "models are read only by the learned methods (mappo, dqn), and none is among the \
                 methods",
            ));
        }
        if self.statistics.resamples == 0 {
            return Err(invalid("statistics.resamples", "must be at least 1"));
        }
        if !self.methods.contains(&self.reference) {
            return Err(invalid(
                "reference",
                &format!("{:?} is not one of the methods", self.reference),
            ));
        }
        let mut scenarios = Vec::new();
        for &n in &self.spiders {
            for &m in &self.flies {
                let scenario = Scenario::new(rules, n, m).map_err(|source| ConfigError::Env {
                    key: if n == 0 { "spiders" } else { "flies" },
                    source,
                })?;
                scenarios.push(scenario);
            }
        }
        for name in &self.methods {
            if let Some(learner) = crate::Learner::from_name(name) {
                let layout = self.training.layout.for_learner(learner);
                let mix = match layout {
                    crate::Layout::PerCell => Vec::new(),
                    crate::Layout::PerSpiderCount | crate::Layout::OneModel => self.flies.clone(),
                };
                let spider_mix = match layout {
                    crate::Layout::OneModel => self.spiders.clone(),
                    crate::Layout::PerCell | crate::Layout::PerSpiderCount => Vec::new(),
                };
                crate::learners::learner_config(learner, &self.params, &mix, &spider_mix)?;
            }
        }
        let mut methods = Vec::new();
        for name in &self.methods {
            if LEARNED.contains(&name.as_str()) {
                for &seed in &self.training.seeds {
                    let untrained = Untrained { name: name.clone() };
                    methods.push(MethodRun::learned(Box::new(untrained), seed));
                }
            } else {
                methods.push(MethodRun::planner(builtin(name, &self.params)?));
            }
        }
        Ok(Experiment {
            config: self.clone(),
            rules,
            scenarios,
            methods,
            trainings: Vec::new(),
        })
    }
}

/// The top-level keys that `text` (a configuration file of `C`) leaves at
/// their defaults, in the order of the defaults: what a file cut short at a
/// line break, or written to rely on them, gets without stating.
pub fn unstated_keys<C: Default + Serialize>(text: &str) -> Vec<String> {
    let stated: toml::Table = toml::from_str(text).unwrap_or_default();
    let all = toml::Table::try_from(C::default()).expect("defaults serialise");
    all.keys()
        .filter(|key| !stated.contains_key(*key))
        .cloned()
        .collect()
}

fn first_duplicate(names: &[String]) -> Option<&String> {
    names
        .iter()
        .enumerate()
        .find(|(i, name)| names[..*i].contains(name))
        .map(|(_, name)| name)
}

impl Experiment {
    /// The methods paired comparisons are made against: `reference`, then
    /// every extra reference that is one of the methods.
    pub fn references(&self) -> Vec<&str> {
        let c = &self.config;
        let mut out = vec![c.reference.as_str()];
        for extra in &c.extra_references {
            if c.methods.contains(extra) && !out.contains(&extra.as_str()) {
                out.push(extra);
            }
        }
        out
    }
}

/// One evaluated entry of an experiment: a method and, for a learned
/// method, the training seed of its models. Planners (heuristics, Rollout,
/// the exact policy) have no training seed: their evaluation is a function
/// of the shared evaluation seeds alone.
pub struct MethodRun {
    /// The method.
    pub method: Box<dyn Method>,
    /// The training seed of a learned method's models; `None` for a
    /// planner, or for models loaded from a folder that does not say.
    pub seed: Option<u64>,
}

impl MethodRun {
    /// A method that does not learn.
    pub fn planner(method: Box<dyn Method>) -> MethodRun {
        MethodRun { method, seed: None }
    }

    /// A learned method's models of one training seed.
    pub fn learned(method: Box<dyn Method>, seed: u64) -> MethodRun {
        MethodRun {
            method,
            seed: Some(seed),
        }
    }

    /// The method's name.
    pub fn name(&self) -> String {
        self.method.name()
    }
}

/// A checked experiment: valid rules, every cell a valid scenario, every
/// method built.
pub struct Experiment {
    /// The configuration it was built from.
    pub config: ExperimentConfig,
    /// The resolved rules.
    pub rules: Rules,
    /// The cells, spiders-major in configuration order.
    pub scenarios: Vec<Scenario>,
    /// What is evaluated, in configuration order: a planner once, a learned
    /// method once per training seed (which serve nothing until
    /// [`train_learned`](crate::train_learned) has given them models).
    pub methods: Vec<MethodRun>,
    /// The learned methods' trainings, filled by
    /// [`train_learned`](crate::train_learned) (empty when models were loaded).
    pub trainings: Vec<crate::CellTraining>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(text: &str) -> String {
        match ExperimentConfig::from_toml(text).and_then(|c| c.validate().map(drop)) {
            Ok(()) => panic!("{text:?} was accepted"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn defaults_are_the_papers_grid() {
        let experiment = ExperimentConfig::from_toml("").unwrap().validate().unwrap();
        assert_eq!(experiment.scenarios.len(), 40);
        // Four planners, and MAPPO and DQN once per default training seed.
        assert_eq!(experiment.methods.len(), 4 + 2 * 5);
    }

    #[test]
    fn bad_configurations_name_the_key() {
        assert!(error("episodez = 3").contains("episodez"));
        assert!(error("episodes = 0").contains("`episodes`"));
        assert!(error("episodes = 1").contains("`episodes`"));
        assert!(error("episodes = 4000000000").contains("`episodes`"));
        assert!(error("threads = 100000").contains("`threads`"));
        assert!(error("spiders = [1, 1]").contains("`spiders`"));
        assert!(error("flies = [2, 3, 2]").contains("`flies`"));
        assert!(error("spiders = []").contains("`spiders`"));
        assert!(error("methods = [\"closest\", \"greedy\"]").contains("greedy"));
        assert!(error("methods = [\"closest\", \"closest\"]").contains("twice"));
        assert!(error("reference = \"random\"\nmethods = [\"closest\"]").contains("`reference`"));
        assert!(error("flies = [200]").contains("`flies`"));
        assert!(error("[rules]\nwidth = 0").contains("`rules`"));
        assert!(error("[rules]\nwdth = 3").contains("wdth"));
        assert!(error("[training]\nseeds = []").contains("`training.seeds`"));
        assert!(error("[training]\nseeds = [1, 2, 1]").contains("twice"));
        assert!(error("[training]\nseed = 1").contains("seed"));
        assert!(error("[statistics]\nresamples = 0").contains("`statistics.resamples`"));
    }

    #[test]
    fn unstated_keys_are_listed_and_models_need_a_learned_method() {
        let unstated = unstated_keys::<ExperimentConfig>("name = \"x\"\nspiders = [1]\n");
        assert!(unstated.contains(&"flies".to_owned()), "{unstated:?}");
        assert!(!unstated.contains(&"spiders".to_owned()));
        assert!(!unstated.contains(&"name".to_owned()));
        assert!(
            error("methods = [\"closest\"]\n[training]\nmodels = \"runs/x\"")
                .contains("`training.models`")
        );
    }

    #[test]
    fn the_saved_configuration_loads_back_identically() {
        let config = ExperimentConfig::from_toml("[rules]\npreset = \"ma-gym\"").unwrap();
        let saved = ExperimentConfig::from_toml(&config.to_toml()).unwrap();
        assert_eq!(saved.rules.resolve(), config.rules.resolve());
        assert_eq!(saved.to_toml(), config.to_toml());
    }
}
