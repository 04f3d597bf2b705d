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
//!
//! Under a fly mix, every count gets an equal share of the environment
//! steps: each reset gives the copy the count with the fewest steps so far
//! (ties: the count fewest other copies are running, then the smallest
//! count). The choice depends only on the steps taken, so it is as
//! deterministic as the rest; the shares differ from equal by at most the
//! steps of the episodes under way (`envs · max_steps`), whatever the
//! episode lengths.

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

/// One fly count of the mix: its scenario, its encoder and its share so far.
#[derive(Clone, Debug)]
struct MixCount {
    scenario: Scenario,
    observer: Observer,
    /// Environment steps taken with this count.
    steps: u64,
    /// Copies running an episode with this count.
    running: usize,
}

/// One environment copy with its episode memory.
#[derive(Clone, Debug)]
struct Slot {
    /// Index of this copy's fly count in the mix.
    count: usize,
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
    mix: Vec<MixCount>,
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

    /// `envs` copies of `scenario` whose episodes draw their fly counts
    /// from `fly_counts` (all of them `scenario`'s count when `fly_counts`
    /// is empty) so that every count gets an equal share of the steps (see
    /// the module documentation), and one learner trains on a mix of fly
    /// counts. The observation's fly slots (`obs.max_flies`, else
    /// `scenario`'s count) must hold the largest count.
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
        let slots = ObsConfig {
            max_flies: Some(observer.max_flies()),
            ..obs
        };
        let counts = match fly_counts {
            [] => &[scenario.flies()][..],
            counts => counts,
        };
        let mut mix = Vec::with_capacity(counts.len());
        for &flies in counts {
            let copy = Scenario::new(*scenario.rules(), n, flies)?;
            mix.push(MixCount {
                scenario: copy,
                observer: Observer::new(copy, slots)?,
                steps: 0,
                running: 0,
            });
        }
        let first = mix[0].scenario;
        let copies = (0..envs)
            .map(|_| Slot {
                count: 0,
                scenario: first,
                observer: mix[0].observer.clone(),
                report: StepReport::new(&first),
                state: State::random(&first, &mut SimRng::seed_from_u64(0)),
                rng: SimRng::seed_from_u64(0),
                tracker: RewardTracker::new(&first),
                allocation: vec![None; n],
                episodes: 0,
                reward: 0.0,
            })
            .collect();
        let mut venv = VecEnv {
            scenario,
            observer,
            reward,
            rule: reward.scheme.allocation(),
            allocator: Allocator::new(),
            rewards: vec![0.0; n],
            mix,
            copies,
            seed,
        };
        for e in 0..envs {
            venv.reset(e);
        }
        Ok(venv)
    }

    /// Starts copy `e`'s next episode, with the fly count that has had the
    /// fewest steps (see the module documentation).
    fn reset(&mut self, e: usize) {
        let copy = &mut self.copies[e];
        if copy.episodes > 0 {
            self.mix[copy.count].running -= 1;
        }
        let count = (0..self.mix.len())
            .min_by_key(|&c| (self.mix[c].steps, self.mix[c].running, c))
            .expect("a mix has at least one count");
        self.mix[count].running += 1;
        if count != copy.count {
            let next = &self.mix[count];
            copy.count = count;
            copy.scenario = next.scenario;
            copy.observer = next.observer.clone();
            copy.report = StepReport::new(&next.scenario);
            copy.tracker = RewardTracker::new(&next.scenario);
        }
        copy.rng = SimRng::seed_from_u64(episode_seed(self.seed, e, copy.episodes));
        copy.episodes += 1;
        copy.state = State::random(&copy.scenario, &mut copy.rng);
        copy.tracker.reset(&copy.state);
        copy.reward = 0.0;
        self.allocator
            .allocate(&copy.state, self.rule, &mut copy.allocation);
    }

    /// Environment steps taken so far with each fly count of the mix, as
    /// `(flies, steps)` in the mix's order (one entry without a mix).
    pub fn steps_per_fly_count(&self) -> Vec<(usize, u64)> {
        self.mix
            .iter()
            .map(|m| (m.scenario.flies(), m.steps))
            .collect()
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
    /// goes to `final_global[e · global_len ..]` (for a critic that
    /// bootstraps truncations; MAPPO's sees the time and does not) before
    /// the copy resets; finished episodes are appended to `finished`.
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
            self.mix[copy.count].steps += 1;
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

#[cfg(test)]
mod tests {
    use pursuit_env::Rules;
    use rand::Rng;

    use super::*;

    /// Steps `venv` `steps` times with uniformly random actions.
    fn drive(venv: &mut VecEnv, steps: usize) {
        let (n, e) = (venv.scenario().spiders(), venv.len());
        let mut rng = SimRng::seed_from_u64(7);
        let mut actions = vec![Action::Up; n * e];
        let (mut rewards, mut status) = (vec![0.0; n * e], vec![Status::Running; e]);
        let mut last = vec![0.0; n * e * venv.observer().local_len()];
        let mut finished = Vec::new();
        for _ in 0..steps {
            for a in &mut actions {
                *a = Action::ALL[rng.random_range(0..4)];
            }
            venv.step_local(
                &actions,
                &mut rewards,
                &mut status,
                &mut last,
                &mut finished,
            )
            .unwrap();
        }
    }

    /// 16 copies and ten fly counts: the old rule (copy `e` has count
    /// `e % 10`) gave counts 1–6 two copies each and 7–10 one, 12.5% and
    /// 6.25% of the steps.
    #[test]
    fn every_count_of_a_mix_gets_an_equal_share_of_the_steps() {
        let rules = Rules {
            max_steps: 20,
            ..Rules::default()
        };
        let scenario = Scenario::new(rules, 1, 10).unwrap();
        let mix: Vec<usize> = (1..=10).collect();
        let obs = ObsConfig::default();
        let (envs, per_env) = (16, 5000);
        let mut venv =
            VecEnv::with_fly_counts(scenario, &mix, obs, RewardConfig::default(), envs, 3).unwrap();
        drive(&mut venv, per_env);
        let shares = venv.steps_per_fly_count();
        let total: u64 = shares.iter().map(|(_, s)| s).sum();
        assert_eq!(total, (envs * per_env) as u64);
        assert_eq!(
            shares.iter().map(|(f, _)| *f).collect::<Vec<_>>(),
            mix,
            "in the mix's order"
        );
        // A count is chosen only while it has the fewest steps, so no count
        // leads the least-trained one by more than the episodes under way:
        // `envs · max_steps` steps, here 0.4% of the run.
        let bound = envs as u64 * u64::from(rules.max_steps);
        let (least, most) = shares
            .iter()
            .fold((u64::MAX, 0), |(lo, hi), &(_, s)| (lo.min(s), hi.max(s)));
        assert!(most - least <= bound, "{shares:?}");
    }

    #[test]
    fn without_a_mix_every_copy_has_the_scenarios_count() {
        let scenario = Scenario::new(Rules::default(), 2, 3).unwrap();
        let obs = ObsConfig::default();
        let mut venv = VecEnv::new(scenario, obs, RewardConfig::default(), 4, 1).unwrap();
        drive(&mut venv, 100);
        assert_eq!(venv.steps_per_fly_count(), [(3, 400)]);
    }
}
