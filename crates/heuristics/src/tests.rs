use pursuit_env::Preset;
use rand::{Rng, SeedableRng};

use super::*;

fn check(rules: &Rules, from: (u16, u16), targets: &[(u16, u16)], expected: Action) {
    let targets = targets.iter().map(|&(x, y)| Cell::new(x, y));
    let from = Cell::new(from.0, from.1);
    assert_eq!(
        greedy_action(rules, from, targets),
        expected,
        "from {from:?}"
    );
}

#[test]
fn greedy_action_cases() {
    let paper = Preset::Paper.rules();
    // Straight lines.
    check(&paper, (5, 5), &[(5, 8)], Action::Up);
    check(&paper, (5, 5), &[(2, 5)], Action::Left);
    check(&paper, (5, 5), &[(5, 1)], Action::Down);
    check(&paper, (5, 5), &[(9, 5)], Action::Right);
    // Diagonal: Up and Right tie, the lower index wins.
    check(&paper, (5, 5), &[(7, 7)], Action::Up);
    check(&paper, (5, 5), &[(3, 3)], Action::Left);
    // The nearest of several targets decides.
    check(&paper, (5, 5), &[(9, 9), (5, 3)], Action::Down);
    // On top of a fly (paper, no stay): every move goes to distance 1, so Up,
    // unless it leaves the grid.
    check(&paper, (5, 5), &[(5, 5)], Action::Up);
    check(&paper, (5, 9), &[(5, 9)], Action::Left);
    // With stay, staying on the fly wins.
    let ma_gym = Preset::MaGym.rules();
    check(&ma_gym, (5, 5), &[(5, 5)], Action::Stay);
    check(&ma_gym, (5, 5), &[(5, 6)], Action::Up);
}

/// The cell one `action` from `from`, computed on signed coordinates, or
/// `None` off the grid.
fn reference_next(rules: &Rules, from: Cell, action: Action) -> Option<Cell> {
    let (dx, dy) = match action {
        Action::Up => (0, 1),
        Action::Left => (-1, 0),
        Action::Down => (0, -1),
        Action::Right => (1, 0),
        Action::Stay => (0, 0),
    };
    let (x, y) = (i32::from(from.x) + dx, i32::from(from.y) + dy);
    let on_grid =
        (0..i32::from(rules.width)).contains(&x) && (0..i32::from(rules.height)).contains(&y);
    on_grid.then(|| Cell::new(x as u16, y as u16))
}

/// The distance from `cell` to the nearest of `targets`.
fn nearest(cell: Cell, targets: &[Cell]) -> Option<u32> {
    targets.iter().map(|&t| cell.manhattan(t)).min()
}

/// The documented greedy choice, written plainly: the available on-grid
/// action whose cell is nearest to `targets`, the lowest index on ties; `Up`
/// when there is no target.
fn reference_greedy(rules: &Rules, from: Cell, targets: &[Cell]) -> Action {
    let mut best: Option<(u32, Action)> = None;
    for &action in Action::available(rules) {
        let Some(d) = reference_next(rules, from, action).and_then(|c| nearest(c, targets)) else {
            continue;
        };
        if best.is_none_or(|(b, _)| d < b) {
            best = Some((d, action));
        }
    }
    best.map_or(Action::Up, |(_, action)| action)
}

/// Random states of every preset on small grids, with random flies captured
/// (sometimes all of them).
fn random_states(mut visit: impl FnMut(&Scenario, &State)) {
    let mut rng = SimRng::seed_from_u64(17);
    for round in 0..3000 {
        let rules = Rules {
            width: rng.random_range(1..9),
            height: rng.random_range(1..9),
            reset_margin: 0,
            ..Preset::ALL[round % 3].rules()
        };
        let (n, m) = (rng.random_range(1..5), rng.random_range(1..7));
        let Ok(scenario) = Scenario::new(rules, n, m) else {
            continue;
        };
        let mut state = State::random(&scenario, &mut rng);
        let keep = if round % 10 == 0 { 0.0 } else { 0.6 };
        for active in &mut state.active {
            *active = rng.random_bool(keep);
        }
        visit(&scenario, &state);
    }
}

/// Checks spider `i`'s greedy `action` towards `targets`: available, equal to
/// the reference, and closer to the targets whenever some move is.
fn check_greedy(rules: &Rules, state: &State, i: usize, targets: &[Cell], action: Action) {
    let from = state.spiders[i];
    let context = || format!("spider {i}, targets {targets:?}, {rules:?}, {state:?}");
    assert!(
        Action::available(rules).contains(&action),
        "{action:?} unavailable: {}",
        context()
    );
    assert_eq!(
        action,
        reference_greedy(rules, from, targets),
        "{}",
        context()
    );
    let Some(before) = nearest(from, targets) else {
        return;
    };
    let closer = |a: Action| {
        reference_next(rules, from, a).is_some_and(|c| nearest(c, targets) < Some(before))
    };
    if Action::available(rules).iter().any(|&a| closer(a)) {
        assert!(
            closer(action),
            "{action:?} does not close in: {}",
            context()
        );
    }
}

#[test]
fn closest_steps_towards_the_nearest_free_fly() {
    let mut closer = 0;
    random_states(|scenario, state| {
        let rules = scenario.rules();
        let free: Vec<Cell> = (0..state.flies.len())
            .filter(|&j| state.active[j])
            .map(|j| state.flies[j])
            .collect();
        let mut actions = vec![Action::Stay; state.spiders.len()];
        ClosestPolicy.act(scenario, state, &mut SimRng::seed_from_u64(0), &mut actions);
        for (i, &action) in actions.iter().enumerate() {
            check_greedy(rules, state, i, &free, action);
            assert_eq!(action, closest_action(rules, state, i));
            closer += usize::from(action != Action::Up);
        }
    });
    // The cases are not all the trivial `Up`.
    assert!(closer > 1000, "{closer}");
}

#[test]
fn hungarian_greedy_steps_towards_the_allocated_fly() {
    let mut allocator = Allocator::new();
    random_states(|scenario, state| {
        let n = state.spiders.len();
        let mut allocation = vec![None; n];
        allocator.allocate(state, AllocationRule::Hungarian, &mut allocation);
        let mut actions = vec![Action::Stay; n];
        HungarianGreedy::default().act(
            scenario,
            state,
            &mut SimRng::seed_from_u64(0),
            &mut actions,
        );
        for (i, &action) in actions.iter().enumerate() {
            let target: Vec<Cell> = allocation[i].map(|j| state.flies[j]).into_iter().collect();
            check_greedy(scenario.rules(), state, i, &target, action);
        }
    });
}

#[test]
fn with_every_fly_captured_the_greedy_heuristics_choose_up() {
    for preset in Preset::ALL {
        let scenario = Scenario::new(preset.rules(), 3, 4).unwrap();
        let mut state = State::random(&scenario, &mut SimRng::seed_from_u64(2));
        state.active.fill(false);
        // Up even where it leaves the grid: a spider on the top row.
        state.spiders[0] = Cell::new(3, scenario.rules().height - 1);
        for heuristic in [Heuristic::Closest, Heuristic::HungarianGreedy] {
            let mut actions = [Action::Stay; 3];
            heuristic.policy().act(
                &scenario,
                &state,
                &mut SimRng::seed_from_u64(0),
                &mut actions,
            );
            assert_eq!(actions, [Action::Up; 3], "{heuristic:?} {preset}");
        }
    }
}

#[test]
fn random_draws_every_available_action_uniformly() {
    // 4000 draws: each of 4 actions is expected 1000 times (binomial standard
    // deviation 27), each of 5 actions 800 times (25); ±150 is more than five
    // standard deviations, so a fair policy fails with probability below 1e-6,
    // while one that never draws an action, or one action twice as often,
    // fails for sure.
    for preset in Preset::ALL {
        let scenario = Scenario::new(preset.rules(), 4, 2).unwrap();
        let state = State::random(&scenario, &mut SimRng::seed_from_u64(1));
        let mut rng = SimRng::seed_from_u64(6);
        let mut counts = [0u32; 5];
        let mut actions = [Action::Stay; 4];
        for _ in 0..1000 {
            RandomPolicy.act(&scenario, &state, &mut rng, &mut actions);
            for a in actions {
                counts[a.index()] += 1;
            }
        }
        let available = Action::available(scenario.rules()).len();
        let expected = 4000 / available as u32;
        for (k, &count) in counts.iter().enumerate() {
            let expected = if k < available { expected } else { 0 };
            assert!(count.abs_diff(expected) <= 150, "{preset}: {counts:?}");
        }
    }
}

#[test]
fn hungarian_greedy_splits_spiders_that_closest_sends_together() {
    // Both spiders are nearest to fly 0; the allocation sends spider 1 to fly 1.
    let scenario = Scenario::paper(2, 2).unwrap();
    let state = State::from_cells(
        &scenario,
        vec![Cell::new(4, 4), Cell::new(6, 4)],
        vec![Cell::new(5, 7), Cell::new(9, 0)],
    )
    .unwrap();
    let mut rng = SimRng::seed_from_u64(0);
    let mut closest = [Action::Stay; 2];
    ClosestPolicy.act(&scenario, &state, &mut rng, &mut closest);
    assert_eq!(closest, [Action::Up, Action::Up]);
    let mut hungarian = [Action::Stay; 2];
    HungarianGreedy::default().act(&scenario, &state, &mut rng, &mut hungarian);
    assert_eq!(hungarian, [Action::Up, Action::Down]);
}

#[test]
fn names_round_trip() {
    for heuristic in Heuristic::ALL {
        assert_eq!(Heuristic::from_name(heuristic.name()), Some(heuristic));
    }
    assert_eq!(Heuristic::from_name("greedy"), None);
}
