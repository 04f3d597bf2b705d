//! `cargo xtask exact`: the optimal expected episode length of a small
//! scenario by value iteration, and the exact value of heuristic policies.

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pursuit_env::{Rules, Scenario};
use pursuit_exact::{ExactConfig, Horizon, evaluate_policy, solve_with_progress};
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

/// The most memory `--max-gib` may allow the solver.
const MAX_GIB: f64 = 1024.0;

/// The ratio of a policy's mean length to the optimum, where the two
/// measure the same thing. The optimum is computed without a step limit;
/// a policy truncated at `max_steps` with positive probability has a mean
/// capped by the limit, and its ratio to an unlimited optimum would
/// understate it (with `max_steps = 1` it is below 1), so none is given.
fn ratio(mean: f64, unfinished: f64, optimum: f64) -> String {
    // The value iteration's own tolerance: below it, nothing was truncated.
    if unfinished > 1e-9 {
        "no ratio to optimal: the optimum has no step limit, this policy's mean is truncated"
            .to_owned()
    } else {
        format!("ratio to optimal {:.3}", mean / optimum)
    }
}

/// What `exact` checks before solving.
pub struct Prepared {
    rules: Rules,
    scenario: Scenario,
    config: ExactConfig,
    policies: Vec<Heuristic>,
}

/// Checks every flag; solves nothing.
pub fn prepare(args: &ExactArgs) -> Result<Prepared> {
    let mut rules = cli::rules(&args.rules).context("--rules")?;
    if let Some(spec) = &args.grid {
        rules = grid(spec, rules)?;
    }
    let scenario = Scenario::new(rules, args.spiders, args.flies).with_context(|| {
        format!(
            "--spiders {} --flies {} --grid {}×{}",
            args.spiders, args.flies, rules.width, rules.height
        )
    })?;
    if !(args.max_gib.is_finite() && args.max_gib > 0.0 && args.max_gib <= MAX_GIB) {
        bail!(
            "--max-gib {}: must be a number above 0 and at most {MAX_GIB}",
            args.max_gib
        );
    }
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
    Ok(Prepared {
        rules,
        scenario,
        config,
        policies,
    })
}

/// Runs the command.
pub fn run(args: &ExactArgs) -> Result<()> {
    let Prepared {
        rules,
        scenario,
        config,
        policies,
    } = prepare(args)?;
    println!(
        "rules {}, {}×{} grid, {} spiders × {} flies, tolerance {:e}",
        args.rules, rules.width, rules.height, args.spiders, args.flies, config.tolerance
    );
    // Value iteration can run for minutes on a large cell: a spinner with
    // the layer, the sweep and the residual (hidden when not on a terminal).
    let bar = ProgressBar::new_spinner().with_style(
        ProgressStyle::with_template("{spinner} {elapsed} · {msg}").expect("static template"),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let tolerance = config.tolerance;
    let solution = solve_with_progress(&scenario, &config, &mut |p| {
        bar.set_message(format!(
            "value iteration: layer {}/{}, sweep {}, residual {:.1e} (done below {tolerance:e})",
            p.layer + 1,
            p.layers,
            p.sweep,
            p.residual
        ));
    });
    bar.finish_and_clear();
    let solution = solution?;
    println!(
        "optimal mean episode length without a step limit {:.6} (upper bound {:.6}); {} states, {} sweeps, {:.2} s, {:.1} MiB",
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
            "{:<17} exact mean episode length {:.6} (truncated at {} steps with probability {:.4}); {}; {:.2} s",
            heuristic.name(),
            value.mean_over_resets,
            rules.max_steps,
            value.unfinished,
            ratio(
                value.mean_over_resets,
                value.unfinished,
                solution.mean_over_resets
            ),
            value.seconds
        );
    }
    Ok(())
}
