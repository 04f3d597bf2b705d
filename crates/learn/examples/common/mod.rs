//! What the `mappo` and `dqn` examples share: their `key=value` command
//! line, and the evaluation of a learned policy against the `closest` and
//! `random` heuristics with the experiment runner's episode protocol
//! (re-implemented here so that the examples do not depend on
//! `pursuit-experiments`).

use std::error::Error;
use std::time::Instant;

use pursuit_env::{
    Action, Allocator, Policy, Rules, Scenario, SimRng, State, Status, StepReport, step,
};
use pursuit_heuristics::Heuristic;
use pursuit_learn::Timing;
use pursuit_reward::{RewardConfig, RewardTracker};
use rand::SeedableRng;

/// The command line both examples accept.
pub struct Args {
    pub spiders: usize,
    pub flies: usize,
    pub seed: u64,
    /// Evaluation episodes (`0`: none).
    pub eval: u64,
    /// Evaluation episodes use the experiment runner's seeds, which never
    /// coincide with training's (those are mixed with another stream tag).
    pub eval_seed: u64,
    pub side: u16,
    pub out: Option<String>,
    pub load: Option<String>,
    /// The learner's configuration: the `config=` file with every other
    /// `key=value` set at its top level.
    pub toml: String,
}

impl Args {
    /// Parses `key=value` arguments; `own` is offered each key first and
    /// returns whether it took it.
    pub fn parse(
        mut own: impl FnMut(&str, &str) -> Result<bool, Box<dyn Error>>,
    ) -> Result<Args, Box<dyn Error>> {
        let mut args = Args {
            spiders: 4,
            flies: 10,
            seed: 1,
            eval: 200,
            eval_seed: 2024,
            side: 10,
            out: None,
            load: None,
            toml: String::new(),
        };
        let (mut base, mut overrides) = (String::new(), String::new());
        for arg in std::env::args().skip(1) {
            let (key, value) = arg.split_once('=').ok_or("arguments are key=value")?;
            if own(key, value)? {
                continue;
            }
            match key {
                "spiders" => args.spiders = value.parse()?,
                "flies" => args.flies = value.parse()?,
                "seed" => args.seed = value.parse()?,
                "eval" => args.eval = value.parse()?,
                "eval_seed" => args.eval_seed = value.parse()?,
                "side" => args.side = value.parse()?,
                "out" => args.out = Some(value.to_string()),
                "load" => args.load = Some(value.to_string()),
                "config" => base = std::fs::read_to_string(value)?,
                _ => {
                    // A bare word is a string value unless it parses as TOML.
                    let literal = if value.parse::<f64>().is_ok()
                        || value == "true"
                        || value == "false"
                        || value.starts_with('[')
                        || value.starts_with('{')
                    {
                        value.to_string()
                    } else {
                        format!("{value:?}")
                    };
                    overrides.push_str(&format!("{key} = {literal}\n"));
                }
            }
        }
        // Top-level overrides go before the base file's tables.
        args.toml = format!("{overrides}\n{base}");
        Ok(args)
    }

    /// The cell on a `side × side` grid under the default rules.
    pub fn scenario(&self) -> Result<Scenario, Box<dyn Error>> {
        let rules = Rules {
            width: self.side,
            height: self.side,
            ..Rules::default()
        };
        println!(
            "{} spiders x {} flies on {}x{}, seed {}",
            self.spiders, self.flies, self.side, self.side, self.seed
        );
        Ok(Scenario::new(rules, self.spiders, self.flies)?)
    }
}

/// Prints a finished training run's timing.
pub fn report_training(steps: u64, timing: Timing, wall: Instant) {
    println!(
        "trained {steps} steps in {:.1} s ({:.0} steps/s): acting {:.1} s (of which inference {:.1} s), updates {:.1} s",
        wall.elapsed().as_secs_f64(),
        timing.steps_per_second,
        timing.rollout_secs,
        timing.inference_secs,
        timing.update_secs
    );
}

/// Evaluates `learned` (named `name`) and the `closest` and `random`
/// heuristics on `args.eval` episodes from the same initial states.
pub fn evaluate(
    args: &Args,
    scenario: &Scenario,
    name: &str,
    learned: &mut dyn Policy,
) -> Result<(), Box<dyn Error>> {
    for (name, policy) in [
        (name, learned),
        ("closest", Heuristic::Closest.policy().as_mut()),
        ("random", Heuristic::Random.policy().as_mut()),
    ] {
        let started = Instant::now();
        let results: Vec<_> = (0..args.eval)
            .map(|k| run_episode(scenario, policy, episode_seed(args.eval_seed, k)))
            .collect();
        let n = results.len() as f64;
        let mean = results.iter().map(|r| f64::from(r.0)).sum::<f64>() / n;
        let sd = (results
            .iter()
            .map(|r| (f64::from(r.0) - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0))
            .sqrt();
        let captured = results.iter().filter(|r| r.1).count() as f64 / n;
        let team = results.iter().map(|r| r.2).sum::<f64>() / n;
        println!(
            "eval {name:8} length {mean:7.2} ± {:5.2} capture {captured:.3} reward {team:8.2} ({:.2} ms/episode)",
            1.96 * sd / n.sqrt(),
            started.elapsed().as_secs_f64() * 1e3 / n
        );
    }
    Ok(())
}

/// One episode of `policy` from the reset drawn from `seed`, as the
/// experiment runner plays it (`pursuit_experiments::run_episode`: the world
/// on the seed's stream 0, the policy's generator on stream 1), scored with
/// the paper's reward. Returns the length, whether every fly was caught, and
/// the team reward.
fn run_episode(scenario: &Scenario, policy: &mut dyn Policy, seed: u64) -> (u32, bool, f64) {
    let mut world = SimRng::seed_from_u64(seed);
    let mut policy_rng = SimRng::seed_from_u64(seed);
    policy_rng.set_stream(1);
    let mut state = State::random(scenario, &mut world);
    let n = scenario.spiders();
    let (mut actions, mut rewards) = (vec![Action::Up; n], vec![0.0; n]);
    let mut report = StepReport::new(scenario);
    let (mut allocator, mut allocation) = (Allocator::new(), vec![None; n]);
    let config = RewardConfig::default();
    let mut tracker = RewardTracker::new(scenario);
    tracker.reset(&state);
    policy.reset(scenario);
    let mut team = 0.0;
    loop {
        policy.act(scenario, &state, &mut policy_rng, &mut actions);
        allocator.allocate(&state, config.scheme.allocation(), &mut allocation);
        let status = step(scenario, &mut state, &actions, &mut world, &mut report)
            .expect("the policy chose an allowed action");
        tracker.reward(
            &config,
            scenario,
            &report,
            &state,
            &allocation,
            &mut rewards,
        );
        team += rewards.iter().map(|&r| f64::from(r)).sum::<f64>();
        if status.is_over() {
            return (state.t, status == Status::Terminated, team);
        }
    }
}

/// The experiment runner's episode seeds (SplitMix64 of the evaluation seed
/// and the episode index).
fn episode_seed(seed: u64, episode: u64) -> u64 {
    use pursuit_env::splitmix64 as mix;
    mix(mix(seed) ^ episode)
}
