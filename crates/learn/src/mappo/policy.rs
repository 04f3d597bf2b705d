//! A trained MAPPO model as a [`Policy`]: every spider's actor acts on its
//! own observation (SPEC section 5) in one batched forward pass.

use burn::tensor::Device;
use pursuit_env::{Action, AllocationRule, Allocator, Observer, Policy, Scenario, SimRng, State};
use serde::{Deserialize, Serialize};

use super::algorithm::{forward_logits, log_softmax_into, sample};
use super::model::{MappoModel, MappoNet, NetShape};
use crate::common::folder::OtherRules;
use crate::common::inference::HostSlotMlp;
use crate::common::network::argmax;
use crate::error::LearnError;

/// How a policy turns action probabilities into an action.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sampling {
    /// The most probable action (ties: lowest index); ignores the generator.
    #[default]
    Greedy,
    /// An action drawn from the actor's distribution with the `SimRng` that
    /// [`Policy::act`] is given.
    Stochastic,
}

impl Sampling {
    /// The index of the action chosen from a row of logits (`logp` is
    /// scratch of the same length).
    pub(crate) fn choose(self, logits: &[f32], logp: &mut [f32], rng: &mut SimRng) -> usize {
        match self {
            Sampling::Greedy => argmax(logits),
            Sampling::Stochastic => {
                log_softmax_into(logits, logp);
                sample(logp, rng)
            }
        }
    }
}

/// See the module documentation. Built by [`MappoModel::policy`].
#[derive(Debug, Clone)]
pub struct MappoPolicy {
    net: MappoNet,
    /// The actors on the host, where they compute Burn's bits there.
    host_actor: Option<HostSlotMlp>,
    shape: NetShape,
    device: Device,
    observer: Observer,
    rule: AllocationRule,
    allocator: Allocator,
    allocation: Vec<Option<usize>>,
    obs: Vec<f32>,
    logp: Vec<f32>,
    sampling: Sampling,
}

impl MappoModel {
    /// A policy for `scenario`, or why the model cannot serve it (see
    /// [`ModelSpec::check`](super::model::ModelSpec::check)).
    pub fn policy(
        &self,
        scenario: &Scenario,
        sampling: Sampling,
    ) -> Result<MappoPolicy, LearnError> {
        self.policy_with(scenario, sampling, OtherRules::Refuse)
    }

    /// [`MappoModel::policy`], serving other rules if `other_rules` allows
    /// it (see [`ModelSpec::check_with`](super::model::ModelSpec::check_with)).
    pub fn policy_with(
        &self,
        scenario: &Scenario,
        sampling: Sampling,
        other_rules: OtherRules,
    ) -> Result<MappoPolicy, LearnError> {
        self.spec.check_with(scenario, other_rules)?;
        let observer = self.spec.observer(*scenario)?;
        let n = scenario.spiders();
        Ok(MappoPolicy {
            net: self.net.clone(),
            host_actor: HostSlotMlp::new(&self.net.actor),
            shape: self.shape.clone(),
            device: self.device(),
            obs: vec![0.0; n * observer.agent_len()],
            observer,
            // The observation shows the allocation the model was trained with.
            rule: self.spec.config.reward.scheme.allocation(),
            allocator: Allocator::new(),
            allocation: vec![None; n],
            logp: vec![0.0; self.shape.actions()],
            sampling,
        })
    }
}

impl MappoPolicy {
    /// The sampling rule.
    pub fn sampling(&self) -> Sampling {
        self.sampling
    }
}

impl Policy for MappoPolicy {
    fn act(
        &mut self,
        _scenario: &Scenario,
        state: &State,
        rng: &mut SimRng,
        actions: &mut [Action],
    ) {
        let n = self.shape.spiders;
        let len = self.observer.agent_len();
        self.allocator
            .allocate(state, self.rule, &mut self.allocation);
        for i in 0..n {
            self.observer.write_agent(
                state,
                &self.allocation,
                i,
                &mut self.obs[i * len..(i + 1) * len],
            );
        }
        let logits = forward_logits(
            &self.net,
            self.host_actor.as_ref(),
            &self.shape,
            &self.obs,
            [n, 1, len],
            &self.device,
        );
        let a = self.shape.actions();
        for (i, action) in actions.iter_mut().enumerate() {
            let row = &logits[i * a..(i + 1) * a];
            *action = Action::ALL[self.sampling.choose(row, &mut self.logp, rng)];
        }
    }
}
