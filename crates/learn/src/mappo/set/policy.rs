//! A set-architecture model as a [`Policy`] for a scenario of any size:
//! every spider's token row in one batched forward pass of the shared actor.

use burn::tensor::{Device, Tensor, TensorData};
use pursuit_env::{Action, AllocationRule, Allocator, Observer, Policy, Scenario, SimRng, State};

use super::SetModel;
use super::net::SetEncoder;
use super::tokens::TokenLayout;
use crate::common::backend::host;
use crate::common::folder::OtherRules;
use crate::error::LearnError;
use crate::mappo::policy::Sampling;

/// See the module documentation. Built by [`SetModel::policy`].
#[derive(Debug, Clone)]
pub struct SetPolicy {
    actor: SetEncoder,
    device: Device,
    observer: Observer,
    layout: TokenLayout,
    rule: AllocationRule,
    allocator: Allocator,
    allocation: Vec<Option<usize>>,
    obs: Vec<f32>,
    tokens: Vec<f32>,
    logp: Vec<f32>,
    actions: usize,
    sampling: Sampling,
}

impl SetModel {
    /// A policy for `scenario` (any spider and fly counts, any grid), or
    /// why the model cannot serve it (another action set, or other dynamics;
    /// see `ModelSpec::check_with`).
    pub fn policy(&self, scenario: &Scenario, sampling: Sampling) -> Result<SetPolicy, LearnError> {
        self.policy_with(scenario, sampling, OtherRules::Refuse)
    }

    /// [`SetModel::policy`], serving other dynamics if `other_rules` allows it.
    pub fn policy_with(
        &self,
        scenario: &Scenario,
        sampling: Sampling,
        other_rules: OtherRules,
    ) -> Result<SetPolicy, LearnError> {
        self.spec.check_with(scenario, other_rules)?;
        let mut switches = self.spec.config.obs;
        // Exactly the scenario's fly slots: the sets need no padding.
        switches.max_flies = None;
        let observer = Observer::new(*scenario, switches.to_obs_config())?;
        let n = scenario.spiders();
        let layout = self.spec.token_layout(n - 1, scenario.flies());
        let actions = scenario.rules().action_count();
        Ok(SetPolicy {
            actor: self.net.actor.clone(),
            device: self.net.device(),
            obs: vec![0.0; observer.agent_len()],
            tokens: vec![0.0; n * layout.len()],
            observer,
            layout,
            rule: self.spec.config.reward.scheme.allocation(),
            allocator: Allocator::new(),
            allocation: vec![None; n],
            logp: vec![0.0; actions],
            actions,
            sampling,
        })
    }
}

impl SetPolicy {
    /// Action logits `[N, actions]` (row-major) of every spider in `state`.
    pub fn logits(&mut self, state: &State) -> Vec<f32> {
        let n = state.spiders.len();
        let width = self.layout.len();
        self.allocator
            .allocate(state, self.rule, &mut self.allocation);
        for i in 0..n {
            self.observer
                .write_agent(state, &self.allocation, i, &mut self.obs);
            self.layout.write_row(
                n,
                i,
                &self.obs,
                None,
                &mut self.tokens[i * width..(i + 1) * width],
            );
        }
        let input = Tensor::<2>::from_data(
            TensorData::new(self.tokens.clone(), [n, width]),
            &self.device,
        );
        host(self.actor.forward(input, &self.layout))
    }
}

impl Policy for SetPolicy {
    fn act(
        &mut self,
        _scenario: &Scenario,
        state: &State,
        rng: &mut SimRng,
        actions: &mut [Action],
    ) {
        let logits = self.logits(state);
        let a = self.actions;
        for (i, action) in actions.iter_mut().enumerate() {
            let row = &logits[i * a..(i + 1) * a];
            *action = Action::ALL[self.sampling.choose(row, &mut self.logp, rng)];
        }
    }
}
