//! `cargo xtask ablation`: MAPPO with each reward scheme on 4 spiders × 10
//! flies, evaluated on the same seeds; writes Table I and Fig. 3.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use pursuit_experiments::{
    Ablation, AblationConfig, Progress, TrainProgress, Trained, ablation_jobs, check_episodes,
    check_threads, lock_folder, run_ablation, unstated_keys, write_ablation,
};
use pursuit_learn::CurvePoint;

/// Arguments of `cargo xtask ablation`; each flag overrides the configuration.
#[derive(Args)]
pub struct AblationArgs {
    /// The ablation TOML (default: the built-in defaults, identical to configs/ablation.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Training budget per variant in environment steps.
    #[arg(long)]
    steps: Option<u64>,
    /// Evaluation episodes per method (2 to 1,000,000).
    #[arg(long)]
    episodes: Option<u64>,
    /// Worker threads (0: every core). Results do not depend on it. At most 1,024.
    #[arg(long)]
    threads: Option<usize>,
    /// The run folder.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Training seeds, comma-separated (each variant is trained once per seed).
    #[arg(long, value_delimiter = ',')]
    seeds: Option<Vec<u64>>,
    /// Not a flag: the fuzz harness checks configurations without printing.
    #[arg(skip)]
    pub quiet: bool,
}

/// One bar per variant's training, then one over evaluation episodes.
struct Bars {
    training: Vec<ProgressBar>,
    evaluation: ProgressBar,
}

impl Progress for Bars {
    fn episode_done(&self) {
        self.evaluation.inc(1);
    }
}

impl TrainProgress for Bars {
    fn point(&self, index: usize, point: &CurvePoint) {
        let bar = &self.training[index];
        bar.set_position(point.steps);
        bar.set_message(format!(
            "{:.0} steps/s, length {}, reward {}",
            point.timing.steps_per_second,
            point.mean_length.map_or("–".into(), |v| format!("{v:.1}")),
            point.mean_reward.map_or("–".into(), |v| format!("{v:.1}")),
        ));
    }

    fn trained(&self, index: usize, trained: &Trained) {
        let bar = &self.training[index];
        let steps = trained.curve.last().map_or(0, |p| p.steps);
        bar.set_position(steps);
        bar.finish_with_message(format!(
            "{} after {steps} steps, {:.0} s",
            if trained.reused { "reused" } else { "done" },
            trained.wall_seconds
        ));
    }
}

/// Checks every flag and the configuration; runs nothing and writes nothing.
pub fn prepare(args: &AblationArgs) -> Result<(AblationConfig, Ablation)> {
    // The flags first, so that the message names the flag, not the key.
    if let Some(episodes) = args.episodes {
        check_episodes("--episodes", episodes)?;
    }
    if let Some(threads) = args.threads {
        check_threads("--threads", threads)?;
    }
    let mut config = match &args.config {
        Some(path) => {
            let text = pursuit_env::read_config_file(path).context("--config")?;
            let config = AblationConfig::from_toml(&text)
                .with_context(|| format!("--config {}", path.display()))?;
            let unstated = unstated_keys::<AblationConfig>(&text);
            if !unstated.is_empty() && !args.quiet {
                eprintln!(
                    "{} leaves at their defaults: {}",
                    path.display(),
                    unstated.join(", ")
                );
            }
            config
        }
        None => AblationConfig::default(),
    };
    config.mappo.total_steps = args.steps.unwrap_or(config.mappo.total_steps);
    config.episodes = args.episodes.unwrap_or(config.episodes);
    config.threads = args.threads.unwrap_or(config.threads);
    config.out = args.out.clone().unwrap_or(config.out);
    if let Some(seeds) = &args.seeds {
        config.seeds = seeds.clone();
    }
    let ablation = config.validate()?;
    Ok((config, ablation))
}

/// Runs the command.
pub fn run(args: &AblationArgs) -> Result<()> {
    let (config, ablation) = prepare(args)?;
    // Before any training: the folder is writable and no other run writes it.
    let lock = lock_folder(&config.out).context("--out")?;
    lock.mark_incomplete("a `cargo xtask ablation` run")?;
    let multi = MultiProgress::new();
    let style = ProgressStyle::with_template(
        "{prefix:>15} [{bar:30}] {human_pos}/{human_len} {msg} ({elapsed})",
    )
    .expect("static template")
    .progress_chars("=> ");
    let jobs = ablation_jobs(&ablation);
    let training = jobs
        .iter()
        .map(|(name, seed, mappo)| {
            let bar = multi.add(ProgressBar::new(mappo.total_steps).with_style(style.clone()));
            bar.set_prefix(format!("{name} s{seed}"));
            bar
        })
        .collect();
    let methods = (jobs.len() + config.baselines.len()) as u64;
    let evaluation =
        multi.add(ProgressBar::new(methods * config.episodes).with_style(style.clone()));
    evaluation.set_prefix("evaluation");
    evaluation.set_message("episodes");
    let bars = Bars {
        training,
        evaluation,
    };
    let started = Instant::now();
    let results = run_ablation(&ablation, &bars)?;
    let wall = started.elapsed().as_secs_f64();
    bars.evaluation.finish_and_clear();
    let files = write_ablation(&config.out, &ablation, &results, wall)?;
    println!(
        "ablation in {wall:.1} s; Table I (learned: mean over seeds [95% interval over seeds]):"
    );
    let summaries = pursuit_experiments::seed_summaries(&results.evaluation, &config.statistics);
    for s in &summaries {
        println!(
            "  {:<16} length {:<24} reward {}",
            s.method,
            s.length.format(2),
            s.reward.format(2)
        );
    }
    lock.complete()?;
    println!("wrote {}:", config.out.display());
    for file in &files {
        println!("  {}", file.display());
    }
    Ok(())
}
