//! Properties on random rule sets: any `Rules` value is solved, every
//! reduction agrees with none, and no heuristic beats the optimum.

use proptest::prelude::*;
use pursuit_env::{FlyMoves, Rules, Scenario};
use pursuit_exact::{ExactConfig, Horizon, Symmetry, evaluate_policy, solve};
use pursuit_heuristics::Heuristic;

fn scenario() -> impl Strategy<Value = Scenario> {
    (
        (2..5u16, 2..5u16, 0..2u16),
        (any::<bool>(), any::<bool>(), any::<bool>(), any::<bool>()),
        (1..3usize, 1..3usize),
    )
        .prop_filter_map(
            "valid rules whose pieces fit",
            |((width, height, margin), (stay, collisions, on_move, five), (n, m))| {
                let rules = Rules {
                    width,
                    height,
                    max_steps: 50,
                    stay,
                    spider_collisions: collisions,
                    capture_on_spider_move: on_move,
                    capture_on_fly_landing: !on_move || five,
                    fly_moves: if five {
                        FlyMoves::UniformFive
                    } else {
                        FlyMoves::Neighbours
                    },
                    reset_margin: margin,
                };
                (n + m <= 3)
                    .then(|| Scenario::new(rules, n, m).ok())
                    .flatten()
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn reductions_agree_and_the_optimum_is_optimal(scenario in scenario()) {
        let config = ExactConfig::default();
        let all = solve(&scenario, &config).unwrap();
        let none = solve(&scenario, &ExactConfig { symmetry: Symmetry::NONE, ..config }).unwrap();
        prop_assert!((all.mean_over_resets - none.mean_over_resets).abs() < 1e-7);
        prop_assert!(all.states <= none.states);
        let optimal = all.evaluate(Horizon::Infinite, &config).unwrap();
        prop_assert!((optimal.mean_over_resets - all.mean_over_resets).abs() < 1e-6);
        let truncated = all.evaluate(Horizon::Steps(scenario.rules().max_steps), &config).unwrap();
        prop_assert!(truncated.mean_over_resets <= all.mean_upper_bound + 1e-9);
        for heuristic in [Heuristic::Closest, Heuristic::HungarianGreedy] {
            let mut policy = heuristic.policy();
            let value = evaluate_policy(&scenario, &mut policy, Horizon::Infinite, &config).unwrap();
            prop_assert!(value.mean_over_resets >= all.mean_over_resets - 1e-9);
        }
    }
}
