//! The project's methods from Python: `pursuit-experiments`' evaluation
//! (`cargo xtask eval --json`'s records) and any registered method as a
//! per-step policy on a world.

use std::path::PathBuf;
use std::sync::Mutex;

use pursuit_env::{Action, Policy, Rules, Scenario, SimRng};
use pursuit_experiments::{EvalPlan, MethodParams, evaluate_cells, method_by_name};
use pursuit_learn::OtherRules;
use pursuit_learn::mappo::Sampling;
use pursuit_reward::RewardConfig;
use pyo3::prelude::*;
use rand::SeedableRng;

use crate::config::{env_err, value_err};
use crate::world::PyWorld;

fn params(params_json: &str) -> PyResult<MethodParams> {
    serde_json::from_str(params_json).map_err(|e| value_err(format!("method parameters: {e}")))
}

fn sampling(stochastic: bool) -> Sampling {
    if stochastic {
        Sampling::Stochastic
    } else {
        Sampling::Greedy
    }
}

/// Evaluates `methods` on every spiders × flies cell exactly as `cargo
/// xtask eval --json` does, returning its records as JSON lines.
#[pyfunction]
#[pyo3(signature = (methods, rules, spiders, flies, episodes, seed, reward_json, params_json, models, stochastic, threads))]
#[allow(clippy::too_many_arguments)] // One per Python keyword argument.
pub fn evaluate(
    py: Python<'_>,
    methods: Vec<String>,
    rules: &str,
    spiders: Vec<usize>,
    flies: Vec<usize>,
    episodes: u64,
    seed: u64,
    reward_json: &str,
    params_json: &str,
    models: Vec<PathBuf>,
    stochastic: bool,
    threads: Option<usize>,
) -> PyResult<Vec<String>> {
    let resolved = Rules::from_spec(rules).map_err(env_err)?;
    let params = params(params_json)?;
    let reward: RewardConfig =
        serde_json::from_str(reward_json).map_err(|e| value_err(format!("reward options: {e}")))?;
    let methods = methods
        .iter()
        .map(|name| {
            method_by_name(
                name,
                &params,
                &models,
                sampling(stochastic),
                OtherRules::Refuse,
            )
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(value_err)?;
    let mut scenarios = Vec::new();
    for &n in &spiders {
        for &m in &flies {
            scenarios.push(
                Scenario::new(resolved, n, m)
                    .map_err(|e| value_err(format!("{n} spiders × {m} flies: {e}")))?,
            );
        }
    }
    let plan = EvalPlan {
        rules: rules.to_owned(),
        reward,
        episodes,
        seed,
    };
    if let Some(threads) = threads {
        pursuit_experiments::check_threads("threads", threads).map_err(value_err)?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(value_err)?;
    let results = py
        .detach(|| pool.install(|| evaluate_cells(&methods, &scenarios, &plan, &|_, _| {}, &|| {})))
        .map_err(value_err)?;
    results
        .iter()
        .map(|r| serde_json::to_string(r).map_err(value_err))
        .collect()
}

/// The seed of episode `episode` of an evaluation seeded `seed`: reset a
/// world with it to meet the evaluation's episode.
#[pyfunction]
pub fn episode_seed(seed: u64, episode: u64) -> u64 {
    pursuit_experiments::episode_seed(seed, episode)
}

/// A registered method as a per-step policy on worlds of one scenario (the
/// mutex only makes the boxed policy `Sync`, as a Python class must be).
#[pyclass(name = "Policy", module = "pursuit._pursuit")]
pub struct PyPolicy {
    name: String,
    scenario: Scenario,
    policy: Mutex<Box<dyn Policy + Send>>,
    rng: SimRng,
    actions: Vec<Action>,
}

#[pymethods]
impl PyPolicy {
    /// The method `name` for `world`'s scenario, its own randomness (the
    /// planner's sampled fly futures, a stochastic model's draws) seeded
    /// with `seed`.
    #[new]
    #[pyo3(signature = (name, world, seed, params_json, models, stochastic))]
    fn new(
        name: &str,
        world: &PyWorld,
        seed: u64,
        params_json: &str,
        models: Vec<PathBuf>,
        stochastic: bool,
    ) -> PyResult<PyPolicy> {
        let params = params(params_json)?;
        let method = method_by_name(
            name,
            &params,
            &models,
            sampling(stochastic),
            OtherRules::Refuse,
        )
        .map_err(value_err)?;
        let scenario = *world.world.scenario();
        let mut policy = method.policy(&scenario).map_err(value_err)?;
        policy.reset(&scenario);
        Ok(PyPolicy {
            name: name.to_owned(),
            scenario,
            policy: Mutex::new(policy),
            rng: SimRng::seed_from_u64(seed),
            actions: vec![Action::Up; scenario.spiders()],
        })
    }

    /// Forgets what the policy remembers of an episode (call it after a
    /// reset); its generator runs on.
    fn reset(&mut self) {
        self.policy
            .get_mut()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .reset(&self.scenario);
    }

    /// Every spider's action index in `world`'s current state.
    fn act(&mut self, py: Python<'_>, world: &PyWorld) -> PyResult<Vec<usize>> {
        if world.world.scenario() != &self.scenario {
            return Err(value_err(format!(
                "policy {} was made for another scenario than this world's",
                self.name
            )));
        }
        // `&mut self` already excludes other users: no lock is taken.
        let policy: &mut (dyn Policy + Send) = &mut **self
            .policy
            .get_mut()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let (state, rng, actions) = (world.world.state(), &mut self.rng, &mut self.actions);
        let scenario = &self.scenario;
        py.detach(|| policy.act(scenario, state, rng, actions));
        Ok(self.actions.iter().map(|a| a.index()).collect())
    }

    /// The method's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
}
