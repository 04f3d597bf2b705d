//! Heuristic policies of SPEC section 6: `random`, `closest` and
//! `hungarian-greedy`.
//!
//! They are baselines in every report and the base policies the Rollout
//! planner simulates, so they live in a crate of their own that both the
//! planner and the experiment runner depend on. A key design decision is that
//! the greedy step is one exact, documented function ([`greedy_action`]) that
//! both greedy policies call, and that it is cheap enough to be called
//! millions of times per second inside rollouts.

use pursuit_env::{
    Action, AllocationRule, Allocator, Cell, Policy, Rules, Scenario, SimRng, State,
};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The heuristic policies by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Heuristic {
    /// Uniform over the available actions.
    Random,
    /// Greedy towards the closest free fly.
    Closest,
    /// Greedy towards the fly the Hungarian allocation assigns.
    HungarianGreedy,
}

impl Heuristic {
    /// Every heuristic.
    pub const ALL: [Heuristic; 3] = [
        Heuristic::Random,
        Heuristic::Closest,
        Heuristic::HungarianGreedy,
    ];

    /// The name used in configuration files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Heuristic::Random => "random",
            Heuristic::Closest => "closest",
            Heuristic::HungarianGreedy => "hungarian-greedy",
        }
    }

    /// The heuristic with this name.
    pub fn from_name(name: &str) -> Option<Heuristic> {
        Heuristic::ALL.into_iter().find(|h| h.name() == name)
    }

    /// A fresh policy.
    pub fn policy(self) -> Box<dyn Policy + Send> {
        match self {
            Heuristic::Random => Box::new(RandomPolicy),
            Heuristic::Closest => Box::new(ClosestPolicy),
            Heuristic::HungarianGreedy => Box::new(HungarianGreedy::default()),
        }
    }
}

/// The greedy step: for each available action in index order, the Manhattan
/// distance from the cell it leads to (off the grid: infinite; other spiders
/// are ignored) to the nearest of `targets`; the smallest wins, ties going to
/// the lowest action index. With no targets (or no action that stays on the
/// grid), the first action, `Up`, even where it leaves the grid.
#[inline]
pub fn greedy_action(
    rules: &Rules,
    from: Cell,
    targets: impl Iterator<Item = Cell> + Clone,
) -> Action {
    let mut best = (u32::MAX, Action::Up);
    for &action in Action::available(rules) {
        let Some(next) = from.step(action, rules) else {
            continue;
        };
        let nearest = targets
            .clone()
            .map(|t| next.manhattan(t))
            .min()
            .unwrap_or(u32::MAX);
        if nearest < best.0 {
            best = (nearest, action);
        }
    }
    best.1
}

/// Spider `spider`'s `closest` action in `state`.
#[inline]
pub fn closest_action(rules: &Rules, state: &State, spider: usize) -> Action {
    let free = state
        .flies
        .iter()
        .zip(&state.active)
        .filter_map(|(&f, &a)| a.then_some(f));
    greedy_action(rules, state.spiders[spider], free)
}

/// Uniformly random actions.
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomPolicy;

impl Policy for RandomPolicy {
    fn act(&mut self, scenario: &Scenario, _: &State, rng: &mut SimRng, actions: &mut [Action]) {
        let available = Action::available(scenario.rules());
        for action in actions {
            *action = available[rng.random_range(0..available.len())];
        }
    }
}

/// Every spider steps greedily towards its closest free fly ([`greedy_action`]);
/// with every fly captured, every spider chooses `Up`.
#[derive(Clone, Copy, Debug, Default)]
pub struct ClosestPolicy;

impl Policy for ClosestPolicy {
    fn act(&mut self, scenario: &Scenario, state: &State, _: &mut SimRng, actions: &mut [Action]) {
        for (i, action) in actions.iter_mut().enumerate() {
            *action = closest_action(scenario.rules(), state, i);
        }
    }
}

/// Every spider steps greedily towards the fly that the Hungarian allocation
/// of SPEC section 3 assigns it, computed on the state at the start of the step;
/// with every fly captured, every spider chooses `Up`.
#[derive(Clone, Debug, Default)]
pub struct HungarianGreedy {
    allocator: Allocator,
    allocation: Vec<Option<usize>>,
}

impl Policy for HungarianGreedy {
    fn act(&mut self, scenario: &Scenario, state: &State, _: &mut SimRng, actions: &mut [Action]) {
        self.allocation.resize(state.spiders.len(), None);
        self.allocator
            .allocate(state, AllocationRule::Hungarian, &mut self.allocation);
        for (i, action) in actions.iter_mut().enumerate() {
            let target = self.allocation[i].map(|j| state.flies[j]);
            *action = greedy_action(scenario.rules(), state.spiders[i], target.into_iter());
        }
    }
}

#[cfg(test)]
mod tests;
