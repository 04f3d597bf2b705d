//! The optimal action table as a policy, and queries on a solution.

use std::sync::Arc;

use pursuit_env::{Action, Policy, Scenario, SimRng, State};

use crate::error::ExactError;
use crate::model::Scratch;
use crate::solve::{Solution, Solved};

/// The optimal policy of a [`Solution`], for the scenario it was solved for:
/// in every state, the joint action with the smallest expected remaining time
/// (ties to the lowest joint action number in the stored frame).
///
/// It shares the solution's tables (cloning is cheap) and can be boxed as a
/// `Box<dyn Policy + Send>` for the Monte-Carlo evaluator.
pub struct OptimalPolicy {
    solved: Arc<Solved>,
    scratch: Scratch,
}

impl Clone for OptimalPolicy {
    fn clone(&self) -> Self {
        OptimalPolicy {
            solved: Arc::clone(&self.solved),
            scratch: self.solved.model.scratch(),
        }
    }
}

impl std::fmt::Debug for OptimalPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OptimalPolicy")
            .field("scenario", &self.solved.model.scenario)
            .finish_non_exhaustive()
    }
}

impl Solution {
    /// The optimal policy, checked against the scenario it will be used on:
    /// an error unless `scenario` is the one solved.
    pub fn policy(&self, scenario: &Scenario) -> Result<OptimalPolicy, ExactError> {
        self.check(scenario)?;
        Ok(OptimalPolicy {
            solved: Arc::clone(&self.solved),
            scratch: self.solved.model.scratch(),
        })
    }

    /// The optimal expected number of steps to capture every free fly from
    /// `state` (0 when none is free). `t` is ignored.
    pub fn value(&self, state: &State) -> Result<f64, ExactError> {
        state.check(&self.scenario)?;
        let space = &self.solved.model.space;
        let (index, _) = space.canonical(&space.pieces_of(state));
        Ok(self.solved.v[index as usize])
    }

    /// The optimal actions in `state` (one per spider), as the policy plays them.
    pub fn actions(&self, state: &State) -> Result<Vec<Action>, ExactError> {
        state.check(&self.scenario)?;
        let mut scratch = self.solved.model.scratch();
        let mut actions = vec![Action::Up; self.scenario.spiders()];
        self.solved.act(&mut scratch, state, &mut actions);
        Ok(actions)
    }

    fn check(&self, scenario: &Scenario) -> Result<(), ExactError> {
        if *scenario != self.scenario {
            return Err(ExactError::ScenarioMismatch {
                solved: format!("{:?}", self.scenario),
                given: format!("{scenario:?}"),
            });
        }
        Ok(())
    }
}

impl Solved {
    /// The optimal actions in a real-frame state with at least one free fly.
    fn act(&self, scratch: &mut Scratch, state: &State, actions: &mut [Action]) {
        let model = &self.model;
        let space = &model.space;
        let pieces = space.pieces_of(state);
        if pieces.k == 0 {
            actions.fill(Action::Up);
            return;
        }
        // Look the action up in the stored frame, then turn it back.
        let (index, e) = space.canonical(&pieces);
        model.set_joint(scratch, self.greedy[index as usize] as usize);
        let back = space.group.inverse(e);
        for (out, &a) in actions.iter_mut().zip(&scratch.actions) {
            *out = space.group.action(back, a);
        }
    }
}

impl Policy for OptimalPolicy {
    /// # Panics
    ///
    /// If `scenario` is not the one solved: the table means nothing elsewhere
    /// ([`Solution::policy`] checks this up front).
    fn act(&mut self, scenario: &Scenario, state: &State, _: &mut SimRng, actions: &mut [Action]) {
        assert!(
            *scenario == self.solved.model.scenario,
            "an OptimalPolicy solved for {:?} was used on {scenario:?}",
            self.solved.model.scenario
        );
        self.solved.act(&mut self.scratch, state, actions);
    }
}
