//! `cargo xtask train`: trains a learner on one cell and writes its
//! training folder (model, learning curve, description, timing).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pursuit_env::Scenario;
use pursuit_experiments::{
    CellResult, LAST_DIR, LearnedMethod, LearnedModel, Learner, LearnerConfig, MODEL_DIR, Method,
    Summary, TrainSpec, Trained, builtin, check_episodes, evaluate, lock_folder, train_cell,
};
use pursuit_learn::dqn::DqnConfig;
use pursuit_learn::mappo::{Architecture, MappoConfig, Sampling};
use pursuit_learn::{Backend, CurvePoint};
use pursuit_reward::{RewardConfig, Scheme};

use crate::cli;

/// Arguments of `cargo xtask train`; flags override the configuration file.
#[derive(Args)]
pub struct TrainArgs {
    /// The learner: mappo or dqn.
    #[arg(long, default_value = "mappo", value_parser = cli::learner)]
    method: Learner,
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
    /// MAPPO's architecture: slots (a model per spider count and grid) or
    /// set (one model for any spider and fly count and grid). Without
    /// `--config`, `set` trains configs/mappo-set.toml: one model on every
    /// cell of spider counts 1–4 × fly counts 1–10, saved as the
    /// `--spiders × --flies` cell's training folder.
    #[arg(long, value_parser = cli::kebab::<Architecture>)]
    architecture: Option<Architecture>,
    /// Training seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The learner's TOML configuration (default: configs/mappo.toml or
    /// configs/dqn.toml, the built-in defaults).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Burn backend (ndarray, flex; default: the configuration's, flex).
    #[arg(long, value_parser = cli::kebab::<Backend>)]
    backend: Option<Backend>,
    /// The training folder (default: runs/train/METHOD-NxM-REWARD-sSEED).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Episodes of the greedy evaluation after training, beside `closest`
    /// on the same seeds (0: none).
    #[arg(long, default_value_t = 200)]
    eval: u64,
}

/// The flags that override any learner's configuration.
struct Overrides {
    reward: Option<Scheme>,
    steps: Option<u64>,
    patience: Option<u64>,
    backend: Option<Backend>,
}

/// Applies `overrides` to one learner's configuration fields.
macro_rules! apply {
    ($config:expr, $o:expr) => {{
        let mut config = $config;
        if let Some(scheme) = $o.reward {
            config.reward = RewardConfig {
                scheme,
                ..config.reward
            };
        }
        config.total_steps = $o.steps.unwrap_or(config.total_steps);
        config.patience = $o.patience.unwrap_or(config.patience);
        config.backend = $o.backend.unwrap_or(config.backend);
        config
    }};
}

/// The learner's configuration: the file (or the defaults) with the flags applied.
fn learner_config(args: &TrainArgs) -> Result<LearnerConfig> {
    let learner = args.method;
    let text = match &args.config {
        Some(path) => Some(pursuit_env::read_config_file(path).context("--config")?),
        None => None,
    };
    let context = || match &args.config {
        Some(path) => format!("--config {}", path.display()),
        None => "in the default configuration".into(),
    };
    let o = Overrides {
        reward: args.reward,
        steps: args.steps,
        patience: args.patience,
        backend: args.backend,
    };
    Ok(match learner {
        Learner::Mappo => {
            let mut config = match (&text, args.architecture) {
                (Some(text), _) => MappoConfig::from_toml(text).with_context(context)?,
                (None, Some(Architecture::Set)) => MappoConfig::one_model(),
                (None, _) => MappoConfig::default(),
            };
            config.architecture = args.architecture.unwrap_or(config.architecture);
            LearnerConfig::Mappo(apply!(config, o).check().with_context(context)?)
        }
        Learner::Dqn if args.architecture.is_some() => {
            bail!("--architecture applies to --method mappo only (DQN has one architecture)")
        }
        Learner::Dqn => {
            let config = match &text {
                Some(text) => DqnConfig::from_toml(text).with_context(context)?,
                None => DqnConfig::default(),
            };
            LearnerConfig::Dqn(apply!(config, o).check().with_context(context)?)
        }
    })
}

/// Checks every flag and the configuration; trains nothing and writes nothing.
pub fn prepare(args: &TrainArgs) -> Result<(TrainSpec, PathBuf)> {
    if args.eval != 0 {
        check_episodes("--eval", args.eval).context("--eval (0: no evaluation)")?;
    }
    let learner = learner_config(args)?;
    let scheme = match &learner {
        LearnerConfig::Mappo(c) => c.reward.scheme,
        LearnerConfig::Dqn(c) => c.reward.scheme,
    };
    let rules = cli::rules(&args.rules).context("--rules")?;
    let scenario = Scenario::new(rules, args.spiders, args.flies)
        .with_context(|| format!("--spiders {} --flies {}", args.spiders, args.flies))?;
    let name = match &learner {
        LearnerConfig::Mappo(c) if c.architecture == Architecture::Set => "mappo-set",
        _ => args.method.name(),
    };
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/train/{}-{}x{}-{}-s{}",
            name,
            args.spiders,
            args.flies,
            scheme.name(),
            args.seed
        ))
    });
    let spec = TrainSpec {
        learner,
        scenario,
        seed: args.seed,
    };
    Ok((spec, out))
}

/// Runs the command.
pub fn run(args: &TrainArgs) -> Result<()> {
    let (spec, out) = prepare(args)?;
    let scenario = spec.scenario;
    let total_steps = match &spec.learner {
        LearnerConfig::Mappo(c) => c.total_steps,
        LearnerConfig::Dqn(c) => c.total_steps,
    };
    // Before any training: the folder is writable and no other run writes it.
    let _lock = lock_folder(&out).context("--out")?;
    let bar = ProgressBar::new(total_steps).with_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {human_pos}/{human_len} steps, {msg}, {elapsed} elapsed, ETA {eta}",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    bar.set_prefix(format!(
        "{} {}×{}",
        args.method.name(),
        args.spiders,
        args.flies
    ));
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
        let here = pursuit_learn::kernels();
        if let Some(there) = trained.other_kernels(&here) {
            eprintln!(
                "warning: it was trained where Burn's kernels are `{there}`; this machine's are \
                 `{here}`, and training it here would give another model"
            );
        }
    }
    let t = last.timing;
    let cpu = trained
        .cpu_seconds
        .map_or(String::new(), |cpu| format!(", {cpu:.1} s of CPU time"));
    println!(
        "trained {} steps in {:.1} s{cpu} ({:.0} steps/s): rollout {:.1} s (network inference {:.1} s), updates {:.1} s",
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
    println!(
        "best model (highest mean training reward) at {} steps, in {}/; last model in {}/",
        trained.best_step, MODEL_DIR, LAST_DIR
    );
    if trained.steps_per_fly_count.len() > 1 {
        let total: u64 = trained.steps_per_fly_count.iter().map(|(_, s)| s).sum();
        let shares: Vec<String> = trained
            .steps_per_fly_count
            .iter()
            .map(|(flies, steps)| format!("{flies}: {:.2}%", 100.0 * *steps as f64 / total as f64))
            .collect();
        println!(
            "share of training steps by fly count: {}",
            shares.join(", ")
        );
    }
    println!("wrote {}", out.display());
    if args.eval > 0 {
        evaluate_against_closest(args.method, &out, &trained, &scenario, args.eval)?;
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

/// Greedy evaluation of the best and the last model beside `closest` on
/// the experiment runner's default evaluation seed.
fn evaluate_against_closest(
    learner: Learner,
    out: &std::path::Path,
    trained: &Trained,
    scenario: &Scenario,
    episodes: u64,
) -> Result<()> {
    const SEED: u64 = 2024;
    let served = |name: String, dir: &str, model: &LearnedModel| {
        LearnedMethod::from_models(name, vec![(out.join(dir), model.clone())], Sampling::Greedy)
    };
    let best = served(learner.name().into(), MODEL_DIR, &trained.model);
    let last = served(format!("{}-last", learner.name()), LAST_DIR, &trained.last);
    let closest = builtin("closest", &Default::default())?;
    let reward = RewardConfig::default();
    for method in [&best as &dyn Method, &last, closest.as_ref()] {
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
            "eval {:<10} length {:7.2} ± {:.2}, captured all {:5.1}%, reward {:8.2} ± {:.2} ({} episodes, seed {SEED})",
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
