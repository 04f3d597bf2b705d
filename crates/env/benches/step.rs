//! Environment steps per second at 4 spiders × 10 flies under the `paper`
//! rules with a trivial policy (every spider cycles through the four moves),
//! so that what is measured is the step itself.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pursuit_env::{Action, Preset, Scenario, SimRng, State, StepReport, step};
use rand::SeedableRng;

/// Steps per measured iteration; episodes restart as they end.
const STEPS: u64 = 10_000;

fn run(scenario: &Scenario, rng: &mut SimRng, state: &mut State, report: &mut StepReport) {
    let mut actions = [Action::Up; 4];
    for k in 0..STEPS {
        if state.is_over(scenario.rules()) {
            *state = State::random(scenario, rng);
        }
        for (i, a) in actions.iter_mut().enumerate() {
            *a = Action::MOVES[(k as usize + i) % 4];
        }
        step(scenario, state, &actions, rng, report).unwrap();
    }
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("env_step");
    group.throughput(Throughput::Elements(STEPS));
    for preset in Preset::ALL {
        let scenario = Scenario::new(preset.rules(), 4, 10).unwrap();
        let mut rng = SimRng::seed_from_u64(42);
        let mut state = State::random(&scenario, &mut rng);
        let mut report = StepReport::new(&scenario);
        group.bench_function(format!("{preset}_4x10"), |b| {
            b.iter(|| run(&scenario, &mut rng, &mut state, &mut report));
            black_box(&state);
        });
    }
    group.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
