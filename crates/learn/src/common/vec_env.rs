//! `E` copies of one scenario stepped in lockstep, writing every observation
//! into flat buffers laid out for one batched forward pass.
//!
//! Two modes share one step: MAPPO's ([`VecEnv::observe`], [`VecEnv::step`]:
//! actor observations and global states) and the independent learners'
//! ([`VecEnv::observe_local`], [`VecEnv::step_local`]: local observations
//! only, SPEC section 5's view for DQN).
//!
//! Observations, allocations and rewards come from `pursuit-env` and
//! `pursuit-reward`; this module only arranges them. Each copy resets itself
//! when its episode ends (terminated or truncated), from a seed derived from
//! the run seed, the copy's index and its episode count, so a run is a pure
//! function of its seed.

use pursuit_env::{
    Action, AllocationRule, Allocator, ObsConfig, Observer, Scenario, SimRng, State, Status,
    StepReport, step,
};
use pursuit_reward::{RewardConfig, RewardTracker};
use rand::SeedableRng;

use crate::common::seed::episode_seed;
use crate::error::LearnError;

/// A finished episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeStats {
    /// Team reward: the sum over spiders and steps.
    pub reward: f32,
    /// Steps.
    pub length: u32,
    /// Whether every fly was captured.
    pub terminated: bool,
    /// Flies of the episode's scenario (they differ under a fly mix).
    pub flies: usize,
}

/// One environment copy with its episode memory.
#[derive(Clone, Debug)]
struct Slot {
    /// This copy's scenario: the run's, with this copy's fly count.
    scenario: Scenario,
    /// The encoder of this copy's scenario (every copy's has the same lengths).
    observer: Observer,
    report: StepReport,
    state: State,
    rng: SimRng,
    tracker: RewardTracker,
    allocation: Vec<Option<usize>>,
    episodes: u64,
    reward: f32,
}

impl Slot {
    /// Writes this copy's (number `e` of `envs`) local observations into
    /// their agent-major rows of `out` (`[N, E, local_len]`).
    fn write_local(&self, e: usize, envs: usize, out: &mut [f32]) {
        let len = self.observer.local_len();
        for i in 0..self.scenario.spiders() {
            let at = (i * envs + e) * len;
            self.observer
                .write_local(&self.state, i, &mut out[at..at + len]);
        }
    }
}

/// `E` environments of one scenario (optionally with a fly count per copy);
/// see the module documentation.
#[derive(Clone, Debug)]
pub struct VecEnv {
    scenario: Scenario,
    observer: Observer,
    reward: RewardConfig,
    rule: AllocationRule,
    allocator: Allocator,
    rewards: Vec<f32>,
    copies: Vec<Slot>,
    seed: u64,
}

impl VecEnv {
    /// `envs` copies of `scenario`, each reset from its first episode seed.
    pub fn new(
        scenario: Scenario,
        obs: ObsConfig,
        reward: RewardConfig,
        envs: usize,
        seed: u64,
    ) -> Result<VecEnv, LearnError> {
        VecEnv::with_fly_counts(scenario, &[], obs, reward, envs, seed)
    }

    /// `envs` copies of `scenario` where copy `e` has `fly_counts[e % len]`
    /// flies (all of them `scenario`'s count when `fly_counts` is empty),
    /// so that one learner trains on a mix of fly counts. The observation's
    /// fly slots (`obs.max_flies`, else `scenario`'s count) must hold the
    /// largest count.
    pub fn with_fly_counts(
        scenario: Scenario,
        fly_counts: &[usize],
        obs: ObsConfig,
        reward: RewardConfig,
        envs: usize,
        seed: u64,
    ) -> Result<VecEnv, LearnError> {
        let observer = Observer::new(scenario, obs)?;
        let n = scenario.spiders();
        let mut copies = Vec::with_capacity(envs);
        for e in 0..envs {
            let flies = match fly_counts {
                [] => scenario.flies(),
                counts => counts[e % counts.len()],
            };
            let copy = Scenario::new(*scenario.rules(), n, flies)?;
            let obs = ObsConfig {
                max_flies: Some(observer.max_flies()),
                ..obs
            };
            copies.push(Slot {
                scenario: copy,
                observer: Observer::new(copy, obs)?,
                report: StepReport::new(&copy),
                state: State::random(&copy, &mut SimRng::seed_from_u64(0)),
                rng: SimRng::seed_from_u64(0),
                tracker: RewardTracker::new(&copy),
                allocation: vec![None; n],
                episodes: 0,
                reward: 0.0,
            });
        }
        let mut venv = VecEnv {
            scenario,
            observer,
            reward,
            rule: reward.scheme.allocation(),
            allocator: Allocator::new(),
            rewards: vec![0.0; n],
            copies,
            seed,
        };
        for e in 0..envs {
            venv.reset(e);
        }
        Ok(venv)
    }

    fn reset(&mut self, e: usize) {
        let copy = &mut self.copies[e];
        copy.rng = SimRng::seed_from_u64(episode_seed(self.seed, e, copy.episodes));
        copy.episodes += 1;
        copy.state = State::random(&copy.scenario, &mut copy.rng);
        copy.tracker.reset(&copy.state);
        copy.reward = 0.0;
        self.allocator
            .allocate(&copy.state, self.rule, &mut copy.allocation);
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The encoder (lengths of the observations).
    pub fn observer(&self) -> &Observer {
        &self.observer
    }

    /// Number of copies, `E`.
    pub fn len(&self) -> usize {
        self.copies.len()
    }

    /// Whether there are no copies.
    pub fn is_empty(&self) -> bool {
        self.copies.is_empty()
    }

    /// Writes every actor observation, agent-major (`[N, E, agent_len]`: the
    /// layout of a bank with one network per spider), and every global state
    /// (`[E, global_len]`).
    pub fn observe(&self, actor: &mut [f32], global: &mut [f32]) {
        let (a_len, g_len) = (self.observer.agent_len(), self.observer.global_len());
        let envs = self.copies.len();
        for (e, copy) in self.copies.iter().enumerate() {
            for i in 0..self.scenario.spiders() {
                let at = (i * envs + e) * a_len;
                copy.observer.write_agent(
                    &copy.state,
                    &copy.allocation,
                    i,
                    &mut actor[at..at + a_len],
                );
            }
            copy.observer.write_global(
                &copy.state,
                &copy.allocation,
                &mut global[e * g_len..(e + 1) * g_len],
            );
        }
    }

    /// Writes every local observation (`Observer::write_local`: own cell
    /// and the flies, SPEC section 5's view for independent learners),
    /// agent-major (`[N, E, local_len]`).
    pub fn observe_local(&self, local: &mut [f32]) {
        let envs = self.copies.len();
        for (e, copy) in self.copies.iter().enumerate() {
            copy.write_local(e, envs, local);
        }
    }

    /// Steps every copy with its spiders' actions (`actions[e · N + i]`),
    /// writing each spider's reward (`rewards[e · N + i]`) and each copy's
    /// status. Where an episode was truncated, the global state it ended in
    /// goes to `final_global[e · global_len ..]` (for the critic's bootstrap)
    /// before the copy resets; finished episodes are appended to `finished`.
    pub fn step(
        &mut self,
        actions: &[Action],
        rewards: &mut [f32],
        status: &mut [Status],
        final_global: &mut [f32],
        finished: &mut Vec<EpisodeStats>,
    ) -> Result<(), LearnError> {
        self.advance(
            actions,
            rewards,
            status,
            Final::Global(final_global),
            finished,
        )
    }

    /// [`VecEnv::step`] for independent learners: where an episode ended
    /// (terminated or truncated), the local observations it ended in go to
    /// `final_local` (agent-major, `[N, E, local_len]`, only the ended
    /// copies' rows are written) before the copy resets.
    pub fn step_local(
        &mut self,
        actions: &[Action],
        rewards: &mut [f32],
        status: &mut [Status],
        final_local: &mut [f32],
        finished: &mut Vec<EpisodeStats>,
    ) -> Result<(), LearnError> {
        self.advance(
            actions,
            rewards,
            status,
            Final::Local(final_local),
            finished,
        )
    }

    fn advance(
        &mut self,
        actions: &[Action],
        rewards: &mut [f32],
        status: &mut [Status],
        mut last: Final<'_>,
        finished: &mut Vec<EpisodeStats>,
    ) -> Result<(), LearnError> {
        let n = self.scenario.spiders();
        let envs = self.copies.len();
        for e in 0..envs {
            let copy = &mut self.copies[e];
            let outcome = step(
                &copy.scenario,
                &mut copy.state,
                &actions[e * n..(e + 1) * n],
                &mut copy.rng,
                &mut copy.report,
            )?;
            copy.tracker.reward(
                &self.reward,
                &copy.scenario,
                &copy.report,
                &copy.state,
                &copy.allocation,
                &mut self.rewards,
            );
            rewards[e * n..(e + 1) * n].copy_from_slice(&self.rewards);
            copy.reward += self.rewards.iter().sum::<f32>();
            status[e] = outcome;
            if outcome.is_over() {
                finished.push(EpisodeStats {
                    reward: copy.reward,
                    length: copy.state.t,
                    terminated: outcome == Status::Terminated,
                    flies: copy.scenario.flies(),
                });
                match &mut last {
                    Final::Global(out) if outcome == Status::Truncated => {
                        let g_len = self.observer.global_len();
                        self.allocator
                            .allocate(&copy.state, self.rule, &mut copy.allocation);
                        copy.observer.write_global(
                            &copy.state,
                            &copy.allocation,
                            &mut out[e * g_len..(e + 1) * g_len],
                        );
                    }
                    Final::Global(_) => {}
                    Final::Local(out) => copy.write_local(e, envs, out),
                }
                self.reset(e);
            } else {
                self.allocator
                    .allocate(&copy.state, self.rule, &mut copy.allocation);
            }
        }
        Ok(())
    }
}

/// Where [`VecEnv::advance`] writes the observations an episode ended in.
enum Final<'a> {
    /// Global states of truncated episodes, `[E, global_len]`.
    Global(&'a mut [f32]),
    /// Local observations of every ended episode, `[N, E, local_len]`.
    Local(&'a mut [f32]),
}
