//! Invariants of the rules, checked on random episodes of every preset.

use proptest::prelude::*;
use pursuit_env::{
    Action, Env, MoveOutcome, ObsConfig, Observer, Preset, Rules, Scenario, SimRng, State,
    StepReport, step,
};
use rand::{Rng, SeedableRng};

/// A random scenario: preset, grid, piece counts, seed.
fn scenario() -> impl Strategy<Value = (Scenario, u64)> {
    (
        0..3usize,
        2..8u16,
        2..8u16,
        1..5usize,
        1..6usize,
        any::<u64>(),
    )
        .prop_filter_map("pieces fit", |(p, w, h, n, m, seed)| {
            let rules = Rules {
                width: w,
                height: h,
                max_steps: 60,
                ..Preset::ALL[p].rules()
            };
            Scenario::new(rules, n, m).ok().map(|s| (s, seed))
        })
}

/// Runs a random-action episode and calls `check` after every step with the
/// state before, the report and the state after.
fn episode(scenario: &Scenario, seed: u64, mut check: impl FnMut(&State, &StepReport, &State)) {
    let mut rng = SimRng::seed_from_u64(seed);
    let mut state = State::random(scenario, &mut rng);
    let mut report = StepReport::new(scenario);
    let available = Action::available(scenario.rules());
    let mut actions = vec![Action::Up; scenario.spiders()];
    while !state.is_over(scenario.rules()) {
        for a in &mut actions {
            *a = available[rng.random_range(0..available.len())];
        }
        let before = state.clone();
        step(scenario, &mut state, &actions, &mut rng, &mut report).unwrap();
        check(&before, &report, &state);
    }
}

proptest! {
    #[test]
    fn resets_place_pieces_on_distinct_start_cells((scenario, seed) in scenario()) {
        let state = State::random(&scenario, &mut SimRng::seed_from_u64(seed));
        let rules = scenario.rules();
        let all: Vec<_> = state.spiders.iter().chain(&state.flies).collect();
        for (i, a) in all.iter().enumerate() {
            prop_assert!(a.x < rules.width - rules.reset_margin);
            prop_assert!(a.y < rules.height - rules.reset_margin);
            prop_assert!(!all[..i].contains(a));
        }
    }

    #[test]
    fn pieces_stay_in_bounds((scenario, seed) in scenario()) {
        let rules = *scenario.rules();
        episode(&scenario, seed, |_, _, after| {
            assert!(after.spiders.iter().chain(&after.flies).all(|c| c.in_bounds(&rules)));
        });
    }

    #[test]
    fn spiders_never_share_a_cell_under_collision_rules((scenario, seed) in scenario()) {
        prop_assume!(scenario.rules().spider_collisions);
        episode(&scenario, seed, |_, _, after| {
            for (i, a) in after.spiders.iter().enumerate() {
                assert!(!after.spiders[..i].contains(a), "{after:?}");
            }
        });
    }

    #[test]
    fn captured_flies_stay_captured_and_still((scenario, seed) in scenario()) {
        episode(&scenario, seed, |before, report, after| {
            for j in 0..before.flies.len() {
                if !before.active[j] {
                    assert!(!after.active[j]);
                    assert_eq!(before.flies[j], after.flies[j]);
                }
                assert_eq!(report.captured_by[j].is_some(), before.active[j] && !after.active[j]);
            }
            let credited: usize = report.spiders.iter().map(|e| usize::from(e.captures)).sum();
            assert_eq!(credited, report.captures);
            assert_eq!(report.captures, before.active_flies() - after.active_flies());
        });
    }

    #[test]
    fn under_paper_only_a_spiders_move_captures((scenario, seed) in scenario()) {
        prop_assume!(!scenario.rules().capture_on_fly_landing);
        episode(&scenario, seed, |_, report, after| {
            for (j, by) in report.captured_by.iter().enumerate() {
                if let Some(i) = *by {
                    let event = report.spiders[usize::from(i)];
                    assert_eq!(event.outcome, MoveOutcome::Moved);
                    assert_eq!(event.to, report.flies_before[j]);
                    assert_eq!(after.flies[j], report.flies_before[j]);
                }
            }
        });
    }

    #[test]
    fn distance_parity_is_kept_by_unblocked_moves((scenario, seed) in scenario()) {
        prop_assume!(scenario.rules().fly_moves == pursuit_env::FlyMoves::Neighbours);
        episode(&scenario, seed, |_, report, after| {
            for (i, event) in report.spiders.iter().enumerate() {
                for j in (0..after.flies.len()).filter(|&j| after.active[j]) {
                    let before = event.from.manhattan(report.flies_before[j]) % 2;
                    let now = after.spiders[i].manhattan(after.flies[j]) % 2;
                    match event.outcome {
                        MoveOutcome::Moved => assert_eq!(before, now),
                        _ => assert_ne!(before, now),
                    }
                }
            }
        });
    }

    /// The actor view's blocked flags and fly parities, which the observer
    /// computes without searching or branching, are what SPEC section 5
    /// defines: a move is blocked when it leaves the grid or, under
    /// collision rules, lands on a spider (`Stay` never is); a fly's parity
    /// is that of its Manhattan distance, zero once it is captured.
    #[test]
    fn the_actor_view_flags_blocked_moves_and_parities_as_defined((scenario, seed) in scenario()) {
        let config = ObsConfig { max_flies: None, parity: true, blocked: true };
        let observer = Observer::new(scenario, config).unwrap();
        let rules = scenario.rules();
        let n = scenario.spiders();
        let allocation = vec![None; n];
        let mut out = vec![f32::NAN; observer.agent_len()];
        let (flies_at, slot) = (2 + n + 2 * (n - 1), 5);
        let blocked_at = flies_at + slot * scenario.flies();
        episode(&scenario, seed, |_, _, state| {
            for (agent, &own) in state.spiders.iter().enumerate() {
                observer.write_agent(state, &allocation, agent, &mut out);
                for (j, (&fly, &active)) in state.flies.iter().zip(&state.active).enumerate() {
                    let parity = if active { (own.manhattan(fly) % 2) as f32 } else { 0.0 };
                    assert_eq!(out[flies_at + j * slot + slot - 1], parity, "fly {j}");
                }
                for (a, &action) in Action::available(rules).iter().enumerate() {
                    let blocked = match own.step(action, rules) {
                        None => true,
                        Some(_) if action == Action::Stay => false,
                        Some(to) => rules.spider_collisions && state.spiders.contains(&to),
                    };
                    assert_eq!(out[blocked_at + a], f32::from(u8::from(blocked)), "{action:?}");
                }
            }
        });
    }

    #[test]
    fn the_same_seed_gives_the_same_trajectory((scenario, seed) in scenario()) {
        let trajectory = || {
            let mut states = Vec::new();
            episode(&scenario, seed, |_, _, after| states.push(after.clone()));
            states
        };
        prop_assert_eq!(trajectory(), trajectory());
    }
}

#[test]
fn env_reset_is_reproducible() {
    let scenario = Scenario::paper(4, 10).unwrap();
    let mut a = Env::new(scenario, 3);
    let mut b = Env::new(scenario, 99);
    b.reset(3);
    assert_eq!(a.state(), b.state());
    let actions = [Action::Up, Action::Left, Action::Down, Action::Right];
    for _ in 0..20 {
        assert_eq!(a.step(&actions).unwrap(), b.step(&actions).unwrap());
    }
}
