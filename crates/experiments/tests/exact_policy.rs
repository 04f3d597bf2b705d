//! `pursuit-exact`'s policy evaluation: agreement with this crate's Monte-Carlo
//! evaluator (which is why these tests live here, above both), the parity
//! trap, the checks on policies, and the optimal policy as a `Policy`.

use pursuit_env::{Policy, Preset, Rules, Scenario};
use pursuit_exact::{ExactConfig, ExactError, Horizon, Symmetry, evaluate_policy, solve};
use pursuit_experiments::{Estimate, evaluate};
use pursuit_heuristics::Heuristic;
use pursuit_reward::RewardConfig;

fn scenario(preset: Preset, side: u16, n: usize, m: usize) -> Scenario {
    let rules = Rules {
        width: side,
        height: side,
        ..preset.rules()
    };
    Scenario::new(rules, n, m).unwrap()
}

/// Mean episode length and its 95% confidence half-width over `episodes`
/// Monte-Carlo episodes of the evaluator the experiments use.
fn monte_carlo(
    scenario: &Scenario,
    make: impl Fn() -> Box<dyn Policy + Send> + Sync,
    episodes: u64,
) -> Estimate {
    let results = evaluate(
        scenario,
        make,
        &RewardConfig::default(),
        episodes,
        2024,
        &|| {},
    );
    let lengths: Vec<f64> = results.iter().map(|r| f64::from(r.length)).collect();
    Estimate::of(&lengths)
}

fn check_within_ci(exact: f64, mc: Estimate, what: &str) {
    assert!(
        (exact - mc.mean).abs() <= mc.ci95,
        "{what}: exact {exact:.4}, Monte Carlo {:.4} ± {:.4}",
        mc.mean,
        mc.ci95
    );
}

#[test]
fn closest_agrees_with_monte_carlo() {
    for (n, m) in [(1, 1), (2, 1)] {
        let s = scenario(Preset::Paper, 5, n, m);
        let mut policy = Heuristic::Closest.policy();
        let horizon = Horizon::Steps(s.rules().max_steps);
        let exact = evaluate_policy(&s, &mut policy, horizon, &ExactConfig::default()).unwrap();
        let mc = monte_carlo(&s, || Heuristic::Closest.policy(), 3000);
        check_within_ci(exact.mean_over_resets, mc, &format!("closest {n}x{m}"));
    }
}

#[test]
fn the_optimal_policy_agrees_with_monte_carlo_and_beats_the_heuristics() {
    let s = scenario(Preset::Contact, 6, 1, 2);
    let solution = solve(&s, &ExactConfig::default()).unwrap();
    let policy = solution.policy(&s).unwrap();
    let mc = monte_carlo(&s, || Box::new(policy.clone()), 3000);
    let truncated = solution
        .evaluate(Horizon::Steps(s.rules().max_steps), &ExactConfig::default())
        .unwrap();
    check_within_ci(truncated.mean_over_resets, mc, "optimal 1x2");
    assert!(truncated.mean_over_resets <= solution.mean_upper_bound + 1e-9);
    // On an infinite horizon the optimal policy's value is the optimum.
    let endless = solution
        .evaluate(Horizon::Infinite, &ExactConfig::default())
        .unwrap();
    assert!((endless.mean_over_resets - solution.mean_over_resets).abs() < 1e-6);
    for heuristic in [Heuristic::Closest, Heuristic::HungarianGreedy] {
        let mut p = heuristic.policy();
        let value =
            evaluate_policy(&s, &mut p, Horizon::Infinite, &ExactConfig::default()).unwrap();
        assert!(value.mean_over_resets >= solution.mean_over_resets - 1e-9);
    }
}

#[test]
fn the_parity_trap_is_reported_on_an_infinite_horizon() {
    // One spider that never bumps a wall cannot close an even distance.
    let s = scenario(Preset::Paper, 5, 1, 1);
    let mut closest = Heuristic::Closest.policy();
    let endless =
        evaluate_policy(&s, &mut closest, Horizon::Infinite, &ExactConfig::default()).unwrap();
    assert!(endless.mean_over_resets.is_infinite());
    assert!(
        endless.unfinished > 0.3 && endless.unfinished < 0.7,
        "{}",
        endless.unfinished
    );
    let truncated = evaluate_policy(
        &s,
        &mut closest,
        Horizon::Steps(500),
        &ExactConfig::default(),
    )
    .unwrap();
    assert!(truncated.mean_over_resets.is_finite());
    assert!((truncated.unfinished - endless.unfinished).abs() < 1e-9);
    // Under `contact` the fly walks into the spider: always finite.
    let s = scenario(Preset::Contact, 5, 1, 1);
    let endless =
        evaluate_policy(&s, &mut closest, Horizon::Infinite, &ExactConfig::default()).unwrap();
    assert!(endless.mean_over_resets.is_finite());
    assert_eq!(endless.unfinished, 0.0);
}

#[test]
fn reductions_are_used_only_where_the_policy_respects_them() {
    let s = scenario(Preset::Paper, 4, 1, 2);
    let config = ExactConfig::default();
    let horizon = Horizon::Steps(60);
    // `closest` ignores fly identities but breaks ties by action index, which
    // no reflection preserves.
    let mut closest = Heuristic::Closest.policy();
    let reduced = evaluate_policy(&s, &mut closest, horizon, &config).unwrap();
    assert_eq!(reduced.symmetry, Symmetry::FLIES);
    let none = ExactConfig {
        symmetry: Symmetry::NONE,
        ..config
    };
    let full = evaluate_policy(&s, &mut closest, horizon, &none).unwrap();
    assert!(full.states > reduced.states);
    assert!((full.mean_over_resets - reduced.mean_over_resets).abs() < 1e-9);
    // The Hungarian allocation breaks ties by fly identity.
    let mut hungarian = Heuristic::HungarianGreedy.policy();
    let value = evaluate_policy(&s, &mut hungarian, horizon, &config).unwrap();
    let full = evaluate_policy(&s, &mut hungarian, horizon, &none).unwrap();
    assert_eq!(value.symmetry, Symmetry::NONE);
    assert!((full.mean_over_resets - value.mean_over_resets).abs() < 1e-9);
}

#[test]
fn random_policies_have_no_action_table() {
    let s = scenario(Preset::Paper, 4, 1, 1);
    let mut random = Heuristic::Random.policy();
    let err =
        evaluate_policy(&s, &mut random, Horizon::Infinite, &ExactConfig::default()).unwrap_err();
    assert!(matches!(err, ExactError::NotDeterministic { .. }), "{err}");
}

#[test]
fn the_optimal_policy_belongs_to_its_scenario() {
    let s = scenario(Preset::Paper, 4, 1, 1);
    let solution = solve(&s, &ExactConfig::default()).unwrap();
    let other = scenario(Preset::Contact, 4, 1, 1);
    let err = solution.policy(&other).unwrap_err();
    assert!(matches!(err, ExactError::ScenarioMismatch { .. }), "{err}");
    assert!(solution.policy(&s).is_ok());
}
