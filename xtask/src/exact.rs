//! `cargo xtask exact`: the optimal expected episode length of a small
//! scenario by value iteration, and the exact value of heuristic policies.

use anyhow::{Context, Result, bail};
use clap::Args;
use pursuit_env::{Rules, Scenario};
use pursuit_exact::{ExactConfig, Horizon, evaluate_policy, solve};
use pursuit_heuristics::Heuristic;

use crate::cli;

/// Arguments of `cargo xtask exact`.
#[derive(Args)]
pub struct ExactArgs {
    /// A rule preset (paper, contact, ma-gym) or a rules TOML file.
    #[arg(long, default_value = "paper")]
    rules: String,
    /// Spiders.
    #[arg(long, default_value_t = 1)]
    spiders: usize,
    /// Flies.
    #[arg(long, default_value_t = 1)]
    flies: usize,
    /// The grid as `W×H` or `WxH` (default: the rules' grid).
    #[arg(long)]
    grid: Option<String>,
    /// Also evaluate these policies exactly, comma-separated (closest,
    /// hungarian-greedy), over the rules' max_steps horizon.
    #[arg(long)]
    policy: Option<String>,
    /// Memory limit in GiB for the solver's arrays.
    #[arg(long, default_value_t = 4.0)]
    max_gib: f64,
}

fn grid(spec: &str, rules: Rules) -> Result<Rules> {
    let Some((w, h)) = spec.split_once(['x', '×', 'X']) else {
        bail!("--grid {spec:?}: expected W×H, such as 5x5");
    };
    let parse = |s: &str| {
        s.trim()
            .parse::<u16>()
            .with_context(|| format!("--grid {spec:?}: {s:?} is not a side length"))
    };
    Ok(Rules {
        width: parse(w)?,
        height: parse(h)?,
        ..rules
    })
}

/// Runs the command.
pub fn run(args: &ExactArgs) -> Result<()> {
    let mut rules = cli::rules(&args.rules)?;
    if let Some(spec) = &args.grid {
        rules = grid(spec, rules)?;
    }
    let scenario = Scenario::new(rules, args.spiders, args.flies)
        .with_context(|| format!("{} spiders × {} flies", args.spiders, args.flies))?;
    let config = ExactConfig {
        max_bytes: (args.max_gib * f64::from(1u32 << 30)) as u64,
        ..ExactConfig::default()
    };
    let policies = match &args.policy {
        Some(list) => list
            .split(',')
            .map(|name| {
                Heuristic::from_name(name.trim())
                    .filter(|h| *h != Heuristic::Random)
                    .with_context(|| {
                        format!("--policy {name:?}: expected closest or hungarian-greedy")
                    })
            })
            .collect::<Result<Vec<_>>>()?,
        None => Vec::new(),
    };
    println!(
        "rules {}, {}×{} grid, {} spiders × {} flies, tolerance {:e}",
        args.rules, rules.width, rules.height, args.spiders, args.flies, config.tolerance
    );
    let solution = solve(&scenario, &config)?;
    println!(
        "optimal mean episode length {:.6} (upper bound {:.6}); {} states, {} sweeps, {:.2} s, {:.1} MiB",
        solution.mean_over_resets,
        solution.mean_upper_bound,
        solution.states,
        solution.sweeps,
        solution.seconds,
        solution.bytes as f64 / f64::from(1u32 << 20)
    );
    for heuristic in policies {
        let mut policy = heuristic.policy();
        let value = evaluate_policy(
            &scenario,
            policy.as_mut(),
            Horizon::Steps(rules.max_steps),
            &config,
        )?;
        println!(
            "{:<17} exact mean episode length {:.6} (truncated at {} steps with probability {:.4}); ratio to optimal {:.3}; {:.2} s",
            heuristic.name(),
            value.mean_over_resets,
            rules.max_steps,
            value.unfinished,
            value.mean_over_resets / solution.mean_over_resets,
            value.seconds
        );
    }
    Ok(())
}
