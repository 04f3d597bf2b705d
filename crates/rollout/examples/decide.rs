//! The benchmark's decisions (see `benches/rollout.rs`) timed in thread CPU
//! time as well as wall-clock time, for a figure that other jobs on a shared
//! machine do not inflate: `cargo run --release -p pursuit-rollout --example
//! decide [repetitions]`. CPU time is read from Linux's
//! `/proc/thread-self/schedstat`, which is accurate over the seconds a run
//! takes (not over single decisions).

use std::time::Instant;

use pursuit_env::{Action, Policy, Preset, Scenario, SimRng, State};
use pursuit_rollout::{Horizon, Rollout, RolloutConfig};
use rand::SeedableRng;

/// Nanoseconds this thread has run on a CPU, if Linux says.
fn cpu_nanos() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

fn main() {
    let repetitions: u64 = std::env::args()
        .nth(1)
        .map_or(200, |r| r.parse().expect("a number of repetitions"));
    let settings = [
        (
            "paper_4x10_default",
            Scenario::paper(4, 10).unwrap(),
            RolloutConfig::default(),
        ),
        (
            "ma-gym_4x2_k50_episode",
            Scenario::new(Preset::MaGym.rules(), 4, 2).unwrap(),
            RolloutConfig {
                samples: 50,
                horizon: Horizon::Episode,
                ..RolloutConfig::default()
            },
        ),
    ];
    for (name, scenario, config) in settings {
        let states: Vec<State> = (0..16)
            .map(|seed| State::random(&scenario, &mut SimRng::seed_from_u64(seed)))
            .collect();
        let mut planner = Rollout::new(config.validate().unwrap(), &scenario).unwrap();
        let mut rng = SimRng::seed_from_u64(7);
        let mut actions = vec![Action::Up; scenario.spiders()];
        let (wall, cpu) = (Instant::now(), cpu_nanos());
        for _ in 0..repetitions {
            for state in &states {
                planner.act(&scenario, state, &mut rng, &mut actions);
            }
        }
        let decisions = (repetitions * states.len() as u64) as f64;
        let wall_ms = 1e3 * wall.elapsed().as_secs_f64() / decisions;
        let cpu_ms = cpu_nanos()
            .zip(cpu)
            .map(|(end, start)| format!("{:.3}", (end - start) as f64 / 1e6 / decisions));
        println!(
            "{name}: {wall_ms:.3} ms wall, {} ms CPU per decision",
            cpu_ms.unwrap_or_else(|| "?".into())
        );
    }
}
