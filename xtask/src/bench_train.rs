//! `cargo xtask bench-train`: trains the same fixed budget on every Burn
//! backend and prints environment steps per second for each, with where
//! the time went, and the ratio of each backend to the first.

use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use pursuit_env::Scenario;
use pursuit_experiments::{Learner, LearnerConfig, TrainSpec, thread_cpu_seconds, train_cell};
use pursuit_learn::Backend;
use pursuit_learn::dqn::DqnConfig;
use pursuit_learn::mappo::MappoConfig;

use crate::cli;

/// Arguments of `cargo xtask bench-train`.
#[derive(Args)]
pub struct BenchTrainArgs {
    /// The learner: mappo or dqn.
    #[arg(long, default_value = "mappo", value_parser = cli::learner)]
    method: Learner,
    /// Spiders of the cell.
    #[arg(long, default_value_t = 4)]
    spiders: usize,
    /// Flies of the cell.
    #[arg(long, default_value_t = 10)]
    flies: usize,
    /// Environment steps per backend (the default hyper-parameters otherwise).
    #[arg(long, default_value_t = 102_400)]
    steps: u64,
}

/// Checks every flag: the cell and the steps, rounded up to whole
/// iterations (with a note when they were); trains nothing.
pub fn prepare(args: &BenchTrainArgs) -> Result<(Scenario, u64, String)> {
    let learner = args.method;
    let scenario = Scenario::paper(args.spiders, args.flies)
        .with_context(|| format!("--spiders {} --flies {}", args.spiders, args.flies))?;
    // Training runs whole iterations: MAPPO's updates of steps_per_update
    // steps, DQN's steps of every environment copy at once.
    let (unit, what) = match learner {
        Learner::Mappo => (
            MappoConfig::default().steps_per_update as u64,
            "one MAPPO update",
        ),
        Learner::Dqn => (
            DqnConfig::default().envs as u64,
            "one step of every DQN environment",
        ),
    };
    if args.steps < unit {
        bail!("--steps {}: at least {unit} ({what})", args.steps);
    }
    let steps = args
        .steps
        .checked_next_multiple_of(unit)
        .with_context(|| format!("--steps {}: too large", args.steps))?;
    let rounded = if steps == args.steps {
        String::new()
    } else {
        format!(
            " (--steps {} rounded up to whole iterations of {unit})",
            args.steps
        )
    };
    Ok((scenario, steps, rounded))
}

/// Runs the command.
pub fn run(args: &BenchTrainArgs) -> Result<()> {
    let learner = args.method;
    let (scenario, steps, rounded) = prepare(args)?;
    println!(
        "{} on {}×{} (paper rules), {steps} environment steps per backend{rounded}, default hyper-parameters, no early stopping",
        args.method.name(),
        args.spiders,
        args.flies,
    );
    let dir = std::env::temp_dir().join(format!("pursuit-bench-train-{}", std::process::id()));
    let mut first: Option<f64> = None;
    for backend in Backend::ALL {
        let config = match learner {
            Learner::Mappo => LearnerConfig::Mappo(
                MappoConfig {
                    backend,
                    total_steps: steps,
                    patience: 0,
                    ..MappoConfig::default()
                }
                .check()?,
            ),
            Learner::Dqn => LearnerConfig::Dqn(
                DqnConfig {
                    backend,
                    total_steps: steps,
                    patience: 0,
                    ..DqnConfig::default()
                }
                .check()?,
            ),
        };
        let spec = TrainSpec {
            learner: config,
            scenario,
            seed: 1,
        };
        let _ = std::fs::remove_dir_all(&dir);
        let (wall, cpu) = (Instant::now(), thread_cpu_seconds());
        let trained = train_cell(&dir, &spec, &mut |_| {})?;
        let wall = wall.elapsed().as_secs_f64();
        let cpu = cpu.and_then(|start| Some(thread_cpu_seconds()? - start));
        let last = trained.curve.last().context("no update was made")?;
        let t = last.timing;
        let per_cpu = cpu.map(|c| last.steps as f64 / c);
        let rate = per_cpu.unwrap_or(last.steps as f64 / wall);
        let ratio = first.map_or(1.0, |f| rate / f);
        first.get_or_insert(rate);
        println!(
            "{:8} {:6.0} steps/s wall, {} steps/s CPU ({ratio:.2}× {}) | rollout {:.1} s (inference {:.1} s), update {:.1} s | 1,000,000 steps ≈ {:.0} s",
            backend.name(),
            last.steps as f64 / wall,
            per_cpu.map_or("n/a".into(), |r| format!("{r:.0}")),
            Backend::ALL[0].name(),
            t.rollout_secs,
            t.inference_secs,
            t.update_secs,
            1e6 / rate,
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
