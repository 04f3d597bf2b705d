//! Environment steps per second of [`VecEnv`] at 4 spiders × 10 flies under
//! the `paper` rules, as the Python binding's `VecEnv.step` runs it: one
//! joint action per world (drawn up front), the step with the shaped
//! Hungarian reward and auto-reset, then every spider's actor observation
//! written environment-major. One thread; the throughput is environment
//! steps (one per world per vector step).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pursuit_env::{Action, ObsConfig, Preset, Scenario, Status};
use pursuit_reward::RewardConfig;
use pursuit_vecenv::{Exec, Final, Layout, VecEnv, View};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Vector steps per measured iteration.
const STEPS: usize = 64;

fn bench_vec_env(c: &mut Criterion) {
    let scenario = Scenario::new(Preset::Paper.rules(), 4, 10).unwrap();
    let mut group = c.benchmark_group("vec_env_4x10");
    for envs in [64, 1024] {
        let mut venv = VecEnv::new(
            scenario,
            ObsConfig::default(),
            RewardConfig::default(),
            envs,
            0,
        )
        .unwrap();
        let n = scenario.spiders();
        let len = venv.view_len(View::Agent);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let table: Vec<Vec<Action>> = (0..STEPS)
            .map(|_| {
                (0..envs * n)
                    .map(|_| Action::MOVES[rng.random_range(0..4)])
                    .collect()
            })
            .collect();
        let mut rewards = vec![0.0; envs * n];
        let mut status = vec![Status::Running; envs];
        let mut obs = vec![0.0; envs * n * len];
        let mut last = vec![0.0; envs * n * len];
        let mut finished = Vec::new();
        group.throughput(Throughput::Elements((STEPS * envs) as u64));
        group.bench_function(format!("{envs}_worlds"), |b| {
            b.iter(|| {
                for actions in &table {
                    finished.clear();
                    let last = Final::Spiders {
                        view: View::Agent,
                        layout: Layout::EnvMajor,
                        out: &mut last,
                    };
                    venv.advance(
                        actions,
                        &mut rewards,
                        &mut status,
                        last,
                        &mut finished,
                        Exec::Sequential,
                    )
                    .unwrap();
                    venv.write_spiders(View::Agent, Layout::EnvMajor, Exec::Sequential, &mut obs);
                }
                black_box(&obs);
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench_vec_env);
criterion_main!(benches);
