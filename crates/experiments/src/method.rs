//! Methods by name: anything that can produce a policy for a scenario.

use pursuit_env::{Policy, Scenario};
use std::path::PathBuf;
use std::sync::Mutex;

use pursuit_exact::{ExactConfig, OptimalPolicy, solve};
use pursuit_heuristics::Heuristic;
use pursuit_learn::MappoConfig;
use pursuit_learn::dqn::DqnConfig;
use pursuit_learn::mappo::Sampling;
use pursuit_rollout::{Rollout, RolloutConfig, Search, ValidRolloutConfig};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::learned::{LearnedMethod, Learner};

/// A method under evaluation: heuristics, planners, learned policies.
///
/// `policy` is called once per evaluation worker, so a method whose policies
/// are expensive to build (a loaded model) should share what it can.
pub trait Method: Send + Sync {
    /// The name in tables, figures and on the command line.
    fn name(&self) -> String;

    /// A policy for `scenario`, or why this method cannot serve it.
    fn policy(&self, scenario: &Scenario) -> Result<Box<dyn Policy + Send>, MethodError>;
}

/// Why a method cannot be built or cannot serve a scenario.
#[derive(Debug, Error)]
pub enum MethodError {
    /// A method name nobody registered.
    #[error("unknown method {name:?}: expected one of {known}")]
    Unknown {
        /// The name given.
        name: String,
        /// The registered names, comma-separated.
        known: String,
    },
    /// The method exists but cannot serve this scenario (a model trained
    /// for another shape, say).
    #[error("method {method} cannot serve {spiders} spiders × {flies} flies: {why}")]
    Unsupported {
        /// The method's name.
        method: String,
        /// Spiders in the scenario.
        spiders: usize,
        /// Flies in the scenario.
        flies: usize,
        /// The reason.
        why: String,
    },
    /// Anything else, with a message that says what.
    #[error("{0}")]
    Other(String),
}

impl Method for Heuristic {
    fn name(&self) -> String {
        Heuristic::name(*self).to_owned()
    }

    fn policy(&self, _: &Scenario) -> Result<Box<dyn Policy + Send>, MethodError> {
        Ok(Heuristic::policy(*self))
    }
}

/// The names of the methods [`builtin`] knows.
pub const BUILTIN: [&str; 6] = [
    "random",
    "closest",
    "hungarian-greedy",
    "rollout",
    "rollout-joint",
    "optimal",
];

/// Parameters of the built-in methods that have any, one table per method.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MethodParams {
    /// The Rollout planner's settings (`[params.rollout]`).
    pub rollout: RolloutConfig,
    /// The exact solver's settings for `optimal` (`[params.exact]`).
    pub exact: ExactConfig,
    /// MAPPO's hyper-parameters for `mappo` (`[params.mappo]`).
    pub mappo: MappoConfig,
    /// DQN's hyper-parameters for `dqn` (`[params.dqn]`).
    pub dqn: DqnConfig,
}

/// A built-in method by name, with its parameters from `params`.
pub fn builtin(name: &str, params: &MethodParams) -> Result<Box<dyn Method>, MethodError> {
    if let Some(heuristic) = Heuristic::from_name(name) {
        return Ok(Box::new(heuristic));
    }
    if name == "optimal" {
        return Ok(Box::new(OptimalMethod {
            config: params.exact,
            solved: Mutex::new(Vec::new()),
        }));
    }
    let search = match name {
        "rollout" => params.rollout.search,
        // Standard joint-action rollout with the same settings otherwise, so
        // that a report can set it beside the agent-by-agent planner.
        "rollout-joint" => Search::Joint,
        _ => {
            return Err(MethodError::Unknown {
                name: name.to_owned(),
                known: BUILTIN.join(", "),
            });
        }
    };
    let config = RolloutConfig {
        search,
        ..params.rollout
    }
    .validate()
    .map_err(|e| MethodError::Other(format!("`params.rollout`: {e}")))?;
    Ok(Box::new(RolloutMethod {
        name: name.to_owned(),
        config,
    }))
}

/// A method by name as `cargo xtask eval --method` and the Python binding
/// take it: a learned one (`mappo`, `dqn`) served by the model folders under
/// `models` (see [`LearnedMethod::load`]; `other_rules` says whether they may
/// serve rules they were not trained under), else a [`builtin`].
pub fn method_by_name(
    name: &str,
    params: &MethodParams,
    models: &[PathBuf],
    sampling: Sampling,
    other_rules: pursuit_learn::OtherRules,
) -> Result<Box<dyn Method>, MethodError> {
    if let Some(learner) = Learner::from_name(name) {
        if models.is_empty() {
            return Err(MethodError::Other(format!(
                "method {name} needs model folders: a training folder written by `cargo xtask \
                 train`, a run folder of `cargo xtask experiments`, or any folder above model \
                 folders"
            )));
        }
        return Ok(Box::new(
            LearnedMethod::load(name, learner, models, sampling)?.with_other_rules(other_rules),
        ));
    }
    builtin(name, params)
}

/// The Rollout planner as a method.
struct RolloutMethod {
    name: String,
    config: ValidRolloutConfig,
}

impl Method for RolloutMethod {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn policy(&self, scenario: &Scenario) -> Result<Box<dyn Policy + Send>, MethodError> {
        Rollout::new(self.config, scenario)
            .map(|planner| Box::new(planner) as Box<dyn Policy + Send>)
            .map_err(|e| MethodError::Unsupported {
                method: self.name.clone(),
                spiders: scenario.spiders(),
                flies: scenario.flies(),
                why: e.to_string(),
            })
    }
}

/// The exact optimal policy (`pursuit-exact`), solved once per scenario on
/// first use; scenarios too large for the solver's limits are refused.
struct OptimalMethod {
    config: ExactConfig,
    solved: Mutex<Vec<(Scenario, OptimalPolicy)>>,
}

impl Method for OptimalMethod {
    fn name(&self) -> String {
        "optimal".into()
    }

    fn policy(&self, scenario: &Scenario) -> Result<Box<dyn Policy + Send>, MethodError> {
        let unsupported = |e: pursuit_exact::ExactError| MethodError::Unsupported {
            method: "optimal".into(),
            spiders: scenario.spiders(),
            flies: scenario.flies(),
            why: e.to_string(),
        };
        // Holding the lock while solving makes other workers wait for the
        // same solution instead of solving it again.
        let mut solved = self.solved.lock().expect("no worker panics while solving");
        if let Some((_, policy)) = solved.iter().find(|(s, _)| s == scenario) {
            return Ok(Box::new(policy.clone()));
        }
        let policy = solve(scenario, &self.config)
            .and_then(|solution| solution.policy(scenario))
            .map_err(unsupported)?;
        solved.push((*scenario, policy.clone()));
        Ok(Box::new(policy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_builds() {
        for name in BUILTIN {
            assert_eq!(
                builtin(name, &MethodParams::default()).unwrap().name(),
                name
            );
        }
        let err = builtin("greedy", &MethodParams::default()).err().unwrap();
        assert!(err.to_string().contains("hungarian-greedy"));
    }

    #[test]
    fn optimal_serves_small_scenarios_and_refuses_large_ones() {
        let optimal = builtin("optimal", &MethodParams::default()).unwrap();
        let small = Scenario::new(
            pursuit_env::Rules {
                width: 4,
                height: 4,
                ..Default::default()
            },
            1,
            1,
        )
        .unwrap();
        assert!(optimal.policy(&small).is_ok());
        // The second request is served from the cache.
        assert!(optimal.policy(&small).is_ok());
        let large = Scenario::paper(4, 10).unwrap();
        assert!(matches!(
            optimal.policy(&large),
            Err(MethodError::Unsupported { .. })
        ));
    }
}
