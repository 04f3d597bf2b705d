//! The exact figures on 10 × 10: the optimal mean episode length for 1 × 1,
//! 1 × 2 and 2 × 1 under every preset, the optimal policy's length truncated
//! at `max_steps`, the heuristics' exact lengths, a Monte-Carlo check, and
//! what each reduction saves.
//! `cargo run --release -p pursuit-experiments --example exact_figures` (it sits
//! here, not in `pursuit-exact`, because its Monte-Carlo check is this crate's).

use pursuit_env::{Policy, Preset, Scenario};
use pursuit_exact::{ExactConfig, Horizon, Symmetry, evaluate_policy, size, solve};
use pursuit_experiments::{Estimate, evaluate};
use pursuit_heuristics::Heuristic;
use pursuit_reward::RewardConfig;

fn monte_carlo(scenario: &Scenario, make: impl Fn() -> Box<dyn Policy + Send> + Sync) -> Estimate {
    let results = evaluate(scenario, make, &RewardConfig::default(), 2000, 7, &|| {});
    Estimate::of(
        &results
            .iter()
            .map(|r| f64::from(r.length))
            .collect::<Vec<_>>(),
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = ExactConfig::default();
    println!(
        "| rules | N × M | optimal E[T] | upper bound | sweeps | seconds | states | optimal, truncated | P(truncated) ≤ | closest | hungarian-greedy | closest: resets never finishing |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut checks = Vec::new();
    for preset in Preset::ALL {
        for (n, m) in [(1, 1), (1, 2), (2, 1)] {
            let scenario = Scenario::new(preset.rules(), n, m)?;
            let horizon = Horizon::Steps(scenario.rules().max_steps);
            let solution = solve(&scenario, &config)?;
            let truncated = solution.evaluate(horizon, &config)?;
            let heuristic = |h: Heuristic, horizon| {
                evaluate_policy(&scenario, &mut h.policy(), horizon, &config)
            };
            let closest = heuristic(Heuristic::Closest, horizon)?;
            let hungarian = heuristic(Heuristic::HungarianGreedy, horizon)?;
            let endless = heuristic(Heuristic::Closest, Horizon::Infinite)?;
            println!(
                "| {preset} | {n} × {m} | {:.6} | {:.6} | {} | {:.2} | {} | {:.6} | {:.1e} | {:.4} | {:.4} | {:.4} |",
                solution.mean_over_resets,
                solution.mean_upper_bound,
                solution.sweeps,
                solution.seconds,
                solution.states,
                truncated.mean_over_resets,
                truncated.unfinished,
                closest.mean_over_resets,
                hungarian.mean_over_resets,
                endless.unfinished,
            );
            if preset != Preset::MaGym && n + m == 3 {
                let policy = solution.policy(&scenario)?;
                let optimal_mc = monte_carlo(&scenario, || Box::new(policy.clone()));
                let closest_mc = monte_carlo(&scenario, || Heuristic::Closest.policy());
                checks.push((
                    preset,
                    n,
                    m,
                    truncated.mean_over_resets,
                    optimal_mc,
                    closest.mean_over_resets,
                    closest_mc,
                ));
            }
        }
    }
    println!("\nMonte Carlo (2000 episodes, 95% CI) against the exact truncated lengths:");
    println!("| rules | N × M | optimal exact | optimal MC | closest exact | closest MC |");
    println!("|---|---|---|---|---|---|");
    for (preset, n, m, opt, opt_mc, cl, cl_mc) in checks {
        println!(
            "| {preset} | {n} × {m} | {opt:.3} | {:.3} ± {:.3} | {cl:.3} | {:.3} ± {:.3} |",
            opt_mc.mean, opt_mc.ci95, cl_mc.mean, cl_mc.ci95
        );
    }
    println!("\nStates stored by reduction (10 × 10, paper):");
    println!("| N × M | none | flies | flies + grid |");
    println!("|---|---|---|---|");
    for (n, m) in [(1, 1), (1, 2), (2, 1), (2, 2), (1, 3), (3, 1)] {
        let scenario = Scenario::paper(n, m)?;
        let count = |symmetry| {
            size(
                &scenario,
                &ExactConfig {
                    symmetry,
                    max_states: u64::MAX,
                    ..config
                },
            )
            .map(|s| s.states)
        };
        let none = if n + m < 4 {
            count(Symmetry::NONE)?.to_string()
        } else {
            "-".into()
        };
        println!(
            "| {n} × {m} | {none} | {} | {} |",
            count(Symmetry::FLIES)?,
            count(Symmetry::ALL)?
        );
    }
    Ok(())
}
