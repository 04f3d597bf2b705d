//! Monte-Carlo evaluation on paired initial states.
//!
//! Episode `k` of an evaluation with seed `s` starts from the reset drawn from
//! [`episode_seed`]`(s, k)`, whatever the method, so two methods evaluated
//! with the same seed meet the same initial states and can be compared
//! episode by episode. The flies' moves come from the same seed's stream, the
//! policy's own randomness from a second stream of it. Episodes run in
//! parallel, each on its own generators, so the numbers do not depend on the
//! thread count; only the measured planning times do.

use std::time::Instant;

use pursuit_env::{
    Action, Allocator, Policy, Scenario, SimRng, State, StepReport, splitmix64, step,
};
use pursuit_reward::{RewardConfig, RewardTracker, Scheme};
use rand::SeedableRng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::method::{Method, MethodError};
use crate::stats::Estimate;

/// The outcome of one episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// Steps taken (`t` at the end).
    pub length: u32,
    /// Flies captured.
    pub captured: u32,
    /// Whether every fly was captured before `max_steps`.
    pub terminated: bool,
    /// Sum over steps and spiders of the evaluation reward.
    pub team_reward: f64,
    /// Wall-clock seconds spent choosing actions, over the whole episode.
    pub planning_seconds: f64,
}

/// A seed for episode `episode` of an evaluation seeded with `seed`: the two
/// are mixed by SplitMix64 so that nearby seeds give unrelated episodes.
pub fn episode_seed(seed: u64, episode: u64) -> u64 {
    splitmix64(splitmix64(seed) ^ episode)
}

/// The environment's and the policy's generators for one episode seed.
pub fn episode_rngs(seed: u64) -> (SimRng, SimRng) {
    let world = SimRng::seed_from_u64(seed);
    let mut policy = SimRng::seed_from_u64(seed);
    policy.set_stream(1);
    (world, policy)
}

/// What an observer of an episode sees after each step: enough to record it
/// (`pursuit-replay`) without a second episode loop.
#[derive(Clone, Copy)]
pub struct StepView<'a> {
    /// The actions the policy chose.
    pub actions: &'a [Action],
    /// What the step did: every spider's event, the flies' cells before it,
    /// the captures.
    pub report: &'a StepReport,
    /// The state after the step.
    pub state: &'a State,
    /// The allocation computed at the start of the step (all `None` under
    /// the baseline scheme, which computes none).
    pub allocation: &'a [Option<usize>],
    /// The reward's episode memory before this step's reward advanced it, so
    /// that `RewardTracker::components` gives this step's components.
    pub tracker: &'a RewardTracker,
}

/// Runs one episode of `policy` from the reset drawn from `seed`.
pub fn run_episode(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    reward: &RewardConfig,
    seed: u64,
) -> EpisodeResult {
    run_episode_observed(scenario, policy, reward, seed, &mut |_| {})
}

/// [`run_episode`], calling `observe` after every step (before its reward
/// is added): the one episode loop that evaluation and recording share.
pub fn run_episode_observed(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    reward: &RewardConfig,
    seed: u64,
    observe: &mut dyn FnMut(&StepView<'_>),
) -> EpisodeResult {
    let (mut world, mut policy_rng) = episode_rngs(seed);
    let mut state = State::random(scenario, &mut world);
    let spiders = scenario.spiders();
    let mut actions = vec![Action::Up; spiders];
    let mut report = StepReport::new(scenario);
    let mut allocator = Allocator::new();
    let mut allocation = vec![None; spiders];
    let mut tracker = RewardTracker::new(scenario);
    let mut rewards = vec![0.0; spiders];
    let mut team_reward = 0.0;
    let mut planning_seconds = 0.0;
    policy.reset(scenario);
    tracker.reset(&state);
    loop {
        let started = Instant::now();
        policy.act(scenario, &state, &mut policy_rng, &mut actions);
        planning_seconds += started.elapsed().as_secs_f64();
        // Only the shaped schemes read the allocation.
        if reward.scheme != Scheme::Baseline {
            allocator.allocate(&state, reward.scheme.allocation(), &mut allocation);
        }
        let status = step(scenario, &mut state, &actions, &mut world, &mut report)
            .expect("a policy chose an action the rules do not allow");
        observe(&StepView {
            actions: &actions,
            report: &report,
            state: &state,
            allocation: &allocation,
            tracker: &tracker,
        });
        tracker.reward(reward, scenario, &report, &state, &allocation, &mut rewards);
        team_reward += rewards.iter().map(|&r| f64::from(r)).sum::<f64>();
        if status.is_over() {
            break;
        }
    }
    let captured = state.flies.len() - state.active_flies();
    EpisodeResult {
        length: state.t,
        captured: captured as u32,
        terminated: state.all_captured(),
        team_reward,
        planning_seconds,
    }
}

/// Evaluates a policy over `episodes` episodes seeded from `seed`, in
/// parallel on the current rayon pool. `make_policy` builds one policy per
/// worker; the policy is reset before every episode. `on_episode` is called
/// as each episode finishes (for progress reporting). Results are in episode
/// order.
pub fn evaluate<F>(
    scenario: &Scenario,
    make_policy: F,
    reward: &RewardConfig,
    episodes: u64,
    seed: u64,
    on_episode: &(dyn Fn() + Sync),
) -> Vec<EpisodeResult>
where
    F: Fn() -> Box<dyn Policy + Send> + Sync,
{
    (0..episodes)
        .into_par_iter()
        .map_init(&make_policy, |policy, k| {
            let result = run_episode(scenario, policy.as_mut(), reward, episode_seed(seed, k));
            on_episode();
            result
        })
        .collect()
}

/// What [`evaluate_cells`] runs on every cell.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalPlan {
    /// The rules' label in the records: a preset name or the rules file given.
    pub rules: String,
    /// The reward that scores episodes.
    pub reward: RewardConfig,
    /// Episodes per cell.
    pub episodes: u64,
    /// Evaluation seed: equal seeds give every method the same initial states.
    pub seed: u64,
}

/// Evaluates every method on every scenario as `plan` says: the records of
/// `cargo xtask eval --json`, method by method, each method's cells in the
/// order of `scenarios`. `on_cell` is called as each cell starts,
/// `on_episode` as each episode ends (progress reporting). Fails before any
/// episode of a cell the method cannot serve, and before any cell when
/// `plan.episodes` is outside [`MIN_EPISODES`](crate::MIN_EPISODES)..=
/// [`MAX_EPISODES`](crate::MAX_EPISODES).
pub fn evaluate_cells(
    methods: &[Box<dyn Method>],
    scenarios: &[Scenario],
    plan: &EvalPlan,
    on_cell: &dyn Fn(&str, &Scenario),
    on_episode: &(dyn Fn() + Sync),
) -> Result<Vec<CellResult>, MethodError> {
    crate::limits::check_episodes("episodes", plan.episodes)
        .map_err(|e| MethodError::Other(e.to_string()))?;
    let mut results = Vec::with_capacity(methods.len() * scenarios.len());
    for method in methods {
        let name = method.name();
        for scenario in scenarios {
            on_cell(&name, scenario);
            let make = || method.policy(scenario);
            make()?;
            let make = || make().expect("built once above");
            let outcomes = evaluate(
                scenario,
                make,
                &plan.reward,
                plan.episodes,
                plan.seed,
                on_episode,
            );
            let summary = Summary::of(&outcomes, scenario.flies());
            results.push(CellResult::new(
                &name,
                &plan.rules,
                scenario,
                plan.seed,
                &summary,
            ));
        }
    }
    Ok(results)
}

/// The metrics of SPEC section 7 over a set of episodes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Episodes evaluated.
    pub episodes: usize,
    /// Episode length.
    pub length: Estimate,
    /// Share of episodes in which every fly was captured.
    pub capture_rate: f64,
    /// Share of all flies captured.
    pub flies_captured: f64,
    /// Team reward per episode.
    pub reward: Estimate,
    /// Mean wall-clock milliseconds to choose every spider's action in one step.
    pub planning_ms: f64,
}

impl Summary {
    /// Summarises `results` of a scenario with `flies` flies.
    pub fn of(results: &[EpisodeResult], flies: usize) -> Summary {
        let lengths: Vec<f64> = results.iter().map(|r| f64::from(r.length)).collect();
        let rewards: Vec<f64> = results.iter().map(|r| r.team_reward).collect();
        let n = results.len().max(1) as f64;
        let steps: f64 = lengths.iter().sum();
        let planning: f64 = results.iter().map(|r| r.planning_seconds).sum();
        Summary {
            episodes: results.len(),
            length: Estimate::of(&lengths),
            capture_rate: results.iter().filter(|r| r.terminated).count() as f64 / n,
            flies_captured: results.iter().map(|r| f64::from(r.captured)).sum::<f64>()
                / (n * flies as f64),
            reward: Estimate::of(&rewards),
            planning_ms: if steps > 0.0 {
                1e3 * planning / steps
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_heuristics::Heuristic;

    #[test]
    fn episode_seeds_differ() {
        let seeds: std::collections::BTreeSet<u64> =
            (0..1000).map(|k| episode_seed(1, k)).collect();
        assert_eq!(seeds.len(), 1000);
        assert_ne!(episode_seed(1, 0), episode_seed(2, 0));
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let scenario = Scenario::paper(2, 3).unwrap();
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                evaluate(
                    &scenario,
                    || Heuristic::Random.policy(),
                    &RewardConfig::default(),
                    40,
                    9,
                    &|| {},
                )
            })
        };
        let strip = |r: Vec<EpisodeResult>| -> Vec<(u32, u32, u64)> {
            r.iter()
                .map(|e| (e.length, e.captured, e.team_reward.to_bits()))
                .collect()
        };
        assert_eq!(strip(run(1)), strip(run(3)));
    }

    #[test]
    fn methods_meet_the_same_initial_states() {
        let scenario = Scenario::paper(3, 4).unwrap();
        let (mut a, _) = episode_rngs(episode_seed(5, 17));
        let (mut b, _) = episode_rngs(episode_seed(5, 17));
        assert_eq!(
            State::random(&scenario, &mut a),
            State::random(&scenario, &mut b)
        );
    }

    #[test]
    fn a_summary_counts_captures() {
        let result = |length, captured, terminated| EpisodeResult {
            length,
            captured,
            terminated,
            team_reward: 1.0,
            planning_seconds: 0.001,
        };
        let s = Summary::of(&[result(10, 2, true), result(500, 1, false)], 2);
        assert_eq!(s.length.mean, 255.0);
        assert_eq!(s.capture_rate, 0.5);
        assert_eq!(s.flies_captured, 0.75);
        assert!((s.planning_ms - 2.0 / 510.0).abs() < 1e-12);
    }
}

/// One evaluated cell (method × scenario) as a flat record: a line of
/// `cargo xtask eval --json`, a row of `results.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    /// Method name.
    pub method: String,
    /// Rules: a preset name or the rules file given.
    pub rules: String,
    /// Spiders.
    pub spiders: usize,
    /// Flies.
    pub flies: usize,
    /// Episodes evaluated.
    pub episodes: usize,
    /// Evaluation seed.
    pub seed: u64,
    /// The training seed of a learned method's models (empty for planners).
    #[serde(default)]
    pub training_seed: Option<u64>,
    /// Mean episode length.
    pub mean_length: f64,
    /// Half-width of its 95% confidence interval.
    pub ci95_length: f64,
    /// Share of episodes in which every fly was captured.
    pub capture_rate: f64,
    /// Share of all flies captured.
    pub flies_captured: f64,
    /// Mean team reward per episode.
    pub mean_reward: f64,
    /// Half-width of its 95% confidence interval.
    pub ci95_reward: f64,
    /// Mean milliseconds to choose every spider's action in one step.
    pub planning_ms: f64,
}

impl CellResult {
    /// The record of `summary`.
    pub fn new(
        method: &str,
        rules: &str,
        scenario: &Scenario,
        seed: u64,
        summary: &Summary,
    ) -> CellResult {
        CellResult {
            method: method.to_owned(),
            rules: rules.to_owned(),
            spiders: scenario.spiders(),
            flies: scenario.flies(),
            episodes: summary.episodes,
            seed,
            training_seed: None,
            mean_length: summary.length.mean,
            ci95_length: summary.length.ci95,
            capture_rate: summary.capture_rate,
            flies_captured: summary.flies_captured,
            mean_reward: summary.reward.mean,
            ci95_reward: summary.reward.ci95,
            planning_ms: summary.planning_ms,
        }
    }
}
