//! The planner: agent-by-agent and joint rollout over a base policy.

use std::collections::HashSet;

use pursuit_env::{Action, Cell, Policy, Scenario, SimRng, State};
use rand::{RngCore, SeedableRng};

use crate::config::{JOINT_MAX_SPIDERS, RolloutConfig, Search, ValidRolloutConfig};
use crate::error::RolloutError;
use crate::simulate::{Simulator, copy_state};

/// Bertsekas's rollout planner as a [`Policy`]; see the crate documentation
/// for the algorithm, the tie-break and the terminal estimate.
///
/// It keeps no memory between decisions beyond reused buffers (and a
/// generator for the flies of deduplication probes, whose flies nobody
/// reads), so [`Policy::reset`] has nothing to clear and a planner reused
/// across episodes decides exactly as a fresh one.
///
/// On a finished state (every fly captured, or `t = max_steps`) it returns
/// the base policy's actions (`Up` for every spider when no fly is free) and
/// draws nothing from the generator.
#[derive(Clone, Debug)]
pub struct Rollout {
    config: ValidRolloutConfig,
    scenario: Scenario,
    scorer: Scorer,
    /// Every spider's base action at the decision's state.
    base: Vec<Action>,
    /// The joint first step being built or scored.
    joint: Vec<Action>,
    /// The best joint first step so far (joint search).
    best: Vec<Action>,
    /// Spider-phase outcomes already scored, for deduplication.
    seen_cells: Vec<Cell>,
    seen_joint: HashSet<u128>,
}

/// The `K` sample generators of one decision and the simulator they drive.
#[derive(Clone, Debug)]
struct Scorer {
    sim: Simulator,
    samples: Vec<SimRng>,
    /// The working copy of a sample generator.
    rng: SimRng,
    /// Fly moves for probes, whose flies nobody looks at.
    probe_rng: SimRng,
    /// A lower bound on any one simulation's cost from the decision's state.
    lower_bound: u64,
    /// Whether hopeless candidates are abandoned early (always, except in
    /// the test that checks this changes no decision).
    prune: bool,
}

impl Rollout {
    /// A planner for `scenario`; fails only for `search = "joint"` with more
    /// than [`JOINT_MAX_SPIDERS`] spiders.
    pub fn new(config: ValidRolloutConfig, scenario: &Scenario) -> Result<Rollout, RolloutError> {
        check_scenario(config.get(), scenario)?;
        let n = scenario.spiders();
        Ok(Rollout {
            scorer: Scorer {
                sim: Simulator::new(config.get(), scenario),
                samples: Vec::with_capacity(config.get().samples as usize),
                rng: SimRng::seed_from_u64(0),
                probe_rng: SimRng::seed_from_u64(0),
                lower_bound: 1,
                prune: true,
            },
            config,
            scenario: *scenario,
            base: vec![Action::Up; n],
            joint: vec![Action::Up; n],
            best: vec![Action::Up; n],
            seen_cells: Vec::with_capacity(Action::ALL.len()),
            seen_joint: HashSet::new(),
        })
    }

    /// Turns pruning off, for the test that checks it changes no decision.
    #[cfg(test)]
    pub(crate) fn without_pruning(mut self) -> Rollout {
        self.scorer.prune = false;
        self
    }

    /// The configuration in use.
    pub fn config(&self) -> &RolloutConfig {
        self.config.get()
    }

    /// Spider `i`'s choice, earlier spiders fixed in `self.joint` and later
    /// ones on their base actions. `incumbent` is the score of `self.joint`
    /// with spider `i` on its base action, when an earlier spider already
    /// computed it. Returns the chosen action's score.
    fn decide_spider(&mut self, state: &State, i: usize, incumbent: Option<u64>) -> u64 {
        let scenario = self.scenario;
        let base = self.base[i];
        self.joint[i] = base;
        let base_cell = self.scorer.probe(&scenario, state, &self.joint)[i];
        let incumbent = incumbent.unwrap_or_else(|| {
            let exact = self.scorer.score(&scenario, state, &self.joint, u64::MAX);
            exact.expect("an unbounded score is never cut short")
        });
        let mut best = (incumbent, base);
        self.seen_cells.clear();
        self.seen_cells.push(base_cell);
        for &action in Action::available(scenario.rules()) {
            if action == base {
                continue;
            }
            self.joint[i] = action;
            let cell = self.scorer.probe(&scenario, state, &self.joint)[i];
            if self.seen_cells.contains(&cell) {
                continue;
            }
            self.seen_cells.push(cell);
            if let Some(score) = self.scorer.score(&scenario, state, &self.joint, best.0) {
                best = (score, action);
            }
        }
        self.joint[i] = best.1;
        best.0
    }

    fn agent_by_agent(&mut self, state: &State) {
        self.joint.copy_from_slice(&self.base);
        let mut incumbent = None;
        for i in 0..self.joint.len() {
            incumbent = Some(self.decide_spider(state, i, incumbent));
        }
    }

    fn joint_search(&mut self, state: &State) {
        let scenario = self.scenario;
        let available = Action::available(scenario.rules());
        self.joint.copy_from_slice(&self.base);
        let mut best_score = self
            .scorer
            .score(&scenario, state, &self.joint, u64::MAX)
            .expect("an unbounded score is never cut short");
        self.best.copy_from_slice(&self.base);
        self.seen_joint.clear();
        self.seen_joint
            .insert(cells_key(self.scorer.probe(&scenario, state, &self.joint)));
        let n = self.joint.len() as u32;
        for index in 0..available.len().pow(n) {
            decode(index, available, &mut self.joint);
            if self.joint == self.base
                || !self.seen_joint.insert(cells_key(self.scorer.probe(
                    &scenario,
                    state,
                    &self.joint,
                )))
            {
                continue;
            }
            if let Some(score) = self.scorer.score(&scenario, state, &self.joint, best_score) {
                best_score = score;
                self.best.copy_from_slice(&self.joint);
            }
        }
        self.joint.copy_from_slice(&self.best);
    }
}

fn check_scenario(config: &RolloutConfig, scenario: &Scenario) -> Result<(), RolloutError> {
    if config.search == Search::Joint && scenario.spiders() > JOINT_MAX_SPIDERS {
        return Err(RolloutError::JointTooLarge {
            spiders: scenario.spiders(),
            actions: scenario.rules().action_count(),
            limit: JOINT_MAX_SPIDERS,
        });
    }
    Ok(())
}

/// Joint action number `index`, lexicographic with spider 0 most significant.
fn decode(mut index: usize, available: &[Action], joint: &mut [Action]) {
    for slot in joint.iter_mut().rev() {
        *slot = available[index % available.len()];
        index /= available.len();
    }
}

/// The spiders' cells after a step's spider phase as one number (cells have
/// sides below 1024, so 20 bits each; at most four spiders).
fn cells_key(cells: &[Cell]) -> u128 {
    cells.iter().fold(0u128, |key, c| {
        (key << 20) | (u128::from(c.y) << 10) | u128::from(c.x)
    })
}

impl Scorer {
    /// Seeds the `K` sample generators of a decision from `rng`.
    fn draw(&mut self, scenario: &Scenario, state: &State, samples: u32, rng: &mut SimRng) {
        self.lower_bound = self.sim.lower_bound(scenario, state);
        self.samples.clear();
        self.samples.extend((0..samples).map(|_| {
            let mut sample = SimRng::seed_from_u64(rng.next_u64());
            // Drawing once makes the generator compute its first block now,
            // so the copies every simulation starts from have it buffered.
            sample.next_u32();
            sample
        }));
    }

    /// The summed cost of `joint` then the base policy over the `K` samples,
    /// each sample replaying the same fly randomness for every candidate, if
    /// it is below `bound`; `None` as soon as it cannot be. Every sample costs
    /// at least `self.lower_bound`, so the candidates that cannot beat the
    /// best so far are abandoned early without changing any decision.
    fn score(
        &mut self,
        scenario: &Scenario,
        state: &State,
        joint: &[Action],
        bound: u64,
    ) -> Option<u64> {
        let k = self.samples.len() as u64;
        let limit = if self.prune { bound } else { u64::MAX };
        let mut total = 0;
        for (done, sample) in (0..).zip(&self.samples) {
            // What this sample may cost for the total to stay below `bound`.
            let rest = (k - done - 1) * self.lower_bound;
            let budget = limit.saturating_sub(total + rest);
            if budget <= self.lower_bound {
                return None;
            }
            self.rng.clone_from(sample);
            total += self
                .sim
                .run(scenario, state, joint, &mut self.rng, budget)?;
        }
        (total < bound).then_some(total)
    }

    /// The spiders' cells after `joint`'s spider phase: two first steps with
    /// the same cells lead to the same futures.
    fn probe(&mut self, scenario: &Scenario, state: &State, joint: &[Action]) -> &[Cell] {
        copy_state(&mut self.sim.state, state);
        self.sim.step(scenario, joint, &mut self.probe_rng);
        &self.sim.state.spiders
    }
}

impl Policy for Rollout {
    fn act(
        &mut self,
        scenario: &Scenario,
        state: &State,
        rng: &mut SimRng,
        actions: &mut [Action],
    ) {
        if *scenario != self.scenario {
            // Built for another scenario: start afresh (a joint search beyond
            // its spider limit cannot serve it).
            *self = Rollout::new(self.config, scenario).unwrap_or_else(|e| panic!("{e}"));
        }
        self.scorer.sim.base.act(scenario, state, &mut self.base);
        if state.is_over(scenario.rules()) {
            actions.copy_from_slice(&self.base);
            return;
        }
        let config = *self.config.get();
        self.scorer.draw(scenario, state, config.samples, rng);
        match config.search {
            Search::AgentByAgent => self.agent_by_agent(state),
            Search::Joint => self.joint_search(state),
        }
        actions.copy_from_slice(&self.joint);
    }
}
