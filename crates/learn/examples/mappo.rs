//! Trains MAPPO on one cell and evaluates the policy (greedy by default)
//! against the `closest` and `random` heuristics on the same evaluation
//! seeds, with the experiment runner's episode protocol (see `common`).
//!
//! ```text
//! cargo run --release -p pursuit-learn --example mappo -- \
//!     spiders=4 flies=10 seed=1 eval=200 config=my.toml out=runs/mappo-4x10 sampling=greedy \
//!     [any top-level MappoConfig key=value, e.g. total_steps=200000 backend=flex]
//! ```
//!
//! Prints a line per 10 updates, the timing breakdown and the evaluation;
//! `load=<model folder>` evaluates a saved model instead of training.

mod common;

use std::time::Instant;

use pursuit_env::Scenario;
use pursuit_learn::Training;
use pursuit_learn::mappo::{self, MappoConfig, MappoModel, Sampling, ValidMappoConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut sampling = Sampling::Greedy;
    let args = common::Args::parse(|key, value| {
        if key != "sampling" {
            return Ok(false);
        }
        sampling = match value {
            "greedy" => Sampling::Greedy,
            "stochastic" => Sampling::Stochastic,
            _ => return Err("sampling is greedy or stochastic".into()),
        };
        Ok(true)
    })?;
    let config = MappoConfig::from_toml(&args.toml)?.check()?;
    let scenario = args.scenario()?;
    println!("{}", config.to_toml());
    let model = match &args.load {
        Some(dir) => {
            println!("loading {dir}");
            MappoModel::load(dir)?
        }
        None => train(&config, scenario, args.seed, args.out.as_deref())?,
    };
    if args.eval == 0 {
        return Ok(());
    }
    let mut policy = model.policy(&scenario, sampling)?;
    common::evaluate(&args, &scenario, "mappo", &mut policy)
}

fn train(
    config: &ValidMappoConfig,
    scenario: Scenario,
    seed: u64,
    out: Option<&str>,
) -> Result<MappoModel, Box<dyn std::error::Error>> {
    let started = Instant::now();
    let Training {
        best: model, curve, ..
    } = mappo::train(config, scenario, seed, &mut |p| {
        if p.updates % 10 == 0 {
            println!(
                "steps {:8} reward {:8.2} length {:6.1} capture {:4.2} | pl {:+.4} vl {:.4} ent {:.3} | {:.0} steps/s",
                p.steps,
                p.mean_reward.unwrap_or(f32::NAN),
                p.mean_length.unwrap_or(f32::NAN),
                p.capture_rate.unwrap_or(f32::NAN),
                p.policy_loss,
                p.value_loss,
                p.entropy,
                p.timing.steps_per_second,
            );
        }
    })?;
    let last = curve.last().expect("at least one update");
    common::report_training(last.steps, last.timing, started);
    if let Some(dir) = out {
        model.save(dir)?;
        println!("saved to {dir}");
    }
    Ok(model)
}
