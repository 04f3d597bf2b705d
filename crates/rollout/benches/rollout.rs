//! One Rollout decision (every spider's action), averaged over several random
//! initial states (constant seeds), so that the figure does not hang on one
//! lucky or unlucky layout:
//!
//! - `paper_4x10_default`: 4 spiders × 10 flies, `paper` rules, the default
//!   configuration (depth 15, `DEFAULT_SAMPLES` samples);
//! - `ma-gym_4x2_k50_episode`: 4 spiders × 2 flies, `ma-gym` rules, 50
//!   simulations per candidate action to the end of the episode, the setting
//!   of the public multiagent-rollout code (about 850 ms per step there).
//!
//! Times are wall-clock: on a shared machine they include waiting for a
//! core. `cargo run --release -p pursuit-rollout --example decide` measures
//! the same decisions in thread CPU time.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pursuit_env::{Action, Policy, Preset, Scenario, SimRng, State};
use pursuit_rollout::{Horizon, Rollout, RolloutConfig};
use rand::SeedableRng;

/// Initial states each measurement cycles through.
const STATES: u64 = 16;

fn bench_decision(c: &mut Criterion, name: &str, scenario: Scenario, config: RolloutConfig) {
    let states: Vec<State> = (0..STATES)
        .map(|seed| State::random(&scenario, &mut SimRng::seed_from_u64(seed)))
        .collect();
    let mut planner = Rollout::new(config.validate().unwrap(), &scenario).unwrap();
    let mut rng = SimRng::seed_from_u64(7);
    let mut actions = vec![Action::Up; scenario.spiders()];
    let mut next = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let state = &states[next % states.len()];
            next += 1;
            planner.act(&scenario, state, &mut rng, &mut actions);
            black_box(&actions);
        });
    });
}

fn benches(c: &mut Criterion) {
    let paper = Scenario::paper(4, 10).unwrap();
    bench_decision(c, "paper_4x10_default", paper, RolloutConfig::default());
    let ma_gym = Scenario::new(Preset::MaGym.rules(), 4, 2).unwrap();
    let config = RolloutConfig {
        samples: 50,
        horizon: Horizon::Episode,
        ..RolloutConfig::default()
    };
    bench_decision(c, "ma-gym_4x2_k50_episode", ma_gym, config);
}

criterion_group!(benches_group, benches);
criterion_main!(benches_group);
