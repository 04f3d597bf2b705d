//! Solves one scenario exactly and prints the figures:
//! `cargo run --release -p pursuit-exact --example solve -- [preset] [spiders] [flies] [side] [grid|flies|none]`
//! (defaults: paper 1 1 10 all reductions).

use pursuit_env::{Preset, Rules, Scenario};
use pursuit_exact::{ExactConfig, Horizon, Symmetry, solve};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or_else(|| default.to_owned());
    let preset: Preset = arg(0, "paper").parse()?;
    let spiders: usize = arg(1, "1").parse()?;
    let flies: usize = arg(2, "1").parse()?;
    let side: u16 = arg(3, "10").parse()?;
    let symmetry = match arg(4, "all").as_str() {
        "none" => Symmetry::NONE,
        "flies" => Symmetry::FLIES,
        _ => Symmetry::ALL,
    };
    let rules = Rules {
        width: side,
        height: side,
        ..preset.rules()
    };
    let scenario = Scenario::new(rules, spiders, flies)?;
    let config = ExactConfig {
        symmetry,
        max_bytes: 16 << 30,
        ..ExactConfig::default()
    };
    let solution = solve(&scenario, &config)?;
    println!(
        "{preset} {side}x{side} {spiders}x{flies} {symmetry:?}: optimal mean {:.6} (upper bound {:.6}), \
         {} states, {} sweeps {:?}, {:.2} s, {:.1} MiB",
        solution.mean_over_resets,
        solution.mean_upper_bound,
        solution.states,
        solution.sweeps,
        solution.layer_sweeps,
        solution.seconds,
        solution.bytes as f64 / f64::from(1 << 20)
    );
    let truncated = solution.evaluate(Horizon::Steps(rules.max_steps), &config)?;
    println!(
        "  optimal policy truncated at {}: mean {:.6}, P(truncated) {:.3e}, {:.2} s",
        rules.max_steps, truncated.mean_over_resets, truncated.unfinished, truncated.seconds
    );
    Ok(())
}
