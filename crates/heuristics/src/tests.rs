use pursuit_env::{Env, Preset, Scenario};
use rand::SeedableRng;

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

#[test]
fn heuristics_only_choose_available_actions() {
    for preset in Preset::ALL {
        let scenario = Scenario::new(preset.rules(), 3, 4).unwrap();
        for heuristic in Heuristic::ALL {
            let mut policy = heuristic.policy();
            let mut env = Env::new(scenario, 11);
            let mut rng = SimRng::seed_from_u64(5);
            let mut actions = vec![Action::Up; 3];
            for _ in 0..50 {
                if env.state().is_over(scenario.rules()) {
                    break;
                }
                policy.act(&scenario, env.state(), &mut rng, &mut actions);
                env.step(&actions).unwrap();
            }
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
