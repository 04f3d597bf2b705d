//! Trains independent DQN learners on one cell and evaluates the greedy
//! policy against the `closest` and `random` heuristics on the same
//! evaluation seeds, with the experiment runner's episode protocol
//! (re-implemented below, as in the `mappo` example, so that this example
//! does not depend on `pursuit-experiments`).
//!
//! ```text
//! cargo run --release -p pursuit-learn --example dqn -- \
//!     spiders=4 flies=10 seed=1 eval=200 config=my.toml out=runs/dqn-4x10 \
//!     [any top-level DqnConfig key=value, e.g. total_steps=200000 backend=flex double=false]
//! ```
//!
//! Prints a line per 10 curve points, the timing breakdown and the
//! evaluation; `load=<model folder>` evaluates a saved model instead of
//! training.

use std::time::Instant;

use pursuit_env::{
    Action, Allocator, Policy, Rules, Scenario, SimRng, State, Status, StepReport, step,
};
use pursuit_heuristics::Heuristic;
use pursuit_learn::dqn::{self, DqnConfig, DqnModel, ValidDqnConfig};
use pursuit_reward::{RewardConfig, RewardTracker};
use rand::SeedableRng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut spiders = 4;
    let mut flies = 10;
    let mut seed = 1u64;
    let mut eval = 200u64;
    // Evaluation episodes use the experiment runner's seeds, which never
    // coincide with training's (those are mixed with another stream tag).
    let mut eval_seed = 2024u64;
    let mut side = 10u16;
    let mut out = None;
    let mut load = None;
    let mut base = String::new();
    let mut overrides = String::new();
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').ok_or("arguments are key=value")?;
        match key {
            "spiders" => spiders = value.parse()?,
            "flies" => flies = value.parse()?,
            "seed" => seed = value.parse()?,
            "eval" => eval = value.parse()?,
            "eval_seed" => eval_seed = value.parse()?,
            "side" => side = value.parse()?,
            "out" => out = Some(value.to_string()),
            "load" => load = Some(value.to_string()),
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
    let config = DqnConfig::from_toml(&format!("{overrides}\n{base}"))?.check()?;
    let rules = Rules {
        width: side,
        height: side,
        ..Rules::default()
    };
    let scenario = Scenario::new(rules, spiders, flies)?;
    println!("{spiders} spiders x {flies} flies on {side}x{side}, seed {seed}");
    println!("{}", config.to_toml());
    let model = match &load {
        Some(dir) => {
            println!("loading {dir}");
            DqnModel::load(dir)?
        }
        None => train(&config, scenario, seed, out.as_deref())?,
    };
    if eval == 0 {
        return Ok(());
    }
    let mut dqn_policy = model.policy(&scenario)?;
    for (name, policy) in [
        ("dqn", &mut dqn_policy as &mut dyn Policy),
        ("closest", Heuristic::Closest.policy().as_mut()),
        ("random", Heuristic::Random.policy().as_mut()),
    ] {
        let started = Instant::now();
        let results: Vec<_> = (0..eval)
            .map(|k| run_episode(&scenario, policy, episode_seed(eval_seed, k)))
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

fn train(
    config: &ValidDqnConfig,
    scenario: Scenario,
    seed: u64,
    out: Option<&str>,
) -> Result<DqnModel, Box<dyn std::error::Error>> {
    let started = Instant::now();
    let mut points = 0u64;
    let (model, curve) = dqn::train(config, scenario, seed, &mut |p| {
        points += 1;
        if points.is_multiple_of(10) {
            println!(
                "steps {:8} reward {:8.2} length {:6.1} capture {:4.2} | td {:.4} eps {:.3} updates {} | {:.0} steps/s",
                p.steps,
                p.mean_reward.unwrap_or(f32::NAN),
                p.mean_length.unwrap_or(f32::NAN),
                p.capture_rate.unwrap_or(f32::NAN),
                p.policy_loss,
                p.entropy,
                p.updates,
                p.timing.steps_per_second,
            );
        }
    })?;
    let wall = started.elapsed().as_secs_f64();
    let last = curve.last().expect("at least one curve point");
    let t = last.timing;
    println!(
        "trained {} steps in {wall:.1} s ({:.0} steps/s): acting {:.1} s (of which inference {:.1} s), updates {:.1} s",
        last.steps, t.steps_per_second, t.rollout_secs, t.inference_secs, t.update_secs
    );
    if let Some(dir) = out {
        model.save(dir)?;
        println!("saved to {dir}");
    }
    Ok(model)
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
