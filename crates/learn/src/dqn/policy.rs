//! A trained DQN model as a [`Policy`]: every spider acts greedily on its
//! own local observation (SPEC section 5), all spiders in one batched
//! forward pass.

use burn::tensor::Device;
use pursuit_env::{Action, Observer, Policy, Scenario, SimRng, State};

use super::model::{DqnModel, QShape};
use crate::common::folder::OtherRules;
use crate::common::inference::{HostSlotMlp, forward_either};
use crate::common::network::{SlotMlp, argmax};
use crate::error::LearnError;

/// See the module documentation. Built by [`DqnModel::policy`]; it ignores
/// the generator it is given (greedy actions, ties to the lowest index).
#[derive(Debug, Clone)]
pub struct DqnPolicy {
    net: SlotMlp,
    /// The networks on the host, where they compute Burn's bits there.
    host_net: Option<HostSlotMlp>,
    shape: QShape,
    device: Device,
    observer: Observer,
    obs: Vec<f32>,
}

impl DqnModel {
    /// A greedy policy for `scenario`, or why the model cannot serve it (see
    /// [`ModelSpec::check`](super::model::ModelSpec::check)).
    pub fn policy(&self, scenario: &Scenario) -> Result<DqnPolicy, LearnError> {
        self.policy_with(scenario, OtherRules::Refuse)
    }

    /// [`DqnModel::policy`], serving other rules if `other_rules` allows it
    /// (see [`ModelSpec::check_with`](super::model::ModelSpec::check_with)).
    pub fn policy_with(
        &self,
        scenario: &Scenario,
        other_rules: OtherRules,
    ) -> Result<DqnPolicy, LearnError> {
        self.spec.check_with(scenario, other_rules)?;
        let observer = self.spec.observer(*scenario)?;
        Ok(DqnPolicy {
            net: self.net.clone(),
            host_net: HostSlotMlp::new(&self.net),
            shape: self.shape.clone(),
            device: self.device(),
            obs: vec![0.0; scenario.spiders() * observer.local_len()],
            observer,
        })
    }
}

impl Policy for DqnPolicy {
    fn act(
        &mut self,
        _scenario: &Scenario,
        state: &State,
        _rng: &mut SimRng,
        actions: &mut [Action],
    ) {
        let n = self.shape.spiders();
        let len = self.observer.local_len();
        for i in 0..n {
            self.observer
                .write_local(state, i, &mut self.obs[i * len..(i + 1) * len]);
        }
        let q = forward_either(
            &self.net,
            self.host_net.as_ref(),
            &self.obs,
            [n, 1, len],
            &self.device,
        );
        let a = self.shape.actions();
        for (i, action) in actions.iter_mut().enumerate() {
            *action = Action::ALL[argmax(&q[i * a..(i + 1) * a])];
        }
    }
}
