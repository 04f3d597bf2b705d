//! `E` copies of one scenario stepped in lockstep, writing every observation
//! into flat buffers laid out for one batched forward pass.
//!
//! Each copy resets itself when its episode ends (terminated or truncated),
//! from a seed derived from the run seed, the copy's index and its episode
//! count ([`episode_seed`]), so a run is a pure function of its seed.
//! Actions, rewards and statuses are environment-major (`[E, N]`, `[E]`);
//! per-spider observations are written in the [`Layout`] the caller asks
//! for: agent-major (`[N, E, len]`, a bank with one network per spider) or
//! environment-major (`[E, N, len]`, what Python users expect).
//!
//! Under a fly mix, every count gets an equal share of the environment
//! steps: each reset gives the copy the count with the fewest steps so far
//! (ties: the count fewest other copies are running, then the first in the
//! mix). The choice depends only on the steps taken and is made one copy
//! after another, so it is as deterministic as the rest; the shares differ
//! from equal by at most the steps of the episodes under way
//! (`E · max_steps`), whatever the episode lengths.

use pursuit_env::{Action, EnvError, ObsConfig, Observer, Scenario, Status, splitmix64};
use pursuit_reward::RewardConfig;
use rayon::prelude::*;

use crate::world::World;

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

/// Which per-spider encoding to write.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// The actor's observation (`Observer::write_agent`).
    Agent,
    /// The independent learner's local observation (`Observer::write_local`).
    Local,
}

/// How per-spider rows are ordered in a buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// `[N, E, len]`: spider `i`'s rows of every copy are contiguous.
    AgentMajor,
    /// `[E, N, len]`: copy `e`'s rows of every spider are contiguous.
    EnvMajor,
}

/// Whether copies are stepped one after another or on the current rayon
/// pool. The results are the same bit for bit; only the time differs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Exec {
    /// One copy after another on the calling thread.
    #[default]
    Sequential,
    /// Copies in parallel on the current rayon pool.
    Parallel,
}

/// Where [`VecEnv::step`] writes the observations an episode ended in,
/// before the copy resets.
#[derive(Debug)]
pub enum Final<'a> {
    /// Nowhere.
    Discard,
    /// The global states of truncated episodes (for a critic's bootstrap),
    /// `[E, global_len]`; only those copies' rows are written.
    Global(&'a mut [f32]),
    /// The per-spider observations of every ended episode in `view` and
    /// `layout`; only those copies' rows are written.
    Spiders {
        /// The encoding.
        view: View,
        /// The order of the rows.
        layout: Layout,
        /// `E · N · len` entries.
        out: &'a mut [f32],
    },
}

/// The seed of episode `episode` of environment copy `env` in a run seeded
/// `seed`: both indices go through SplitMix64, so copies never replay each
/// other's episodes. It is the training runs' episode stream (stream tag 1
/// of `pursuit-learn`'s seed derivation), so a run's episodes are the same
/// whoever steps them.
pub fn episode_seed(seed: u64, env: usize, episode: u64) -> u64 {
    /// The tag of the episode stream among a run's random streams.
    const EPISODE_STREAM: u64 = 1;
    let stream = splitmix64(splitmix64(seed) ^ EPISODE_STREAM);
    splitmix64(stream ^ (splitmix64(env as u64) ^ episode))
}

/// One copy and the count of its episodes.
#[derive(Clone, Debug)]
struct Copy {
    world: World,
    /// Index of the fly count of its episode in the mix.
    count: usize,
    episodes: u64,
    over: bool,
}

/// One fly count of the mix and its share so far.
#[derive(Clone, Copy, Debug)]
struct MixCount {
    scenario: Scenario,
    /// Environment steps taken with this count.
    steps: u64,
    /// Copies running an episode with this count.
    running: usize,
}

/// `E` environments of one scenario (optionally with a mix of fly counts);
/// see the module documentation.
#[derive(Clone, Debug)]
pub struct VecEnv {
    scenario: Scenario,
    observer: Observer,
    /// The per-copy observation switches (fly slots fixed to the largest count).
    obs: ObsConfig,
    reward: RewardConfig,
    mix: Vec<MixCount>,
    copies: Vec<Copy>,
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
    ) -> Result<VecEnv, EnvError> {
        VecEnv::with_fly_counts(scenario, &[], obs, reward, envs, seed)
    }

    /// `envs` copies of `scenario` whose episodes draw their fly counts
    /// from `fly_counts` (all of them `scenario`'s count when `fly_counts` is
    /// empty) so that every count gets an equal share of the steps (see the
    /// module documentation), and one learner trains on a mix of fly
    /// counts. The observation's fly slots (`obs.max_flies`, else
    /// `scenario`'s count) must hold the largest count.
    pub fn with_fly_counts(
        scenario: Scenario,
        fly_counts: &[usize],
        obs: ObsConfig,
        reward: RewardConfig,
        envs: usize,
        seed: u64,
    ) -> Result<VecEnv, EnvError> {
        let observer = Observer::new(scenario, obs)?;
        let obs = ObsConfig {
            max_flies: Some(observer.max_flies()),
            ..obs
        };
        let counts = match fly_counts {
            [] => &[scenario.flies()][..],
            counts => counts,
        };
        let mut mix = Vec::with_capacity(counts.len());
        for &flies in counts {
            mix.push(MixCount {
                scenario: Scenario::new(*scenario.rules(), scenario.spiders(), flies)?,
                steps: 0,
                running: 0,
            });
        }
        let mut venv = VecEnv {
            scenario,
            observer,
            obs,
            reward,
            mix,
            copies: Vec::with_capacity(envs),
            seed,
        };
        for e in 0..envs {
            let count = venv.next_count();
            let world = World::new(
                venv.mix[count].scenario,
                obs,
                reward,
                episode_seed(seed, e, 0),
            )?;
            venv.copies.push(Copy {
                world,
                count,
                episodes: 1,
                over: false,
            });
        }
        Ok(venv)
    }

    /// The fly count (index into the mix) of the next episode to start: the
    /// one with the fewest steps, then the fewest copies running it, then
    /// the first; counted as running from now on.
    fn next_count(&mut self) -> usize {
        let count = (0..self.mix.len())
            .min_by_key(|&c| (self.mix[c].steps, self.mix[c].running, c))
            .expect("a mix has at least one count");
        self.mix[count].running += 1;
        count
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

    /// The run seed: copy `e`'s episode `k` is seeded with
    /// [`episode_seed`]`(seed, e, k)`.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Number of copies, `E`.
    pub fn len(&self) -> usize {
        self.copies.len()
    }

    /// Whether there are no copies.
    pub fn is_empty(&self) -> bool {
        self.copies.is_empty()
    }

    /// Copy `e`'s world.
    pub fn world(&self, e: usize) -> Option<&World> {
        self.copies.get(e).map(|c| &c.world)
    }

    /// Length of one spider's row in `view`.
    pub fn view_len(&self, view: View) -> usize {
        match view {
            View::Agent => self.observer.agent_len(),
            View::Local => self.observer.local_len(),
        }
    }

    /// Writes every actor observation, agent-major (`[N, E, agent_len]`: the
    /// layout of a bank with one network per spider), and every global state
    /// (`[E, global_len]`).
    pub fn observe(&self, actor: &mut [f32], global: &mut [f32]) {
        self.write_spiders(View::Agent, Layout::AgentMajor, Exec::Sequential, actor);
        self.write_globals(Exec::Sequential, global);
    }

    /// Writes every local observation (`Observer::write_local`: own cell
    /// and the flies, SPEC section 5's view for independent learners),
    /// agent-major (`[N, E, local_len]`).
    pub fn observe_local(&self, local: &mut [f32]) {
        self.write_spiders(View::Local, Layout::AgentMajor, Exec::Sequential, local);
    }

    /// Writes every spider's observation in `view`, rows in `layout`
    /// (`E · N · len` entries).
    pub fn write_spiders(&self, view: View, layout: Layout, exec: Exec, out: &mut [f32]) {
        let len = self.view_len(view);
        let n = self.scenario.spiders();
        assert_eq!(out.len(), self.copies.len() * n * len, "observation buffer");
        match (layout, exec) {
            (Layout::EnvMajor, Exec::Parallel) => out
                .par_chunks_mut(n * len)
                .zip(&self.copies)
                .for_each(|(rows, copy)| copy.write_rows(view, rows)),
            (Layout::EnvMajor, Exec::Sequential) => out
                .chunks_mut(n * len)
                .zip(&self.copies)
                .for_each(|(rows, copy)| copy.write_rows(view, rows)),
            (Layout::AgentMajor, _) => {
                for (e, copy) in self.copies.iter().enumerate() {
                    copy.write_agent_major(view, e, self.copies.len(), out);
                }
            }
        }
    }

    /// Writes every copy's global state (`[E, global_len]`).
    pub fn write_globals(&self, exec: Exec, out: &mut [f32]) {
        let len = self.observer.global_len();
        assert_eq!(out.len(), self.copies.len() * len, "global state buffer");
        let write = |(row, copy): (&mut [f32], &Copy)| copy.world.write_global(row);
        match exec {
            Exec::Parallel => out.par_chunks_mut(len).zip(&self.copies).for_each(write),
            Exec::Sequential => out.chunks_mut(len).zip(&self.copies).for_each(write),
        }
    }

    /// [`VecEnv::advance`] for MAPPO, one copy after another: the global
    /// states of truncated episodes go to `final_global` (`[E, global_len]`).
    pub fn step(
        &mut self,
        actions: &[Action],
        rewards: &mut [f32],
        status: &mut [Status],
        final_global: &mut [f32],
        finished: &mut Vec<EpisodeStats>,
    ) -> Result<(), EnvError> {
        let last = Final::Global(final_global);
        self.advance(actions, rewards, status, last, finished, Exec::Sequential)
    }

    /// [`VecEnv::advance`] for independent learners, one copy after another:
    /// the local observations of every ended episode go to `final_local`
    /// (agent-major, `[N, E, local_len]`).
    pub fn step_local(
        &mut self,
        actions: &[Action],
        rewards: &mut [f32],
        status: &mut [Status],
        final_local: &mut [f32],
        finished: &mut Vec<EpisodeStats>,
    ) -> Result<(), EnvError> {
        let last = Final::Spiders {
            view: View::Local,
            layout: Layout::AgentMajor,
            out: final_local,
        };
        self.advance(actions, rewards, status, last, finished, Exec::Sequential)
    }

    /// Steps every copy with its spiders' actions (`actions[e · N + i]`),
    /// writing each spider's reward (`rewards[e · N + i]`) and each copy's
    /// status. Where an episode ended, the observations it ended in go to
    /// `last` (see [`Final`]) and its statistics are appended to `finished`
    /// (in copy order) before the copy resets. Nothing is stepped when an
    /// action is refused or a buffer has the wrong length.
    pub fn advance(
        &mut self,
        actions: &[Action],
        rewards: &mut [f32],
        status: &mut [Status],
        mut last: Final<'_>,
        finished: &mut Vec<EpisodeStats>,
        exec: Exec,
    ) -> Result<(), EnvError> {
        self.check(actions, rewards, status)?;
        self.check_final(&last)?;
        let n = self.scenario.spiders();
        match exec {
            Exec::Parallel => self
                .copies
                .par_iter_mut()
                .zip(actions.par_chunks(n))
                .zip(rewards.par_chunks_mut(n))
                .zip(status.par_iter_mut())
                .for_each(|(((copy, actions), rewards), status)| {
                    *status = copy.step(actions, rewards);
                }),
            Exec::Sequential => self
                .copies
                .iter_mut()
                .zip(actions.chunks(n))
                .zip(rewards.chunks_mut(n))
                .zip(status.iter_mut())
                .for_each(|(((copy, actions), rewards), status)| {
                    *status = copy.step(actions, rewards);
                }),
        }
        self.record_ended(status, &mut last, finished);
        for e in 0..self.copies.len() {
            let count = self.copies[e].count;
            self.mix[count].steps += 1;
            if self.copies[e].over {
                self.mix[count].running -= 1;
                let next = self.next_count();
                if next != count {
                    // A world of the new count; the reset below draws its episode.
                    let scenario = self.mix[next].scenario;
                    self.copies[e].world = World::new(scenario, self.obs, self.reward, 0)
                        .expect("every count of the mix made a world when the copies were built");
                    self.copies[e].count = next;
                }
            }
        }
        let seed = self.seed;
        let reset = |(e, copy): (usize, &mut Copy)| {
            if copy.over {
                copy.world.reset(episode_seed(seed, e, copy.episodes));
                copy.episodes += 1;
                copy.over = false;
            }
        };
        match exec {
            Exec::Parallel => self.copies.par_iter_mut().enumerate().for_each(reset),
            Exec::Sequential => self.copies.iter_mut().enumerate().for_each(reset),
        }
        Ok(())
    }

    fn check(
        &self,
        actions: &[Action],
        rewards: &[f32],
        status: &[Status],
    ) -> Result<(), EnvError> {
        let (envs, n) = (self.copies.len(), self.scenario.spiders());
        if actions.len() != envs * n {
            return Err(EnvError::ActionCount {
                expected: envs * n,
                got: actions.len(),
            });
        }
        if rewards.len() != envs * n || status.len() != envs {
            return Err(EnvError::Invalid(format!(
                "{envs} environments of {n} spiders need {} rewards and {envs} statuses, \
                 got {} and {}",
                envs * n,
                rewards.len(),
                status.len()
            )));
        }
        for (e, (copy, actions)) in self.copies.iter().zip(actions.chunks(n)).enumerate() {
            copy.world
                .check_actions(actions)
                .map_err(|err| EnvError::Invalid(format!("environment {e}: {err}")))?;
        }
        Ok(())
    }

    fn check_final(&self, last: &Final<'_>) -> Result<(), EnvError> {
        let envs = self.copies.len();
        let (got, expected) = match last {
            Final::Discard => return Ok(()),
            Final::Global(out) => (out.len(), envs * self.observer.global_len()),
            Final::Spiders { view, out, .. } => (
                out.len(),
                envs * self.scenario.spiders() * self.view_len(*view),
            ),
        };
        if got != expected {
            return Err(EnvError::Invalid(format!(
                "the final-observation buffer holds {got} entries, {expected} needed"
            )));
        }
        Ok(())
    }

    /// The sequential part of a step: the ended copies' statistics and final
    /// observations, in copy order.
    fn record_ended(
        &self,
        status: &[Status],
        last: &mut Final<'_>,
        finished: &mut Vec<EpisodeStats>,
    ) {
        let envs = self.copies.len();
        for (e, copy) in self.copies.iter().enumerate() {
            if !copy.over {
                continue;
            }
            let world = &copy.world;
            finished.push(EpisodeStats {
                reward: world.team_reward(),
                length: world.state().t,
                terminated: status[e] == Status::Terminated,
                flies: world.scenario().flies(),
            });
            match last {
                Final::Discard => {}
                Final::Global(out) => {
                    if status[e] == Status::Truncated {
                        let len = self.observer.global_len();
                        world.write_global(&mut out[e * len..(e + 1) * len]);
                    }
                }
                Final::Spiders { view, layout, out } => match layout {
                    Layout::AgentMajor => copy.write_agent_major(*view, e, envs, out),
                    Layout::EnvMajor => {
                        let rows = self.scenario.spiders() * self.view_len(*view);
                        copy.write_rows(*view, &mut out[e * rows..(e + 1) * rows]);
                    }
                },
            }
        }
    }
}

impl Copy {
    /// Steps this copy with checked actions, writing its rewards.
    fn step(&mut self, actions: &[Action], rewards: &mut [f32]) -> Status {
        let status = self
            .world
            .step(actions)
            .expect("actions were checked and an ended copy resets");
        rewards.copy_from_slice(self.world.rewards());
        self.over = status.is_over();
        status
    }

    /// Writes this copy's rows of every spider, one after another.
    fn write_rows(&self, view: View, rows: &mut [f32]) {
        let n = self.world.scenario().spiders();
        let len = rows.len() / n;
        for (i, row) in rows.chunks_mut(len).enumerate() {
            self.write(view, i, row);
        }
    }

    /// Writes this copy's (number `e` of `envs`) rows into their
    /// agent-major places of `out` (`[N, E, len]`).
    fn write_agent_major(&self, view: View, e: usize, envs: usize, out: &mut [f32]) {
        let n = self.world.scenario().spiders();
        let len = out.len() / (n * envs);
        for i in 0..n {
            let at = (i * envs + e) * len;
            self.write(view, i, &mut out[at..at + len]);
        }
    }

    fn write(&self, view: View, agent: usize, out: &mut [f32]) {
        match view {
            View::Agent => self.world.write_agent(agent, out),
            View::Local => self.world.write_local(agent, out),
        }
    }
}

#[cfg(test)]
mod tests;
