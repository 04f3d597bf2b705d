//! What crosses the boundary as configuration: the scenario (rules by preset
//! name or TOML path, overrides, piece counts), the observation switches and
//! the reward, each checked by the Rust type it becomes.

use pursuit_env::{Action, EnvError, ObsConfig, Rules, Scenario, Status};
use pursuit_reward::RewardConfig;
use pursuit_vecenv::View;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// An environment error as a Python exception: stepping after the end is a
/// `RuntimeError` (a misuse of the object), anything else a `ValueError`.
pub fn env_err(e: EnvError) -> PyErr {
    match e {
        EnvError::EpisodeOver { .. } => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A `ValueError` with `message`.
pub fn value_err(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// The world's shape and rules, as the Python keyword arguments give them.
#[derive(Clone, Debug)]
pub struct WorldSpec {
    pub scenario: Scenario,
    pub obs: ObsConfig,
    pub reward: RewardConfig,
    pub view: View,
}

impl WorldSpec {
    /// Checks and assembles the pieces: `rules` as `--rules` takes it, then
    /// the grid and step-limit overrides, the observation switches and the
    /// reward as JSON objects of `ObsConfig` and `RewardConfig`.
    pub fn new(
        shape: (usize, usize),
        rules: &str,
        overrides: (Option<u16>, Option<u16>, Option<u32>),
        obs_json: &str,
        reward_json: &str,
        view: &str,
    ) -> PyResult<WorldSpec> {
        let mut r = Rules::from_spec(rules).map_err(env_err)?;
        let (width, height, max_steps) = overrides;
        r.width = width.unwrap_or(r.width);
        r.height = height.unwrap_or(r.height);
        r.max_steps = max_steps.unwrap_or(r.max_steps);
        let (spiders, flies) = shape;
        let scenario = Scenario::new(r, spiders, flies).map_err(env_err)?;
        let obs: ObsConfig = serde_json::from_str(obs_json)
            .map_err(|e| value_err(format!("observation options: {e}")))?;
        let reward: RewardConfig = serde_json::from_str(reward_json)
            .map_err(|e| value_err(format!("reward options: {e}")))?;
        let view = match view {
            "agent" => View::Agent,
            "local" => View::Local,
            other => {
                return Err(value_err(format!(
                    "observation {other:?}: expected \"agent\" (the actor's view) or \"local\" \
                     (own cell and the flies)"
                )));
            }
        };
        Ok(WorldSpec {
            scenario,
            obs,
            reward,
            view,
        })
    }
}

/// Spider actions from Python integers, each checked against the rules'
/// action count; `at` names the offender in the message.
pub fn actions_into(
    rules: &Rules,
    values: &[i64],
    out: &mut [Action],
    at: impl Fn(usize) -> String,
) -> PyResult<()> {
    if values.len() != out.len() {
        return Err(value_err(format!(
            "expected {} actions, got {}",
            out.len(),
            values.len()
        )));
    }
    let count = rules.action_count();
    for (k, (&value, slot)) in values.iter().zip(out.iter_mut()).enumerate() {
        *slot = usize::try_from(value)
            .ok()
            .filter(|&a| a < count)
            .and_then(Action::from_index)
            .ok_or_else(|| {
                value_err(format!(
                    "action {value} of {} is out of range: these rules have actions 0..{count}",
                    at(k)
                ))
            })?;
    }
    Ok(())
}

/// A status as the Python layer reads it: 0 running, 1 terminated, 2 truncated.
pub fn status_code(status: Status) -> u8 {
    match status {
        Status::Running => 0,
        Status::Terminated => 1,
        Status::Truncated => 2,
    }
}

/// The names of the methods `evaluate` and `Policy` know without models.
#[pyfunction]
pub fn methods() -> Vec<&'static str> {
    pursuit_experiments::BUILTIN.to_vec()
}

/// The SIMD level of Burn's CPU kernels on this machine
/// (`pursuit_learn::kernels`): the same seed trains the same model, and a
/// model gives the same action values, only under the same level.
#[pyfunction]
pub fn kernels() -> String {
    pursuit_learn::kernels()
}
