//! The optimal values: hand-checked cases, agreement across reductions and
//! with a naive solver, limits, and determinism.

use std::collections::HashMap;

use pursuit_env::{
    Action, Cell, FlyOutcomes, Preset, Rules, Scenario, State, StepReport, landing_capture,
    spider_phase,
};
use pursuit_exact::{ExactConfig, ExactError, SolveProgress, Symmetry, solve, solve_with_progress};

fn scenario(preset: Preset, width: u16, height: u16, n: usize, m: usize) -> Scenario {
    let rules = Rules {
        width,
        height,
        ..preset.rules()
    };
    Scenario::new(rules, n, m).unwrap()
}

fn config(symmetry: Symmetry) -> ExactConfig {
    ExactConfig {
        symmetry,
        ..ExactConfig::default()
    }
}

fn check_mean(scenario: Scenario, expected: f64) {
    let solution = solve(&scenario, &ExactConfig::default()).unwrap();
    assert!(
        (solution.mean_over_resets - expected).abs() < 1e-9,
        "{scenario:?}: {} instead of {expected}",
        solution.mean_over_resets
    );
}

#[test]
fn corridors_have_the_hand_computed_values() {
    // Two cells: the spider steps onto the fly.
    check_mean(scenario(Preset::Paper, 2, 1, 1, 1), 1.0);
    // Three cells, `paper`: from the ends at distance 2 the spider must bump
    // the wall first (2 steps); the other four placements take 1.
    check_mean(scenario(Preset::Paper, 3, 1, 1, 1), 8.0 / 6.0);
    // Under `contact` the fly at the far end can only land on the spider.
    check_mean(scenario(Preset::Contact, 3, 1, 1, 1), 1.0);
}

#[test]
fn every_reduction_gives_the_same_values() {
    let cases = [(4, 4, 1, 2), (4, 4, 2, 1), (3, 4, 2, 2), (5, 5, 1, 2)];
    for preset in Preset::ALL {
        for (w, h, n, m) in cases {
            let rules = Rules {
                width: w,
                height: h,
                reset_margin: preset.rules().reset_margin.min(1),
                ..preset.rules()
            };
            let scenario = Scenario::new(rules, n, m).unwrap();
            let solutions: Vec<_> = [Symmetry::ALL, Symmetry::FLIES, Symmetry::NONE]
                .map(|s| solve(&scenario, &config(s)).unwrap())
                .into();
            let states = solutions.iter().map(|s| s.states).collect::<Vec<_>>();
            assert!(
                states[0] < states[1] && states[1] <= states[2],
                "{states:?}"
            );
            for s in &solutions[1..] {
                assert!(
                    (s.mean_over_resets - solutions[0].mean_over_resets).abs() < 1e-7,
                    "{preset} {w}x{h} {n}x{m}: {} vs {}",
                    s.mean_over_resets,
                    solutions[0].mean_over_resets
                );
            }
            for (spiders, flies) in [
                (vec![(0, 0), (1, 2)], vec![(2, 1), (0, 3)]),
                (vec![(2, 3), (2, 0)], vec![(2, 2), (2, 2)]),
            ] {
                let cells = |v: &[(u16, u16)], k: usize| {
                    v[..k].iter().map(|&(x, y)| Cell::new(x, y)).collect()
                };
                let state =
                    State::from_cells(&scenario, cells(&spiders, n), cells(&flies, m)).unwrap();
                let values: Vec<f64> = solutions.iter().map(|s| s.value(&state).unwrap()).collect();
                assert!(
                    values.iter().all(|v| (v - values[0]).abs() < 1e-7),
                    "{values:?}"
                );
            }
        }
    }
}

/// Value iteration over `State`s in a hash map, with no numbering and no
/// reductions, built on the same rule functions.
fn naive_values(scenario: &Scenario) -> HashMap<(Vec<Cell>, Vec<Cell>), f64> {
    let rules = scenario.rules();
    let cells: Vec<Cell> = (0..rules.height)
        .flat_map(|y| (0..rules.width).map(move |x| Cell::new(x, y)))
        .collect();
    // Spider tuples on distinct cells, then sorted fly multisets of every size.
    let mut spider_tuples: Vec<Vec<Cell>> = vec![Vec::new()];
    for _ in 0..scenario.spiders() {
        let mut next = Vec::new();
        for s in &spider_tuples {
            for &c in cells
                .iter()
                .filter(|c| !rules.spider_collisions || !s.contains(c))
            {
                next.push([s.clone(), vec![c]].concat());
            }
        }
        spider_tuples = next;
    }
    let mut fly_sets: Vec<Vec<Cell>> = Vec::new();
    let mut layer: Vec<Vec<Cell>> = vec![Vec::new()];
    for _ in 0..scenario.flies() {
        let mut next = Vec::new();
        for f in &layer {
            for &c in cells.iter().filter(|&&c| f.last().is_none_or(|&l| c >= l)) {
                next.push([f.clone(), vec![c]].concat());
            }
        }
        fly_sets.extend(next.iter().cloned());
        layer = next;
    }
    let mut all = Vec::new();
    for s in &spider_tuples {
        for f in &fly_sets {
            all.push((s.clone(), f.clone()));
        }
    }
    let mut v: HashMap<(Vec<Cell>, Vec<Cell>), f64> =
        all.iter().map(|k| (k.clone(), 0.0)).collect();
    let actions = Action::available(rules);
    let mut report = StepReport::new(scenario);
    for _ in 0..2000 {
        let mut delta = 0.0f64;
        for key in &all {
            let mut best = f64::INFINITY;
            for joint in 0..actions.len().pow(key.0.len() as u32) {
                let chosen: Vec<Action> = (0..key.0.len())
                    .map(|i| actions[joint / actions.len().pow(i as u32) % actions.len()])
                    .collect();
                let mut state = State {
                    t: 0,
                    spiders: key.0.clone(),
                    flies: key.1.clone(),
                    active: vec![true; key.1.len()],
                };
                state.flies.resize(scenario.flies(), Cell::new(0, 0));
                state.active.resize(scenario.flies(), false);
                spider_phase(scenario, &mut state, &chosen, &mut report).unwrap();
                let free: Vec<Cell> = (0..state.flies.len())
                    .filter(|&j| state.active[j])
                    .map(|j| state.flies[j])
                    .collect();
                // Enumerate the flies' joint outcomes.
                let mut outcomes: Vec<(Vec<Cell>, f64)> = vec![(Vec::new(), 1.0)];
                for &fly in &free {
                    let mut next = Vec::new();
                    for (f, p) in &outcomes {
                        for (to, q) in FlyOutcomes::new(rules, fly).distribution() {
                            let mut f = f.clone();
                            if landing_capture(rules, &state.spiders, to).is_none() {
                                f.push(to);
                            }
                            next.push((f, p * q));
                        }
                    }
                    outcomes = next;
                }
                let value: f64 = outcomes
                    .into_iter()
                    .map(|(mut f, p)| {
                        f.sort();
                        if f.is_empty() {
                            0.0
                        } else {
                            p * v[&(state.spiders.clone(), f)]
                        }
                    })
                    .sum();
                best = best.min(value);
            }
            let new = 1.0 + best;
            delta = delta.max((new - v[key]).abs());
            v.insert(key.clone(), new);
        }
        if delta < 1e-11 {
            break;
        }
    }
    v
}

#[test]
fn values_match_a_naive_solver_in_every_state() {
    for preset in Preset::ALL {
        for (n, m) in [(1, 2), (2, 1)] {
            let mut s = scenario(preset, 3, 3, n, m);
            if preset == Preset::MaGym {
                s = Scenario::new(
                    Rules {
                        reset_margin: 0,
                        ..*s.rules()
                    },
                    n,
                    m,
                )
                .unwrap();
            }
            let solution = solve(&s, &ExactConfig::default()).unwrap();
            for ((spiders, flies), expected) in naive_values(&s) {
                let k = flies.len();
                let mut state = State {
                    t: 0,
                    spiders,
                    flies,
                    active: vec![true; k],
                };
                state.flies.resize(m, Cell::new(0, 0));
                state.active.resize(m, false);
                let got = solution.value(&state).unwrap();
                assert!(
                    (got - expected).abs() < 1e-8,
                    "{preset} {state:?}: {got} vs {expected}"
                );
            }
        }
    }
}

#[test]
fn ma_gym_resets_respect_the_margin() {
    // With the margin the pieces start in the lower-left 3 × 3 of a 4 × 4
    // grid, so the mean differs from the one without it.
    let with = scenario(Preset::MaGym, 4, 4, 1, 1);
    let without = Scenario::new(
        Rules {
            reset_margin: 0,
            ..*with.rules()
        },
        1,
        1,
    )
    .unwrap();
    let a = solve(&with, &ExactConfig::default()).unwrap();
    let b = solve(&without, &ExactConfig::default()).unwrap();
    assert_eq!((a.resets, b.resets), (9 * 8, 16 * 15));
    assert!((a.mean_over_resets - b.mean_over_resets).abs() > 1e-3);
}

#[test]
fn limits_are_clear_errors() {
    let big = Scenario::paper(3, 3).unwrap();
    let err = solve(&big, &ExactConfig::default()).unwrap_err();
    assert!(matches!(err, ExactError::TooManyStates { .. }), "{err}");
    assert!(err.to_string().contains("max_states"));
    let small = scenario(Preset::Paper, 5, 5, 1, 2);
    let tight = ExactConfig {
        max_bytes: 1000,
        ..ExactConfig::default()
    };
    let err = solve(&small, &tight).unwrap_err();
    assert!(matches!(err, ExactError::TooMuchMemory { .. }), "{err}");
    let err = solve(
        &small,
        &ExactConfig {
            max_sweeps: 2,
            ..ExactConfig::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(err, ExactError::NotConverged { sweeps: 2, .. }),
        "{err}"
    );
    let err = solve(
        &small,
        &ExactConfig {
            tolerance: 0.0,
            ..ExactConfig::default()
        },
    )
    .unwrap_err();
    assert!(matches!(err, ExactError::Config(_)), "{err}");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let s = scenario(Preset::Contact, 5, 5, 2, 2);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| solve(&s, &ExactConfig::default()).unwrap())
    };
    let (one, three) = (run(1), run(3));
    assert_eq!(
        one.mean_over_resets.to_bits(),
        three.mean_over_resets.to_bits()
    );
    assert_eq!(one.sweeps, three.sweeps);
}

#[test]
fn progress_reports_every_sweep_of_every_layer() {
    let scenario = scenario(Preset::Paper, 5, 5, 1, 2);
    let config = ExactConfig::default();
    let mut seen: Vec<SolveProgress> = Vec::new();
    let solution = solve_with_progress(&scenario, &config, &mut |p| seen.push(p)).unwrap();
    assert_eq!(seen.len() as u32, solution.sweeps);
    let layers = seen[0].layers;
    assert_eq!(layers, solution.layer_sweeps.len());
    for (layer, &sweeps) in solution.layer_sweeps.iter().enumerate() {
        let of_layer: Vec<_> = seen.iter().filter(|p| p.layer == layer).collect();
        assert_eq!(of_layer.len() as u32, sweeps);
        assert!(
            of_layer
                .iter()
                .enumerate()
                .all(|(k, p)| p.sweep == k as u32 + 1)
        );
        assert!(of_layer.last().unwrap().residual < config.tolerance);
    }
    // The progress changes nothing.
    assert_eq!(
        solution.mean_over_resets,
        solve(&scenario, &config).unwrap().mean_over_resets
    );
}
