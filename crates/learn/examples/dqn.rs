//! Trains independent DQN learners on one cell and evaluates the greedy
//! policy against the `closest` and `random` heuristics on the same
//! evaluation seeds, with the experiment runner's episode protocol (see
//! `common`).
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

mod common;

use std::time::Instant;

use pursuit_env::Scenario;
use pursuit_learn::Training;
use pursuit_learn::dqn::{self, DqnConfig, DqnModel, ValidDqnConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = common::Args::parse(|_, _| Ok(false))?;
    let config = DqnConfig::from_toml(&args.toml)?.check()?;
    let scenario = args.scenario()?;
    println!("{}", config.to_toml());
    let model = match &args.load {
        Some(dir) => {
            println!("loading {dir}");
            DqnModel::load(dir)?
        }
        None => train(&config, scenario, args.seed, args.out.as_deref())?,
    };
    if args.eval == 0 {
        return Ok(());
    }
    let mut policy = model.policy(&scenario)?;
    common::evaluate(&args, &scenario, "dqn", &mut policy)
}

fn train(
    config: &ValidDqnConfig,
    scenario: Scenario,
    seed: u64,
    out: Option<&str>,
) -> Result<DqnModel, Box<dyn std::error::Error>> {
    let started = Instant::now();
    let mut points = 0u64;
    let Training {
        best: model, curve, ..
    } = dqn::train(config, scenario, seed, &mut |p| {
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
    let last = curve.last().expect("at least one curve point");
    common::report_training(last.steps, last.timing, started);
    if let Some(dir) = out {
        model.save(dir)?;
        println!("saved to {dir}");
    }
    Ok(model)
}
