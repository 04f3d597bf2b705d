//! Many worlds stepped in one call (the native half of `pursuit.VecEnv`):
//! `pursuit-vecenv`'s `VecEnv` writing straight into NumPy arrays allocated
//! once, when the object is made.

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pursuit_env::{Action, Status};
use pursuit_vecenv::{EpisodeStats, Exec, Final, Layout, VecEnv, View};
use pyo3::prelude::*;

use crate::config::{WorldSpec, actions_into, env_err, value_err};

/// `num_envs` worlds with auto-reset; see `pursuit.VecEnv`.
///
/// The arrays it writes (`obs`, `rewards`, `terminated`, `truncated`,
/// `final_obs`, `episode_return`, `episode_length`) are made once here and
/// overwritten by every step, so a step allocates nothing on either side.
#[pyclass(name = "VecEnv", module = "pursuit._pursuit")]
pub struct PyVecEnv {
    venv: VecEnv,
    view: View,
    pool: Option<rayon::ThreadPool>,
    actions: Vec<Action>,
    status: Vec<Status>,
    finished: Vec<EpisodeStats>,
    /// Observations after the step (of the new episode where one ended), `[E, N, len]`.
    #[pyo3(get)]
    obs: Py<PyArray3<f32>>,
    /// Each spider's reward in the last step, `[E, N]`.
    #[pyo3(get)]
    rewards: Py<PyArray2<f32>>,
    /// Whether copy `e`'s episode ended with every fly caught in the last step.
    #[pyo3(get)]
    terminated: Py<PyArray1<bool>>,
    /// Whether copy `e`'s episode hit the step limit in the last step.
    #[pyo3(get)]
    truncated: Py<PyArray1<bool>>,
    /// Where an episode ended in the last step, the observations it ended in.
    #[pyo3(get)]
    final_obs: Py<PyArray3<f32>>,
    /// Where an episode ended in the last step, its team reward.
    #[pyo3(get)]
    episode_return: Py<PyArray1<f32>>,
    /// Where an episode ended in the last step, its length.
    #[pyo3(get)]
    episode_length: Py<PyArray1<u32>>,
}

#[pymethods]
impl PyVecEnv {
    /// `num_envs` copies; copy `e`'s episodes are seeded from `seed`, `e`
    /// and the episode count. `threads` > 1 steps copies on a pool of that
    /// many threads (0: one per core); the results do not depend on it.
    #[new]
    #[pyo3(signature = (num_envs, spiders, flies, rules, width, height, max_steps, obs_json, reward_json, view, seed, threads))]
    #[allow(clippy::too_many_arguments)] // One per Python keyword argument.
    fn new(
        py: Python<'_>,
        num_envs: usize,
        spiders: usize,
        flies: usize,
        rules: &str,
        width: Option<u16>,
        height: Option<u16>,
        max_steps: Option<u32>,
        obs_json: &str,
        reward_json: &str,
        view: &str,
        seed: u64,
        threads: usize,
    ) -> PyResult<PyVecEnv> {
        if num_envs == 0 {
            return Err(value_err("num_envs must be at least 1"));
        }
        let spec = WorldSpec::new(
            (spiders, flies),
            rules,
            (width, height, max_steps),
            obs_json,
            reward_json,
            view,
        )?;
        let venv =
            VecEnv::new(spec.scenario, spec.obs, spec.reward, num_envs, seed).map_err(env_err)?;
        let pool = match threads {
            1 => None,
            k => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(k)
                    .build()
                    .map_err(value_err)?,
            ),
        };
        let len = venv.view_len(spec.view);
        let shape = [num_envs, spiders, len];
        let me = PyVecEnv {
            view: spec.view,
            pool,
            actions: vec![Action::Up; num_envs * spiders],
            status: vec![Status::Running; num_envs],
            finished: Vec::with_capacity(num_envs),
            obs: PyArray3::zeros(py, shape, false).unbind(),
            rewards: PyArray2::zeros(py, [num_envs, spiders], false).unbind(),
            terminated: PyArray1::from_vec(py, vec![false; num_envs]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; num_envs]).unbind(),
            final_obs: PyArray3::zeros(py, shape, false).unbind(),
            episode_return: PyArray1::zeros(py, num_envs, false).unbind(),
            episode_length: PyArray1::zeros(py, num_envs, false).unbind(),
            venv,
        };
        me.write_obs(py)?;
        Ok(me)
    }

    /// Steps every copy with `actions` (integers, shape `[num_envs,
    /// spiders]`, int64 to avoid a conversion) and fills the arrays. Copies
    /// whose episode ended reset at once: `obs` then holds the new episode's
    /// first observation, `final_obs` the last one of the old.
    fn step(&mut self, py: Python<'_>, actions: PyReadonlyArrayDyn<'_, i64>) -> PyResult<()> {
        let (envs, n) = (self.venv.len(), self.venv.scenario().spiders());
        if actions.shape() != [envs, n] {
            return Err(value_err(format!(
                "actions have shape {:?}; expected [{envs}, {n}] (environments × spiders)",
                actions.shape()
            )));
        }
        let rules = *self.venv.scenario().rules();
        actions_into(&rules, actions.as_slice()?, &mut self.actions, |k| {
            format!("spider_{} of environment {}", k % n, k / n)
        })?;
        let mut rewards = self.rewards.bind(py).try_readwrite()?;
        let mut last = self.final_obs.bind(py).try_readwrite()?;
        let mut obs = self.obs.bind(py).try_readwrite()?;
        let last = Final::Spiders {
            view: self.view,
            layout: Layout::EnvMajor,
            out: last.as_slice_mut()?,
        };
        let (rewards, obs) = (rewards.as_slice_mut()?, obs.as_slice_mut()?);
        let (view, exec) = (self.view, self.exec());
        self.finished.clear();
        let (venv, pool) = (&mut self.venv, &self.pool);
        let (actions, status, finished) = (&self.actions, &mut self.status, &mut self.finished);
        // The step and the observations after it in one release of the
        // interpreter: each release and reacquisition costs about as much
        // as stepping a few worlds.
        py.detach(|| {
            let run = || {
                venv.advance(actions, rewards, status, last, finished, exec)?;
                venv.write_spiders(view, Layout::EnvMajor, exec, obs);
                Ok(())
            };
            match pool {
                Some(pool) => pool.install(run),
                None => run(),
            }
        })
        .map_err(env_err)?;
        self.write_status(py)
    }

    /// The global states of every copy, `[num_envs, state_len]` (a new array).
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let len = self.venv.observer().global_len();
        let out = PyArray2::<f32>::zeros(py, [self.venv.len(), len], false);
        self.venv
            .write_globals(self.exec(), out.readwrite().as_slice_mut()?);
        Ok(out)
    }

    /// Number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.venv.len()
    }

    /// Length of one spider's observation.
    #[getter]
    fn obs_len(&self) -> usize {
        self.venv.view_len(self.view)
    }

    /// Number of spider actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.venv.scenario().rules().action_count()
    }
}

impl PyVecEnv {
    fn exec(&self) -> Exec {
        if self.pool.is_some() {
            Exec::Parallel
        } else {
            Exec::Sequential
        }
    }

    fn write_obs(&self, py: Python<'_>) -> PyResult<()> {
        let mut obs = self.obs.bind(py).try_readwrite()?;
        let obs = obs.as_slice_mut()?;
        let (venv, view, exec) = (&self.venv, self.view, self.exec());
        py.detach(|| match &self.pool {
            Some(pool) => pool.install(|| venv.write_spiders(view, Layout::EnvMajor, exec, obs)),
            None => venv.write_spiders(view, Layout::EnvMajor, exec, obs),
        });
        Ok(())
    }

    fn write_status(&self, py: Python<'_>) -> PyResult<()> {
        let mut terminated = self.terminated.bind(py).try_readwrite()?;
        let mut truncated = self.truncated.bind(py).try_readwrite()?;
        let mut returns = self.episode_return.bind(py).try_readwrite()?;
        let mut lengths = self.episode_length.bind(py).try_readwrite()?;
        let (terminated, truncated) = (terminated.as_slice_mut()?, truncated.as_slice_mut()?);
        let (returns, lengths) = (returns.as_slice_mut()?, lengths.as_slice_mut()?);
        // `finished` holds the ended copies' episodes in copy order.
        let mut episodes = self.finished.iter();
        for (e, status) in self.status.iter().enumerate() {
            terminated[e] = *status == Status::Terminated;
            truncated[e] = *status == Status::Truncated;
            if status.is_over() {
                let episode = episodes.next().expect("one episode per ended copy");
                returns[e] = episode.reward;
                lengths[e] = episode.length;
            }
        }
        Ok(())
    }
}
