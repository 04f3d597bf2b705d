//! Methods by name: anything that can produce a policy for a scenario.

use pursuit_env::{Policy, Scenario};
use pursuit_heuristics::Heuristic;
use pursuit_rollout::{Rollout, RolloutConfig, Search, ValidRolloutConfig};
use serde::{Deserialize, Serialize};
use thiserror::Error;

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
pub const BUILTIN: [&str; 5] = [
    "random",
    "closest",
    "hungarian-greedy",
    "rollout",
    "rollout-joint",
];

/// Parameters of the built-in methods that have any, one table per method.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MethodParams {
    /// The Rollout planner's settings (`[params.rollout]`).
    pub rollout: RolloutConfig,
}

/// A built-in method by name, with its parameters from `params`.
pub fn builtin(name: &str, params: &MethodParams) -> Result<Box<dyn Method>, MethodError> {
    if let Some(heuristic) = Heuristic::from_name(name) {
        return Ok(Box::new(heuristic));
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
