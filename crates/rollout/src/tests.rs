//! Unit tests of the pieces the public tests cannot reach.

use pursuit_env::{Action, Cell, Env, Policy, Preset, Rules, Scenario, SimRng, State};
use pursuit_heuristics::closest_action;
use rand::{Rng, SeedableRng};

use crate::base::{Free, closest_into};
use crate::config::{Horizon, Parity, RolloutConfig, Search, Terminal};
use crate::planner::Rollout;
use crate::terminal::Estimator;

#[test]
fn fast_closest_equals_the_heuristic() {
    let mut rng = SimRng::seed_from_u64(3);
    let mut free = Free::default();
    for round in 0..3000 {
        let preset = Preset::ALL[round % 3];
        let rules = Rules {
            width: rng.random_range(1..12),
            height: rng.random_range(1..12),
            reset_margin: 0,
            ..preset.rules()
        };
        let cells = rules.cells();
        let (n, m) = (rng.random_range(1..5), rng.random_range(1..8));
        let Ok(scenario) = Scenario::new(rules, n.min(cells), m.min(cells)) else {
            continue;
        };
        if scenario.spiders() + scenario.flies() > cells {
            continue;
        }
        let mut state = State::random(&scenario, &mut rng);
        for active in &mut state.active {
            *active = rng.random_bool(0.7);
        }
        let mut fast = vec![Action::Stay; scenario.spiders()];
        closest_into(&rules, &state, &mut free, &mut fast);
        let slow: Vec<Action> = (0..scenario.spiders())
            .map(|i| closest_action(&rules, &state, i))
            .collect();
        assert_eq!(fast, slow, "{rules:?} {state:?}");
    }
}

fn estimate(terminal: Terminal, parity: Parity, rules: Rules, state: &State) -> u32 {
    let config = RolloutConfig {
        terminal,
        parity,
        parity_penalty: 5,
        ..RolloutConfig::default()
    };
    Estimator::new(&config, &rules).estimate(state)
}

#[test]
fn terminal_estimates() {
    let paper = Preset::Paper.rules();
    // Spiders at (2, 2) (wall distance 2) and (9, 9) (a corner); flies at
    // distances (3, 15), (4, 10) and (14, 2), the last one captured.
    let state = State {
        t: 0,
        spiders: vec![Cell::new(2, 2), Cell::new(9, 9)],
        flies: vec![Cell::new(3, 4), Cell::new(5, 3), Cell::new(9, 7)],
        active: vec![true, true, false],
    };
    let check = |terminal, parity, rules, expected: u32| {
        let got = estimate(terminal, parity, rules, &state);
        assert_eq!(got, expected, "{terminal:?} {parity:?}");
    };
    check(Terminal::Zero, Parity::Wall, paper, 0);
    check(Terminal::MaxMin, Parity::Off, paper, 4);
    check(Terminal::SumMin, Parity::Off, paper, 7);
    // Fly 1 is at even distance 4 from spider 0 (wall distance 2: + 3) and
    // 10 from spider 1 (a corner: + 1); 7 wins.
    check(Terminal::SumMin, Parity::Wall, paper, 10);
    check(Terminal::MaxMin, Parity::Wall, paper, 7);
    check(Terminal::SumMin, Parity::Constant, paper, 3 + 9);
    // Parity is not invariant under the other presets: no penalty.
    for preset in [Preset::Contact, Preset::MaGym] {
        check(Terminal::SumMin, Parity::Wall, preset.rules(), 7);
    }
    let mut done = state.clone();
    done.active.fill(false);
    assert_eq!(estimate(Terminal::SumMin, Parity::Wall, paper, &done), 0);
}

#[test]
fn pruning_changes_no_decision() {
    let configs = [
        RolloutConfig {
            samples: 6,
            ..RolloutConfig::default()
        },
        RolloutConfig {
            samples: 4,
            horizon: Horizon::Episode,
            ..RolloutConfig::default()
        },
        RolloutConfig {
            samples: 3,
            depth: 5,
            search: Search::Joint,
            ..RolloutConfig::default()
        },
    ];
    for preset in Preset::ALL {
        let scenario = Scenario::new(preset.rules(), 2, 3).unwrap();
        for config in configs {
            let valid = config.validate().unwrap();
            let mut pruned = Rollout::new(valid, &scenario).unwrap();
            let mut exhaustive = Rollout::new(valid, &scenario).unwrap().without_pruning();
            let mut env = Env::new(scenario, 21);
            let mut rng = SimRng::seed_from_u64(4);
            for _ in 0..30 {
                let (mut a, mut b) = ([Action::Up; 2], [Action::Up; 2]);
                pruned.act(&scenario, env.state(), &mut rng.clone(), &mut a);
                exhaustive.act(&scenario, env.state(), &mut rng, &mut b);
                assert_eq!(a, b, "{preset} {config:?}");
                if env.step(&a).unwrap().status.is_over() {
                    break;
                }
            }
        }
    }
}

#[test]
fn configurations_past_the_limits_are_refused_naming_the_key() {
    let refused = |config: RolloutConfig, key: &str| {
        let error = config.validate().unwrap_err();
        assert!(error.to_string().starts_with(key), "{error}");
    };
    let base = RolloutConfig::default();
    refused(RolloutConfig { samples: 0, ..base }, "samples");
    refused(RolloutConfig { depth: 0, ..base }, "depth");
    refused(
        RolloutConfig {
            samples: 4_000_000_000,
            ..base
        },
        "samples",
    );
    refused(
        RolloutConfig {
            depth: crate::MAX_DEPTH + 1,
            ..base
        },
        "depth",
    );
    assert!(
        RolloutConfig {
            samples: crate::MAX_SAMPLES,
            ..base
        }
        .validate()
        .is_ok()
    );
}
