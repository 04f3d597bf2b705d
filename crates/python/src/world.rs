//! One world for the PettingZoo `ParallelEnv`: `pursuit-vecenv`'s `World`
//! with its observations, state, events and allocation as Python values.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pursuit_env::{Action, MoveOutcome, render};
use pursuit_vecenv::{View, World};
use pyo3::prelude::*;

use crate::config::{WorldSpec, actions_into, env_err, status_code};

/// One world (the native half of `pursuit.parallel_env`).
#[pyclass(name = "World", module = "pursuit._pursuit")]
pub struct PyWorld {
    pub(crate) world: World,
    view: View,
    actions: Vec<Action>,
}

#[pymethods]
impl PyWorld {
    /// A world reset with `seed`; see `pursuit.parallel_env` for the arguments.
    #[new]
    #[pyo3(signature = (spiders, flies, rules, width, height, max_steps, obs_json, reward_json, view, seed))]
    #[allow(clippy::too_many_arguments)] // One per Python keyword argument.
    fn new(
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
    ) -> PyResult<PyWorld> {
        let spec = WorldSpec::new(
            (spiders, flies),
            rules,
            (width, height, max_steps),
            obs_json,
            reward_json,
            view,
        )?;
        let world = World::new(spec.scenario, spec.obs, spec.reward, seed).map_err(env_err)?;
        Ok(PyWorld {
            world,
            view: spec.view,
            actions: vec![Action::Up; spiders],
        })
    }

    /// Starts a new episode drawn from `seed` (the same episode as the
    /// evaluation's with that episode seed).
    fn reset(&mut self, seed: u64) {
        self.world.reset(seed);
    }

    /// One step with one action index per spider, in identity order; returns
    /// the status (0 running, 1 terminated, 2 truncated).
    fn step(&mut self, actions: Vec<i64>) -> PyResult<u8> {
        let rules = *self.world.scenario().rules();
        actions_into(&rules, &actions, &mut self.actions, |i| {
            format!("spider_{i}")
        })?;
        let status = self.world.step(&self.actions).map_err(env_err)?;
        Ok(status_code(status))
    }

    /// Every spider's observation, `[N, obs_len]` float32.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.world.scenario().spiders();
        let len = self.obs_len();
        let out = PyArray2::<f32>::zeros(py, [n, len], false);
        {
            let mut rows = out.readwrite();
            let rows = rows.as_slice_mut()?;
            for (i, row) in rows.chunks_mut(len).enumerate() {
                match self.view {
                    View::Agent => self.world.write_agent(i, row),
                    View::Local => self.world.write_local(i, row),
                }
            }
        }
        Ok(out)
    }

    /// The global state, float32.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let out = PyArray1::<f32>::zeros(py, self.world.observer().global_len(), false);
        self.world.write_global(out.readwrite().as_slice_mut()?);
        Ok(out)
    }

    /// Each spider's reward in the last step.
    fn rewards(&self) -> Vec<f32> {
        self.world.rewards().to_vec()
    }

    /// The last step's events per spider: (outcome, flies captured), the
    /// outcome one of "moved", "stayed", "blocked_by_edge", "blocked_by_spider".
    fn events(&self) -> Vec<(&'static str, u16)> {
        self.world
            .report()
            .spiders
            .iter()
            .map(|e| {
                let outcome = match e.outcome {
                    MoveOutcome::Moved => "moved",
                    MoveOutcome::Stayed => "stayed",
                    MoveOutcome::BlockedByEdge => "blocked_by_edge",
                    MoveOutcome::BlockedBySpider => "blocked_by_spider",
                };
                (outcome, e.captures)
            })
            .collect()
    }

    /// Each spider's allocated fly in the current state (None once every fly
    /// is captured).
    fn allocation(&self) -> Vec<Option<usize>> {
        self.world.allocation().to_vec()
    }

    /// The pieces: (spider cells, fly cells, fly active flags, t).
    #[allow(clippy::type_complexity)] // A plain tuple is what Python reads.
    fn pieces(&self) -> (Vec<(u16, u16)>, Vec<(u16, u16)>, Vec<bool>, u32) {
        let s = self.world.state();
        let cells = |v: &[pursuit_env::Cell]| v.iter().map(|c| (c.x, c.y)).collect();
        (cells(&s.spiders), cells(&s.flies), s.active.clone(), s.t)
    }

    /// The plain-text picture of `pursuit_env::render`.
    fn render_ansi(&self) -> String {
        render(self.world.scenario(), self.world.state())
    }

    /// The episode's status (0 running, 1 terminated, 2 truncated).
    fn status(&self) -> u8 {
        status_code(self.world.status())
    }

    /// Length of one spider's observation.
    #[getter]
    fn obs_len(&self) -> usize {
        match self.view {
            View::Agent => self.world.observer().agent_len(),
            View::Local => self.world.observer().local_len(),
        }
    }

    /// Length of the global state.
    #[getter]
    fn state_len(&self) -> usize {
        self.world.observer().global_len()
    }

    /// Number of spider actions (4, or 5 with `stay`).
    #[getter]
    fn n_actions(&self) -> usize {
        self.world.scenario().rules().action_count()
    }

    /// Number of spiders.
    #[getter]
    fn spiders(&self) -> usize {
        self.world.scenario().spiders()
    }

    /// Number of flies.
    #[getter]
    fn flies(&self) -> usize {
        self.world.scenario().flies()
    }

    /// Grid (width, height).
    #[getter]
    fn grid(&self) -> (u16, u16) {
        let r = self.world.scenario().rules();
        (r.width, r.height)
    }

    /// The step limit.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.world.scenario().rules().max_steps
    }

    /// The resolved rules as a TOML document.
    fn rules_toml(&self) -> String {
        self.world.scenario().rules().to_toml()
    }
}
