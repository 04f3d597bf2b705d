//! One world with the allocation and the reward a learner sees.

use pursuit_env::{
    Action, AllocationRule, Allocator, EnvError, ObsConfig, Observer, Scenario, SimRng, State,
    Status, StepReport, step,
};
use pursuit_reward::{RewardConfig, RewardTracker};
use rand::SeedableRng;

/// A scenario's world, its generator, its reward memory and the allocation of
/// its current state.
///
/// The order of one step is fixed here once for every consumer: the
/// allocation of the state at the start of the step (computed when that state
/// was reached) feeds the observation and the proximity reward; the step
/// moves the pieces; the rewards are computed from its report; the allocation
/// of the new state is computed for the next observation.
#[derive(Clone, Debug)]
pub struct World {
    scenario: Scenario,
    observer: Observer,
    reward: RewardConfig,
    rule: AllocationRule,
    state: State,
    rng: SimRng,
    report: StepReport,
    tracker: RewardTracker,
    allocator: Allocator,
    allocation: Vec<Option<usize>>,
    rewards: Vec<f32>,
    team_reward: f32,
}

impl World {
    /// A world of `scenario` reset with `seed` (see [`World::reset`]), whose
    /// observations follow `obs` and whose rewards follow `reward`.
    pub fn new(
        scenario: Scenario,
        obs: ObsConfig,
        reward: RewardConfig,
        seed: u64,
    ) -> Result<World, EnvError> {
        let observer = Observer::new(scenario, obs)?;
        let n = scenario.spiders();
        let mut world = World {
            scenario,
            observer,
            reward,
            rule: reward.scheme.allocation(),
            state: State::random(&scenario, &mut SimRng::seed_from_u64(seed)),
            rng: SimRng::seed_from_u64(seed),
            report: StepReport::new(&scenario),
            tracker: RewardTracker::new(&scenario),
            allocator: Allocator::new(),
            allocation: vec![None; n],
            rewards: vec![0.0; n],
            team_reward: 0.0,
        };
        world.reset(seed);
        Ok(world)
    }

    /// Starts a new episode: the initial state and every fly move after it
    /// are drawn from one generator seeded with `seed`, exactly as
    /// `pursuit_env::Env::reset` and the evaluation's episodes do, so a seed
    /// fixes the same episode everywhere.
    pub fn reset(&mut self, seed: u64) {
        self.rng = SimRng::seed_from_u64(seed);
        self.state = State::random(&self.scenario, &mut self.rng);
        self.tracker.reset(&self.state);
        self.rewards.fill(0.0);
        self.team_reward = 0.0;
        self.allocate();
    }

    fn allocate(&mut self) {
        self.allocator
            .allocate(&self.state, self.rule, &mut self.allocation);
    }

    /// One step with one action per spider; the rewards are then in
    /// [`World::rewards`] and the events in [`World::report`]. Fails, changing
    /// nothing, on a wrong action count, on `Stay` under rules without it and
    /// after the episode has ended.
    pub fn step(&mut self, actions: &[Action]) -> Result<Status, EnvError> {
        let status = step(
            &self.scenario,
            &mut self.state,
            actions,
            &mut self.rng,
            &mut self.report,
        )?;
        self.tracker.reward(
            &self.reward,
            &self.scenario,
            &self.report,
            &self.state,
            &self.allocation,
            &mut self.rewards,
        );
        self.team_reward += self.rewards.iter().sum::<f32>();
        self.allocate();
        Ok(status)
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The encoder (lengths of the observations).
    pub fn observer(&self) -> &Observer {
        &self.observer
    }

    /// The reward definition.
    pub fn reward_config(&self) -> &RewardConfig {
        &self.reward
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The last step's events (meaningless before the first step).
    pub fn report(&self) -> &StepReport {
        &self.report
    }

    /// Each spider's allocated fly in the current state (`None` once every
    /// fly is captured).
    pub fn allocation(&self) -> &[Option<usize>] {
        &self.allocation
    }

    /// Each spider's reward in the last step (zeros after a reset).
    pub fn rewards(&self) -> &[f32] {
        &self.rewards
    }

    /// The team reward of the episode so far.
    pub fn team_reward(&self) -> f32 {
        self.team_reward
    }

    /// The episode's status (`Running` until a step ends it).
    pub fn status(&self) -> Status {
        let rules = self.scenario.rules();
        if self.state.all_captured() {
            Status::Terminated
        } else if self.state.t >= rules.max_steps {
            Status::Truncated
        } else {
            Status::Running
        }
    }

    /// Spider `agent`'s actor observation (`Observer::write_agent`).
    pub fn write_agent(&self, agent: usize, out: &mut [f32]) {
        self.observer
            .write_agent(&self.state, &self.allocation, agent, out);
    }

    /// Spider `agent`'s local observation (`Observer::write_local`).
    pub fn write_local(&self, agent: usize, out: &mut [f32]) {
        self.observer.write_local(&self.state, agent, out);
    }

    /// The global state (`Observer::write_global`).
    pub fn write_global(&self, out: &mut [f32]) {
        self.observer
            .write_global(&self.state, &self.allocation, out);
    }

    /// Checks one action per spider, each allowed by the rules, without
    /// stepping: what [`World::step`] would refuse, for callers that must
    /// refuse a whole batch before stepping any copy.
    pub fn check_actions(&self, actions: &[Action]) -> Result<(), EnvError> {
        let n = self.scenario.spiders();
        if actions.len() != n {
            return Err(EnvError::ActionCount {
                expected: n,
                got: actions.len(),
            });
        }
        if !self.scenario.rules().stay
            && let Some(spider) = actions.iter().position(|&a| a == Action::Stay)
        {
            return Err(EnvError::StayNotAllowed { spider });
        }
        Ok(())
    }
}
