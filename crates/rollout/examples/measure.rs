//! Paired Monte-Carlo measurements of the planner against `closest`, for
//! choosing its defaults (see the crate README).
//!
//! `cargo run --release -p pursuit-rollout --example measure -- \
//!     [--cells 1x1,1x2,2x4,4x10] [--episodes 200] [--seed 1] [--threads 2] \
//!     [--rules paper|contact|ma-gym] [--closest] [rollout TOML, ';' for newlines]`
//!
//! Episode `k` starts from the reset seeded with a SplitMix64 mix of the seed
//! and `k` (the scheme of `pursuit-experiments`), so every configuration meets
//! the same initial states.

use std::time::Instant;

use pursuit_env::{Action, Policy, Preset, Scenario, SimRng, State, StepReport, splitmix64, step};
use pursuit_heuristics::ClosestPolicy;
use pursuit_rollout::{Rollout, RolloutConfig};
use rand::SeedableRng;

/// One episode: its length and the seconds spent deciding.
fn episode(scenario: &Scenario, policy: &mut dyn Policy, seed: u64) -> (u32, f64) {
    let mut world = SimRng::seed_from_u64(seed);
    let mut policy_rng = SimRng::seed_from_u64(seed);
    policy_rng.set_stream(1);
    let mut state = State::random(scenario, &mut world);
    let mut actions = vec![Action::Up; scenario.spiders()];
    let mut report = StepReport::new(scenario);
    let mut seconds = 0.0;
    policy.reset(scenario);
    loop {
        let started = Instant::now();
        policy.act(scenario, &state, &mut policy_rng, &mut actions);
        seconds += started.elapsed().as_secs_f64();
        if step(scenario, &mut state, &actions, &mut world, &mut report)
            .unwrap()
            .is_over()
        {
            return (state.t, seconds);
        }
    }
}

fn main() {
    let mut cells = "1x1,1x2,2x4,4x10".to_owned();
    let (mut episodes, mut seed, mut threads) = (200u64, 1u64, 2u64);
    let mut preset = Preset::Paper;
    let mut closest = false;
    let mut toml = String::new();
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--cells" => cells = args.next().unwrap(),
            "--episodes" => episodes = args.next().unwrap().parse().unwrap(),
            "--seed" => seed = args.next().unwrap().parse().unwrap(),
            "--threads" => threads = args.next().unwrap().parse().unwrap(),
            "--rules" => preset = args.next().unwrap().parse().unwrap(),
            "--closest" => closest = true,
            other => toml = other.replace(';', "\n"),
        }
    }
    let config = RolloutConfig::from_toml(&toml).unwrap();
    println!("# {}", config.get().to_toml().replace('\n', "; "));
    let mut total_seconds = 0.0;
    for cell in cells.split(',') {
        let (n, m) = cell.split_once('x').unwrap();
        let scenario =
            Scenario::new(preset.rules(), n.parse().unwrap(), m.parse().unwrap()).unwrap();
        let started = Instant::now();
        let results: Vec<(u32, f64)> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads)
                .map(|w| {
                    s.spawn(move || {
                        let mut policy: Box<dyn Policy> = if closest {
                            Box::new(ClosestPolicy)
                        } else {
                            Box::new(Rollout::new(config, &scenario).unwrap())
                        };
                        (w..episodes)
                            .step_by(threads as usize)
                            .map(|k| {
                                let seed = splitmix64(splitmix64(seed) ^ k);
                                (k, episode(&scenario, policy.as_mut(), seed))
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            let mut all: Vec<_> = handles
                .into_iter()
                .flat_map(|h| h.join().unwrap())
                .collect();
            all.sort_by_key(|r| r.0);
            all.into_iter().map(|r| r.1).collect()
        });
        let wall = started.elapsed().as_secs_f64();
        total_seconds += wall;
        let lengths: Vec<f64> = results.iter().map(|r| f64::from(r.0)).collect();
        let mean = lengths.iter().sum::<f64>() / lengths.len() as f64;
        let var = lengths.iter().map(|l| (l - mean).powi(2)).sum::<f64>()
            / (lengths.len().max(2) - 1) as f64;
        let ci = 1.96 * (var / lengths.len() as f64).sqrt();
        let truncated = results
            .iter()
            .filter(|r| r.0 >= scenario.rules().max_steps)
            .count();
        let steps: f64 = lengths.iter().sum();
        let ms = 1e3 * results.iter().map(|r| r.1).sum::<f64>() / steps;
        println!(
            "{cell:>5}: length {mean:7.2} ± {ci:5.2}  truncated {truncated:4}  \
             {ms:.4} ms/decision  wall {wall:.2} s  lengths-hash {:x}",
            lengths.iter().fold(0u64, |h, &l| splitmix64(h ^ l as u64))
        );
    }
    println!("# total wall {total_seconds:.2} s");
}
