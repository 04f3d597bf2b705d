//! Many worlds stepped in one call (the native half of `pursuit.VecEnv`):
//! `pursuit-vecenv`'s `VecEnv` writing straight into NumPy arrays allocated
//! once, when the object is made.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pursuit_env::{Action, Status};
use pursuit_vecenv::{EpisodeStats, Exec, Final, Layout, VecEnv, View};
use pyo3::prelude::*;
use pyo3::types::{PySlice, PyTuple};

use crate::config::{WorldSpec, actions_into, env_err, value_err};

/// `num_envs` worlds with auto-reset; see `pursuit.VecEnv`.
///
/// The arrays it writes are made once here and overwritten by every step, so
/// a step allocates nothing on either side. They are views of three arrays,
/// one per element type ([`Outputs`]): a step borrows those three (each
/// borrow is a check by rust-numpy's borrow tracker, about 1,100
/// instructions) instead of one per array.
#[pyclass(name = "VecEnv", module = "pursuit._pursuit")]
pub struct PyVecEnv {
    venv: VecEnv,
    view: View,
    pool: Option<rayon::ThreadPool>,
    actions: Vec<Action>,
    status: Vec<Status>,
    finished: Vec<EpisodeStats>,
    outputs: Outputs,
    /// Observations after the step (of the new episode where one ended), `[E, N, len]`.
    #[pyo3(get)]
    obs: Py<PyAny>,
    /// Each spider's reward in the last step, `[E, N]`.
    #[pyo3(get)]
    rewards: Py<PyAny>,
    /// Whether copy `e`'s episode ended with every fly caught in the last step.
    #[pyo3(get)]
    terminated: Py<PyAny>,
    /// Whether copy `e`'s episode hit the step limit in the last step.
    #[pyo3(get)]
    truncated: Py<PyAny>,
    /// Where an episode ended in the last step, the observations it ended in.
    #[pyo3(get)]
    final_obs: Py<PyAny>,
    /// Where an episode ended in the last step, its team reward.
    #[pyo3(get)]
    episode_return: Py<PyAny>,
    /// Where an episode ended in the last step, its length.
    #[pyo3(get)]
    episode_length: Py<PyAny>,
}

/// The arrays behind the Python attributes, one per element type.
struct Outputs {
    /// `obs`, `final_obs` (`E · N · len` each), `rewards` (`E · N`) and
    /// `episode_return` (`E`), in that order.
    floats: Py<PyArray1<f32>>,
    /// `terminated`, then `truncated` (`E` each).
    flags: Py<PyArray1<bool>>,
    /// `episode_length` (`E`).
    lengths: Py<PyArray1<u32>>,
}

/// Mutable slices of the float outputs: `obs`, `final_obs`, `rewards` and
/// `episode_return`.
struct Floats<'a> {
    obs: &'a mut [f32],
    last: &'a mut [f32],
    rewards: &'a mut [f32],
    returns: &'a mut [f32],
}

impl<'a> Floats<'a> {
    /// The lengths of `obs`, `final_obs`, `rewards` and `episode_return`,
    /// in their order in the float array, for `venv`'s copies observed in
    /// `view`: the one statement of that layout.
    fn lens(venv: &VecEnv, view: View) -> [usize; 4] {
        let (envs, spiders) = (venv.len(), venv.scenario().spiders());
        let rows = envs * spiders * venv.view_len(view);
        [rows, rows, envs * spiders, envs]
    }

    /// Splits the float array into its parts.
    fn split(floats: &'a mut [f32], venv: &VecEnv, view: View) -> Floats<'a> {
        let [obs, last, rewards, _] = Floats::lens(venv, view);
        let (obs, rest) = floats.split_at_mut(obs);
        let (last, rest) = rest.split_at_mut(last);
        let (rewards, returns) = rest.split_at_mut(rewards);
        Floats {
            obs,
            last,
            rewards,
            returns,
        }
    }
}

/// The view of `base[range]` with `shape`, made once.
fn part<'py, T: numpy::Element>(
    base: &Bound<'py, PyArray1<T>>,
    range: std::ops::Range<usize>,
    shape: &[usize],
) -> PyResult<Py<PyAny>> {
    let py = base.py();
    let slice = PySlice::new(py, range.start as isize, range.end as isize, 1);
    let shape = PyTuple::new(py, shape)?;
    Ok(base
        .get_item(slice)?
        .call_method1("reshape", (shape,))?
        .unbind())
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
        let (e, n) = (num_envs, spiders);
        let lens = Floats::lens(&venv, spec.view);
        let floats = PyArray1::<f32>::zeros(py, lens.iter().sum::<usize>(), false);
        let [obs, final_obs, rewards, episode_return] = {
            let mut start = 0;
            lens.map(|len| {
                start += len;
                start - len..start
            })
        };
        let flags = PyArray1::<bool>::zeros(py, 2 * e, false);
        let lengths = PyArray1::<u32>::zeros(py, e, false);
        let me = PyVecEnv {
            view: spec.view,
            pool,
            actions: vec![Action::Up; e * n],
            status: vec![Status::Running; e],
            finished: Vec::with_capacity(e),
            obs: part(&floats, obs, &[e, n, len])?,
            final_obs: part(&floats, final_obs, &[e, n, len])?,
            rewards: part(&floats, rewards, &[e, n])?,
            episode_return: part(&floats, episode_return, &[e])?,
            terminated: part(&flags, 0..e, &[e])?,
            truncated: part(&flags, e..2 * e, &[e])?,
            episode_length: part(&lengths, 0..e, &[e])?,
            outputs: Outputs {
                floats: floats.unbind(),
                flags: flags.unbind(),
                lengths: lengths.unbind(),
            },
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
        let mut floats = self.outputs.floats.bind(py).try_readwrite()?;
        let Floats {
            obs,
            last,
            rewards,
            returns,
        } = Floats::split(floats.as_slice_mut()?, &self.venv, self.view);
        let last = Final::Spiders {
            view: self.view,
            layout: Layout::EnvMajor,
            out: last,
        };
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
        self.write_status(py, returns)
    }

    /// The global states of every copy, `[num_envs, state_len]` (a new array).
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let len = self.venv.observer().global_len();
        let out = PyArray2::<f32>::zeros(py, [self.venv.len(), len], false);
        self.venv
            .write_globals(self.exec(), out.readwrite().as_slice_mut()?);
        Ok(out)
    }

    /// The seed of copy `env`'s episode number `episode` (0 is its first):
    /// a `World` reset with it plays that episode.
    fn episode_seed(&self, env: usize, episode: u64) -> PyResult<u64> {
        if env >= self.venv.len() {
            let envs = self.venv.len();
            return Err(value_err(format!(
                "environment {env} of {envs}: the copies are 0..{envs}"
            )));
        }
        Ok(pursuit_vecenv::episode_seed(self.venv.seed(), env, episode))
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
        let mut floats = self.outputs.floats.bind(py).try_readwrite()?;
        let obs = Floats::split(floats.as_slice_mut()?, &self.venv, self.view).obs;
        let (venv, view, exec) = (&self.venv, self.view, self.exec());
        py.detach(|| match &self.pool {
            Some(pool) => pool.install(|| venv.write_spiders(view, Layout::EnvMajor, exec, obs)),
            None => venv.write_spiders(view, Layout::EnvMajor, exec, obs),
        });
        Ok(())
    }

    /// The flags of every copy and, where an episode ended, its return (into
    /// `returns`, part of the float array the caller holds) and length.
    fn write_status(&self, py: Python<'_>, returns: &mut [f32]) -> PyResult<()> {
        let mut flags = self.outputs.flags.bind(py).try_readwrite()?;
        let mut lengths = self.outputs.lengths.bind(py).try_readwrite()?;
        let (terminated, truncated) = flags.as_slice_mut()?.split_at_mut(self.status.len());
        let lengths = lengths.as_slice_mut()?;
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
