//! `cargo xtask eval`: Monte-Carlo evaluation of methods on one or more cells.

use std::io::Write;

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pursuit_env::Scenario;
use pursuit_experiments::{
    CellResult, EvalPlan, Learner, Method, MethodParams, check_episodes, check_threads,
    evaluate_cells, method_by_name,
};
use pursuit_learn::OtherRules;
use pursuit_learn::mappo::Sampling;
use pursuit_reward::{RewardConfig, Scheme};
use pursuit_rollout::{BasePolicy, Horizon, RolloutConfig, Search};

use crate::cli;

/// Arguments of `cargo xtask eval`.
#[derive(Args)]
pub struct EvalArgs {
    /// Methods, comma-separated: random, closest, hungarian-greedy, rollout,
    /// rollout-joint, optimal (small scenarios only: solved exactly first),
    /// mappo, dqn (need --model).
    #[arg(long, default_value = "closest")]
    method: String,
    /// A rule preset (paper, contact, ma-gym) or a rules TOML file.
    #[arg(long, default_value = "paper")]
    rules: String,
    /// Spider counts: `4`, `1,2`, `1-4`.
    #[arg(long, default_value = "4")]
    spiders: String,
    /// Fly counts: `10`, `1,5`, `1-10`.
    #[arg(long, default_value = "10")]
    flies: String,
    /// Episodes per cell (2 to 1,000,000).
    #[arg(long, default_value_t = 1000)]
    episodes: u64,
    /// Evaluation seed: equal seeds give every method the same initial states.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The reward scheme that scores episodes (mean_reward).
    #[arg(long, default_value = "hungarian", value_parser = cli::scheme)]
    reward: Scheme,
    /// Worker threads (default: all cores). Results do not depend on it. At most 1,024.
    #[arg(long)]
    threads: Option<usize>,
    /// Model folders for learned methods (mappo, dqn): a folder holding
    /// `model.toml`, or one above such folders (a training or run folder);
    /// repeat the flag or separate with commas. Each cell is served by the
    /// model trained on exactly its shape, else by the first that can serve it.
    #[arg(long, value_delimiter = ',')]
    model: Vec<PathBuf>,
    /// Learned methods sample actions from their policy instead of taking
    /// the most probable one.
    #[arg(long)]
    stochastic: bool,
    /// Let learned models serve rules they were not trained for (other
    /// collision, capture or fly-move rules, or another step limit); without
    /// it such a cell is an error.
    #[arg(long)]
    allow_other_rules: bool,
    /// Print one JSON object per evaluated cell, one per line.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    rollout: RolloutArgs,
}

/// The Rollout planner's parameters (`--method rollout`); unset flags keep
/// the planner's defaults.
#[derive(Args)]
pub struct RolloutArgs {
    /// Rollout: base-policy steps simulated after the first step.
    #[arg(long)]
    depth: Option<u32>,
    /// Rollout: sampled fly futures per candidate action.
    #[arg(long)]
    samples: Option<u32>,
    /// Rollout: base policy (closest, hungarian-greedy).
    #[arg(long, value_parser = cli::kebab::<BasePolicy>)]
    base: Option<BasePolicy>,
    /// Rollout: horizon (fixed, episode).
    #[arg(long, value_parser = cli::kebab::<Horizon>)]
    horizon: Option<Horizon>,
    /// Rollout: search (agent-by-agent, joint).
    #[arg(long, value_parser = cli::kebab::<Search>)]
    search: Option<Search>,
}

impl RolloutArgs {
    /// The planner's configuration with these flags applied.
    pub fn apply(&self, mut config: RolloutConfig) -> RolloutConfig {
        config.depth = self.depth.unwrap_or(config.depth);
        config.samples = self.samples.unwrap_or(config.samples);
        config.base = self.base.unwrap_or(config.base);
        config.horizon = self.horizon.unwrap_or(config.horizon);
        config.search = self.search.unwrap_or(config.search);
        config
    }

    /// The flags given, as written on the command line.
    fn given(&self) -> Vec<&'static str> {
        let flags = [
            (self.depth.is_some(), "--depth"),
            (self.samples.is_some(), "--samples"),
            (self.base.is_some(), "--base"),
            (self.horizon.is_some(), "--horizon"),
            (self.search.is_some(), "--search"),
        ];
        flags.into_iter().filter(|f| f.0).map(|f| f.1).collect()
    }

    /// The method parameters with these flags applied, checked before any
    /// work: a flag that no method of `methods` reads is an error (it would
    /// be ignored without a word), and so are values the planner refuses.
    pub fn params(&self, methods: &[&str]) -> Result<MethodParams> {
        let given = self.given();
        let rollout = self.apply(RolloutConfig::default());
        if !given.is_empty() {
            if !methods.iter().any(|m| m.starts_with("rollout")) {
                bail!(
                    "{} applies only to --method rollout or rollout-joint, and the methods are {}",
                    given.join(", "),
                    methods.join(",")
                );
            }
            rollout
                .validate()
                .with_context(|| format!("{} (rollout)", given.join(", ")))?;
        }
        Ok(MethodParams {
            rollout,
            ..MethodParams::default()
        })
    }
}

/// Refuses `--model` when no method would read it.
pub fn check_models_used(models: &[PathBuf], methods: &[&str]) -> Result<()> {
    if !models.is_empty() && !methods.iter().any(|m| Learner::from_name(m).is_some()) {
        bail!(
            "--model is read only by the learned methods (mappo, dqn), and the methods are {}",
            methods.join(",")
        );
    }
    Ok(())
}

/// Everything `eval` checks and builds before the first episode.
pub struct Prepared {
    methods: Vec<Box<dyn Method>>,
    scenarios: Vec<Scenario>,
    plan: EvalPlan,
}

/// Checks every flag and builds the methods and cells; runs nothing.
pub fn prepare(args: &EvalArgs) -> Result<Prepared> {
    let rules = cli::rules(&args.rules).context("--rules")?;
    let spiders = cli::counts(&args.spiders).context("--spiders")?;
    let flies = cli::counts(&args.flies).context("--flies")?;
    check_episodes("--episodes", args.episodes)?;
    if let Some(threads) = args.threads {
        check_threads("--threads", threads)?;
    }
    let names: Vec<&str> = args.method.split(',').map(str::trim).collect();
    if let Some(i) = (1..names.len()).find(|&i| names[..i].contains(&names[i])) {
        bail!("--method {:?}: {} is listed twice", args.method, names[i]);
    }
    let params = args.rollout.params(&names)?;
    check_models_used(&args.model, &names)?;
    let sampling = if args.stochastic {
        Sampling::Stochastic
    } else {
        Sampling::Greedy
    };
    let other_rules = if args.allow_other_rules {
        OtherRules::Allow
    } else {
        OtherRules::Refuse
    };
    let methods = names
        .iter()
        .map(|name| method_by_name(name, &params, &args.model, sampling, other_rules))
        .collect::<Result<Vec<_>, _>>()
        .context("--method (learned methods take their models from --model PATH)")?;
    let mut scenarios = Vec::new();
    for &n in &spiders {
        for &m in &flies {
            scenarios.push(
                Scenario::new(rules, n, m).with_context(|| format!("--spiders {n} --flies {m}"))?,
            );
        }
    }
    let plan = EvalPlan {
        rules: args.rules.clone(),
        reward: RewardConfig::with_scheme(args.reward),
        episodes: args.episodes,
        seed: args.seed,
    };
    Ok(Prepared {
        methods,
        scenarios,
        plan,
    })
}

/// Runs the command.
pub fn run(args: &EvalArgs) -> Result<()> {
    let Prepared {
        methods,
        scenarios,
        plan,
    } = prepare(args)?;
    if let Some(threads) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .context("--threads")?;
    }
    let total = args.episodes * (scenarios.len() * methods.len()) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template(
            "{prefix:>28} [{bar:30}] {pos}/{len} episodes, {elapsed} elapsed, ETA {eta}",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    let on_cell = |method: &str, scenario: &Scenario| {
        bar.set_prefix(format!(
            "{method} {}×{}",
            scenario.spiders(),
            scenario.flies()
        ));
    };
    let results = evaluate_cells(&methods, &scenarios, &plan, &on_cell, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let mut out = std::io::stdout().lock();
    if args.json {
        for result in &results {
            writeln!(out, "{}", serde_json::to_string(result)?)?;
        }
    } else {
        print_table(&mut out, &results, args)?;
    }
    Ok(())
}

fn print_table(out: &mut impl Write, results: &[CellResult], args: &EvalArgs) -> Result<()> {
    writeln!(
        out,
        "rules {}, {} episodes per cell, seed {}, reward {}",
        args.rules,
        args.episodes,
        args.seed,
        args.reward.name()
    )?;
    writeln!(
        out,
        "{:<18} {:>3} {:>3} {:>18} {:>8} {:>20} {:>12}",
        "method", "N", "M", "length ± 95% CI", "captured", "team reward ± CI", "plan ms/step"
    )?;
    for r in results {
        writeln!(
            out,
            "{:<18} {:>3} {:>3} {:>10.3} ± {:<5.3} {:>7.1}% {:>10.2} ± {:<7.2} {:>12.5}",
            r.method,
            r.spiders,
            r.flies,
            r.mean_length,
            r.ci95_length,
            100.0 * r.capture_rate,
            r.mean_reward,
            r.ci95_reward,
            r.planning_ms
        )?;
    }
    Ok(())
}
