//! The interface every method implements: heuristics, planners and learned
//! policies alike.

use crate::SimRng;
use crate::rules::Scenario;
use crate::state::{Action, State};

/// Chooses every spider's action from the state at the start of a step.
///
/// A policy sees the whole state; policies that should see less (independent
/// learners) restrict themselves. Randomness comes only from `rng`, which the
/// caller seeds, so a policy is deterministic given its inputs.
pub trait Policy {
    /// Writes one action per spider into `actions` (whose length is the
    /// scenario's spider count). Every action must be available under the
    /// scenario's rules.
    fn act(&mut self, scenario: &Scenario, state: &State, rng: &mut SimRng, actions: &mut [Action]);

    /// Called before every episode, so that a policy with memory can clear it.
    fn reset(&mut self, _scenario: &Scenario) {}
}

impl<P: Policy + ?Sized> Policy for Box<P> {
    fn act(
        &mut self,
        scenario: &Scenario,
        state: &State,
        rng: &mut SimRng,
        actions: &mut [Action],
    ) {
        (**self).act(scenario, state, rng, actions);
    }

    fn reset(&mut self, scenario: &Scenario) {
        (**self).reset(scenario);
    }
}
