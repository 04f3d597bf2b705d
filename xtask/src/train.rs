//! `cargo xtask train`: trains a learner on one cell and writes its
//! training folder (model, learning curve, description, timing).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pursuit_env::Scenario;
use pursuit_experiments::{
    CellResult, LearnerConfig, MODEL_DIR, MappoMethod, Method, Summary, TrainSpec, builtin,
    evaluate, train_cell,
};
use pursuit_learn::mappo::{MappoConfig, Sampling};
use pursuit_learn::{Backend, CurvePoint};
use pursuit_reward::{RewardConfig, Scheme};

use crate::cli;

/// Arguments of `cargo xtask train`; flags override the configuration file.
#[derive(Args)]
pub struct TrainArgs {
    /// The learner: mappo.
    #[arg(long, default_value = "mappo")]
    method: String,
    /// Spiders of the cell.
    #[arg(long, default_value_t = 4)]
    spiders: usize,
    /// Flies of the cell.
    #[arg(long, default_value_t = 10)]
    flies: usize,
    /// A rule preset (paper, contact, ma-gym) or a rules TOML file.
    #[arg(long, default_value = "paper")]
    rules: String,
    /// The reward scheme trained on (default: the configuration's, hungarian).
    #[arg(long, value_parser = cli::scheme)]
    reward: Option<Scheme>,
    /// Training budget in environment steps (default: the configuration's, 1,000,000).
    #[arg(long)]
    steps: Option<u64>,
    /// Early-stopping patience in environment steps (default: the
    /// configuration's, 100,000; 0 trains the whole budget).
    #[arg(long)]
    patience: Option<u64>,
    /// Training seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The learner's TOML configuration (default: the paper's hyper-parameters).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Burn backend (ndarray, flex; default: the configuration's, ndarray).
    #[arg(long, value_parser = cli::kebab::<Backend>)]
    backend: Option<Backend>,
    /// The training folder (default: runs/train/<method>-<N>x<M>-<reward>-s<seed>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Episodes of the greedy evaluation after training, beside `closest`
    /// on the same seeds (0: none).
    #[arg(long, default_value_t = 200)]
    eval: u64,
}

/// Runs the command.
pub fn run(args: &TrainArgs) -> Result<()> {
    if args.method != "mappo" {
        bail!("--method {:?}: the learners are mappo", args.method);
    }
    let mut config = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            MappoConfig::from_toml(&text).with_context(|| format!("in {}", path.display()))?
        }
        None => MappoConfig::default(),
    };
    if let Some(scheme) = args.reward {
        config.reward = RewardConfig {
            scheme,
            ..config.reward
        };
    }
    config.total_steps = args.steps.unwrap_or(config.total_steps);
    config.backend = args.backend.unwrap_or(config.backend);
    config.patience = args.patience.unwrap_or(config.patience);
    let config = config.check()?;
    let rules = cli::rules(&args.rules)?;
    let scenario = Scenario::new(rules, args.spiders, args.flies)
        .with_context(|| format!("{} spiders × {} flies", args.spiders, args.flies))?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/train/{}-{}x{}-{}-s{}",
            args.method,
            args.spiders,
            args.flies,
            config.reward.scheme.name(),
            args.seed
        ))
    });
    let spec = TrainSpec {
        learner: LearnerConfig::Mappo(config.clone()),
        scenario,
        seed: args.seed,
    };
    let bar = ProgressBar::new(config.total_steps).with_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {human_pos}/{human_len} steps, {msg}, {elapsed} elapsed, ETA {eta}",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("{} {}×{}", args.method, args.spiders, args.flies));
    let trained = train_cell(&out, &spec, &mut |point| show(&bar, point))?;
    bar.finish_and_clear();
    let last = trained
        .curve
        .last()
        .context("the training made no update")?;
    if trained.reused {
        println!(
            "{} already holds this training (delete it to train again); reusing it",
            out.display()
        );
    }
    let t = last.timing;
    println!(
        "trained {} steps in {:.1} s ({:.0} steps/s): rollout {:.1} s (network inference {:.1} s), updates {:.1} s",
        last.steps,
        trained.wall_seconds,
        last.steps as f64 / trained.wall_seconds,
        t.rollout_secs,
        t.inference_secs,
        t.update_secs
    );
    println!(
        "last {} episodes: mean length {}, mean reward {}",
        last.episodes.min(100),
        opt(last.mean_length),
        opt(last.mean_reward)
    );
    println!("wrote {} (model in {}/)", out.display(), MODEL_DIR);
    if args.eval > 0 {
        evaluate_against_closest(&out, &scenario, args.eval)?;
    }
    Ok(())
}

fn show(bar: &ProgressBar, point: &CurvePoint) {
    bar.set_position(point.steps);
    bar.set_message(format!(
        "{:.0} steps/s, length {}, reward {}",
        point.timing.steps_per_second,
        opt(point.mean_length),
        opt(point.mean_reward)
    ));
}

fn opt(value: Option<f32>) -> String {
    value.map_or_else(|| "–".into(), |v| format!("{v:.2}"))
}

/// Greedy evaluation of the new model beside `closest` on the experiment
/// runner's default evaluation seed.
fn evaluate_against_closest(
    out: &std::path::Path,
    scenario: &Scenario,
    episodes: u64,
) -> Result<()> {
    const SEED: u64 = 2024;
    let learned = MappoMethod::load("mappo", &[out.join(MODEL_DIR)], Sampling::Greedy)?;
    let closest = builtin("closest", &Default::default())?;
    let reward = RewardConfig::default();
    for method in [&learned as &dyn Method, closest.as_ref()] {
        method.policy(scenario)?;
        let episodes = evaluate(
            scenario,
            || method.policy(scenario).expect("built once above"),
            &reward,
            episodes,
            SEED,
            &|| {},
        );
        let summary = Summary::of(&episodes, scenario.flies());
        let r = CellResult::new(&method.name(), "", scenario, SEED, &summary);
        println!(
            "eval {:<8} length {:7.2} ± {:.2}, captured all {:5.1}%, reward {:8.2} ± {:.2} ({} episodes, seed {SEED})",
            r.method,
            r.mean_length,
            r.ci95_length,
            100.0 * r.capture_rate,
            r.mean_reward,
            r.ci95_reward,
            r.episodes
        );
    }
    Ok(())
}
