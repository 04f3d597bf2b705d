//! One simulation: a given first joint step, then the base policy for every
//! spider, scored in whole steps. Everything it touches is a reused buffer,
//! so a simulation allocates nothing.

use pursuit_env::{Action, Scenario, SimRng, State, Status, StepReport, step};

use crate::base::Base;
use crate::config::{Horizon, RolloutConfig};
use crate::terminal::Estimator;

/// Scratch space for simulations from one decision's state.
#[derive(Clone, Debug)]
pub(crate) struct Simulator {
    pub(crate) base: Base,
    estimator: Estimator,
    /// Steps per simulation, the first joint step included.
    steps: u32,
    pub(crate) state: State,
    pub(crate) report: StepReport,
    actions: Vec<Action>,
}

impl Simulator {
    pub(crate) fn new(config: &RolloutConfig, scenario: &Scenario) -> Simulator {
        let steps = match config.horizon {
            Horizon::Fixed => config.depth.saturating_add(1),
            Horizon::Episode => u32::MAX,
        };
        Simulator {
            base: Base::new(config.base),
            estimator: Estimator::new(config, scenario.rules()),
            steps,
            state: State {
                t: 0,
                spiders: Vec::with_capacity(scenario.spiders()),
                flies: Vec::with_capacity(scenario.flies()),
                active: Vec::with_capacity(scenario.flies()),
            },
            report: StepReport::new(scenario),
            actions: vec![Action::Up; scenario.spiders()],
        }
    }

    /// Runs `first` from `start`, then the base policy, with fly moves from
    /// `rng`. The cost is the steps taken plus, if flies are still free at
    /// the horizon, the terminal estimate capped by the steps left before
    /// `max_steps` (an episode's length is capped too). Returns `None` as
    /// soon as the cost is known to be at least `budget`. `start` must not
    /// be over.
    #[inline]
    pub(crate) fn run(
        &mut self,
        scenario: &Scenario,
        start: &State,
        first: &[Action],
        rng: &mut SimRng,
        budget: u64,
    ) -> Option<u64> {
        copy_state(&mut self.state, start);
        let mut status = self.step(scenario, first, rng);
        let mut steps = 1;
        while status == Status::Running && steps < self.steps {
            if u64::from(steps) >= budget {
                return None;
            }
            self.base.act(scenario, &self.state, &mut self.actions);
            status = step(
                scenario,
                &mut self.state,
                &self.actions,
                rng,
                &mut self.report,
            )
            .expect("base actions are available and the state is running");
            steps += 1;
        }
        let mut cost = steps;
        if status == Status::Running {
            let left = scenario.rules().max_steps - self.state.t;
            cost += self.estimator.estimate(&self.state).min(left);
        }
        Some(u64::from(cost))
    }

    /// A lower bound on the cost of any simulation from `state` (running):
    /// a spider and a fly close in by at most two cells a step, so the
    /// nearest spider needs at least half its distance to any fly in steps
    /// under every rule set, and a simulation is never shorter than its
    /// horizon or the episode's end allow.
    pub(crate) fn lower_bound(&self, scenario: &Scenario, state: &State) -> u64 {
        let last = state
            .flies
            .iter()
            .zip(&state.active)
            .filter(|(_, a)| **a)
            .map(|(&fly, _)| {
                let nearest = state.spiders.iter().map(|s| s.manhattan(fly)).min();
                nearest.unwrap_or(0).div_ceil(2)
            })
            .max()
            .unwrap_or(0);
        let left = scenario.rules().max_steps.saturating_sub(state.t);
        u64::from(last.max(1).min(self.steps).min(left))
    }

    /// One step of the scratch state.
    #[inline]
    pub(crate) fn step(
        &mut self,
        scenario: &Scenario,
        actions: &[Action],
        rng: &mut SimRng,
    ) -> Status {
        step(scenario, &mut self.state, actions, rng, &mut self.report)
            .expect("the planner steps only running states with available actions")
    }
}

/// `*to = from.clone()` without allocating: `State`'s derived `clone_from`
/// clones afresh, while `Vec::clone_from` reuses the buffers. The exhaustive
/// pattern makes a field added to `State` a compile error here.
#[inline]
pub(crate) fn copy_state(to: &mut State, from: &State) {
    let State {
        t,
        spiders,
        flies,
        active,
    } = from;
    to.t = *t;
    to.spiders.clone_from(spiders);
    to.flies.clone_from(flies);
    to.active.clone_from(active);
}
