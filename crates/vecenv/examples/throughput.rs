//! A fixed amount of the criterion benchmark's work (`benches/vec_env.rs`:
//! `VecEnv::advance` with the shaped Hungarian reward and auto-reset, then
//! every actor observation written environment-major, 4 spiders × 10 flies,
//! `paper` rules, one thread), timed and printed as million environment
//! steps per second, with a checksum of the last observations so that two
//! builds can be checked to do the same work.
//!
//! For A/B comparisons on a noisy host: build the example from each
//! revision, then run the two binaries alternately and compare the best and
//! the median of each.
//!
//! `cargo run --release -p pursuit-vecenv --example throughput -- \
//!     [--worlds 64] [--steps 4000000] [--repeats 3]`

use std::time::Instant;

use pursuit_env::{Action, ObsConfig, Preset, Scenario, Status};
use pursuit_reward::RewardConfig;
use pursuit_vecenv::{Exec, Final, Layout, VecEnv, View};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Joint actions drawn up front and cycled through, as the benchmark does.
const TABLE: usize = 64;

fn main() {
    let (mut worlds, mut steps, mut repeats) = (64usize, 4_000_000usize, 3usize);
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let value = args.next().and_then(|v| v.parse().ok());
        let Some(value) = value else {
            eprintln!("{flag} needs a whole number");
            std::process::exit(2);
        };
        match flag.as_str() {
            "--worlds" => worlds = value,
            "--steps" => steps = value,
            "--repeats" => repeats = value,
            other => {
                eprintln!("unknown flag {other}: --worlds N, --steps N, --repeats N");
                std::process::exit(2);
            }
        }
    }
    if worlds == 0 || repeats == 0 {
        eprintln!("--worlds and --repeats must be at least 1");
        std::process::exit(2);
    }
    let scenario = Scenario::new(Preset::Paper.rules(), 4, 10).expect("4 × 10 fits 10 × 10");
    let n = scenario.spiders();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let table: Vec<Vec<Action>> = (0..TABLE)
        .map(|_| {
            (0..worlds * n)
                .map(|_| Action::MOVES[rng.random_range(0..4)])
                .collect()
        })
        .collect();
    let vector_steps = steps.div_ceil(worlds);
    for repeat in 0..repeats {
        let mut venv = VecEnv::new(
            scenario,
            ObsConfig::default(),
            RewardConfig::default(),
            worlds,
            0,
        )
        .expect("a valid world");
        let len = venv.view_len(View::Agent);
        let mut rewards = vec![0.0; worlds * n];
        let mut status = vec![Status::Running; worlds];
        let mut obs = vec![0.0; worlds * n * len];
        let mut last = vec![0.0; worlds * n * len];
        let mut finished = Vec::new();
        let started = Instant::now();
        for k in 0..vector_steps {
            finished.clear();
            let last = Final::Spiders {
                view: View::Agent,
                layout: Layout::EnvMajor,
                out: &mut last,
            };
            venv.advance(
                &table[k % TABLE],
                &mut rewards,
                &mut status,
                last,
                &mut finished,
                Exec::Sequential,
            )
            .expect("valid actions");
            venv.write_spiders(View::Agent, Layout::EnvMajor, Exec::Sequential, &mut obs);
        }
        let seconds = started.elapsed().as_secs_f64();
        let checksum = obs
            .iter()
            .chain(&rewards)
            .fold(0u64, |h, v| h.rotate_left(5) ^ u64::from(v.to_bits()));
        println!(
            "repeat {repeat}: {worlds} worlds, {} steps in {seconds:.3} s: {:.3} M steps/s (checksum {checksum:016x})",
            vector_steps * worlds,
            (vector_steps * worlds) as f64 / seconds / 1e6,
        );
    }
}
