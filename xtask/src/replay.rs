//! `cargo xtask replay`: one evaluation episode, played by one or more
//! methods side by side, as a self-contained HTML page (and optionally the
//! record as JSON and an animated SVG).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use pursuit_env::Scenario;
use pursuit_experiments::Method;
use pursuit_replay::{EpisodeSpec, SvgConfig, animated_svg, html, record, write_atomic};
use pursuit_reward::{RewardConfig, Scheme};

use crate::cli;
use crate::eval::RolloutArgs;

/// Arguments of `cargo xtask replay`.
#[derive(Args)]
pub struct ReplayArgs {
    /// Methods, comma-separated, played side by side from the same initial
    /// state: random, closest, hungarian-greedy, rollout, rollout-joint,
    /// optimal, mappo, dqn (need --model).
    #[arg(long, default_value = "closest")]
    method: String,
    /// Model folders for learned methods, as for `cargo xtask eval`.
    #[arg(long, value_delimiter = ',')]
    model: Vec<PathBuf>,
    /// Learned methods sample actions instead of taking the most probable one.
    #[arg(long)]
    stochastic: bool,
    /// A rule preset (paper, contact, ma-gym) or a rules TOML file.
    #[arg(long, default_value = "paper")]
    rules: String,
    /// Spiders.
    #[arg(long, default_value_t = 4)]
    spiders: usize,
    /// Flies.
    #[arg(long, default_value_t = 10)]
    flies: usize,
    /// Evaluation seed: the episode is episode K of `cargo xtask eval --seed S`.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The episode's index K in that evaluation.
    #[arg(long, default_value_t = 0)]
    episode: u64,
    /// Episodes in that evaluation (`--episode` must be below it).
    #[arg(long, default_value_t = 1000)]
    episodes: u64,
    /// The reward scheme whose components the player shows.
    #[arg(long, default_value = "hungarian", value_parser = cli::scheme)]
    reward: Scheme,
    /// The HTML page (default: `runs/replay/<methods>-<N>x<M>-seed<S>-episode<K>.html`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the record (docs/replay-schema.md) as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Also write an animated SVG (no script; for READMEs) here.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// The SVG shows at most this many steps of each method.
    #[arg(long)]
    svg_steps: Option<u32>,
    /// Seconds per step in the SVG.
    #[arg(long, default_value_t = 0.3)]
    svg_step_seconds: f64,
    #[command(flatten)]
    rollout: RolloutArgs,
}

/// Runs the command.
pub fn run(args: &ReplayArgs) -> Result<()> {
    let rules = cli::rules(&args.rules).context("--rules")?;
    let scenario = Scenario::new(rules, args.spiders, args.flies)
        .with_context(|| format!("--spiders {} --flies {}", args.spiders, args.flies))?;
    let names: Vec<&str> = args.method.split(',').map(str::trim).collect();
    let params = args.rollout.params(&names)?;
    crate::eval::check_models_used(&args.model, &names)?;
    let methods = names
        .iter()
        .map(|name| cli::method(name, &params, &args.model, args.stochastic))
        .collect::<Result<Vec<_>>>()?;
    let methods: Vec<&dyn Method> = methods.iter().map(|m| m.as_ref()).collect();
    if !(args.svg_step_seconds.is_finite() && args.svg_step_seconds > 0.0) {
        bail!(
            "--svg-step-seconds {}: must be a number of seconds above 0",
            args.svg_step_seconds
        );
    }
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("runs/replay").join(format!(
            "{}-{}x{}-seed{}-episode{}.html",
            names.join("+"),
            args.spiders,
            args.flies,
            args.seed,
            args.episode
        ))
    });
    // Before the episode is played: every output's folder can be made.
    for path in [Some(&out), args.json.as_ref(), args.svg.as_ref()]
        .into_iter()
        .flatten()
    {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating the folder of {}", path.display()))?;
        }
    }
    let spec = EpisodeSpec {
        rules: args.rules.clone(),
        reward: RewardConfig::with_scheme(args.reward),
        seed: args.seed,
        episode: args.episode,
        episodes: args.episodes,
    };
    let replay = record(&scenario, &methods, &spec).with_context(|| {
        format!(
            "recording episode {} of seed {} on {} × {}",
            args.episode, args.seed, args.spiders, args.flies
        )
    })?;
    let page = html(&replay)?;
    write_atomic(&out, page.as_bytes())?;
    for track in &replay.tracks {
        println!(
            "{:<18} {:>4} steps, {}/{} flies caught, team reward {:.2}",
            track.method, track.length, track.captured, replay.flies, track.team_reward
        );
    }
    println!("wrote {} ({} bytes)", out.display(), page.len());
    if let Some(path) = &args.json {
        let text = serde_json::to_string(&replay)?;
        write_atomic(path, text.as_bytes())?;
        println!("wrote {} ({} bytes)", path.display(), text.len());
    }
    if let Some(path) = &args.svg {
        let config = SvgConfig {
            step_seconds: args.svg_step_seconds,
            max_steps: args.svg_steps,
            ..SvgConfig::default()
        };
        let svg = animated_svg(&replay, &config);
        write_atomic(path, svg.as_bytes())?;
        println!("wrote {} ({} bytes)", path.display(), svg.len());
    }
    Ok(())
}
