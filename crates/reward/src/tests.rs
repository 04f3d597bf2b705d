use pursuit_env::{Action, Cell, Preset, Rules, Scenario, SimRng, State, StepReport, step};
use rand::SeedableRng;

use super::*;

/// A small world stepped through the real environment: the spiders' events
/// are exact, the flies' moves random but recorded in the report.
struct World {
    scenario: Scenario,
    state: State,
    report: StepReport,
    tracker: RewardTracker,
    rng: SimRng,
}

impl World {
    fn new(rules: Rules, spiders: &[(u16, u16)], flies: &[(u16, u16)]) -> World {
        let cells = |v: &[(u16, u16)]| v.iter().map(|&(x, y)| Cell::new(x, y)).collect();
        let scenario = Scenario::new(rules, spiders.len(), flies.len()).unwrap();
        let state = State::from_cells(&scenario, cells(spiders), cells(flies)).unwrap();
        let mut tracker = RewardTracker::new(&scenario);
        tracker.reset(&state);
        World {
            report: StepReport::new(&scenario),
            scenario,
            state,
            tracker,
            rng: SimRng::seed_from_u64(3),
        }
    }

    fn paper(spiders: &[(u16, u16)], flies: &[(u16, u16)]) -> World {
        World::new(Rules::default(), spiders, flies)
    }

    /// Steps with `actions` and the given allocation; returns each spider's
    /// components and advances the tracker.
    fn step(&mut self, actions: &[Action], allocation: &[Option<usize>]) -> Vec<Components> {
        step(
            &self.scenario,
            &mut self.state,
            actions,
            &mut self.rng,
            &mut self.report,
        )
        .unwrap();
        let weights = RewardWeights::default();
        let components = (0..actions.len())
            .map(|i| {
                self.tracker.components(
                    &weights,
                    &self.scenario,
                    &self.report,
                    &self.state,
                    allocation,
                    i,
                )
            })
            .collect();
        let mut out = vec![0.0; actions.len()];
        self.tracker.reward(
            &RewardConfig::default(),
            &self.scenario,
            &self.report,
            &self.state,
            allocation,
            &mut out,
        );
        components
    }
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-5
}

#[test]
fn capture_decays_with_time() {
    let check = |t: u32, expected: f32| {
        let mut world = World::paper(&[(1, 1)], &[(2, 1), (8, 8)]);
        world.state.t = t;
        let c = world.step(&[Action::Right], &[Some(0)]);
        assert!(close(c[0].capture, expected), "t = {t}: {c:?}");
    };
    check(0, 50.0 * (1.0 - 1.0 / 500.0_f32).powi(2));
    check(249, 12.5);
    check(499, 0.0);
}

#[test]
fn capture_counts_each_fly_only_when_asked() {
    let mut world = World::paper(&[(1, 1)], &[(2, 1), (2, 1), (8, 8)]);
    world.step(&[Action::Right], &[Some(0)]);
    let weights = RewardWeights {
        count_each_fly: true,
        ..RewardWeights::default()
    };
    let each = world.tracker.components(
        &weights,
        &world.scenario,
        &world.report,
        &world.state,
        &[Some(0)],
        0,
    );
    let indicator = world.tracker.components(
        &RewardWeights::default(),
        &world.scenario,
        &world.report,
        &world.state,
        &[Some(0)],
        0,
    );
    assert_eq!(world.report.spiders[0].captures, 2);
    assert!(close(each.capture, 2.0 * indicator.capture));
}

#[test]
fn proximity_measures_the_allocated_fly() {
    // Spider 0 steps towards fly 0 (distance 3 → 2), spider 1 away from it.
    let mut world = World::paper(&[(0, 0), (5, 5)], &[(3, 0), (9, 9)]);
    let c = world.step(&[Action::Right, Action::Up], &[Some(0), Some(0)]);
    assert!(close(c[0].proximity, 0.3));
    assert!(close(c[1].proximity, -0.3));
    assert_eq!(
        world.step(&[Action::Up, Action::Up], &[None, None])[0].proximity,
        0.0
    );
}

#[test]
fn proximity_when_another_spider_captured_the_target() {
    // Spider 1 moves onto fly 0 at (2, 2); spider 0, allocated the same fly,
    // closes from distance 2 to 1 measured to the capture cell.
    let mut world = World::paper(&[(0, 2), (2, 3)], &[(2, 2), (9, 9)]);
    let c = world.step(&[Action::Right, Action::Down], &[Some(0), Some(0)]);
    assert_eq!(world.report.captured_by[0], Some(1));
    assert!(close(c[0].proximity, 0.3));
    assert!(close(c[1].proximity, 0.3));
    // The capture is spider 1's alone, at t = 1: 50 · (1 − 1/500)².
    let at_t1 = 50.0 * (1.0 - 1.0 / 500.0_f32).powi(2);
    assert!(close(c[1].capture, at_t1) && c[0].capture == 0.0, "{c:?}");
}

#[test]
fn proximity_to_a_fly_captured_on_landing() {
    // Under `contact` a fly landing on a spider is captured there. On a 3 × 1
    // corridor the fly at the end has one neighbour: the spider's new cell.
    let rules = Rules {
        width: 3,
        height: 1,
        ..Preset::Contact.rules()
    };
    let mut world = World::new(rules, &[(0, 0)], &[(2, 0)]);
    let c = world.step(&[Action::Right], &[Some(0)]);
    assert_eq!(world.report.captured_by[0], Some(0));
    // Distance 2 before, 0 to the capture cell after.
    assert!(close(c[0].proximity, 0.6));
    // Credited to the spider, at t = 1 of the default 500 steps.
    assert!(
        close(c[0].capture, 50.0 * (1.0 - 1.0 / 500.0_f32).powi(2)),
        "{c:?}"
    );
}

#[test]
fn exploration_rewards_only_new_cells() {
    let mut world = World::paper(&[(4, 4)], &[(9, 9)]);
    assert!(close(
        world.step(&[Action::Up], &[None])[0].exploration,
        0.2
    ));
    assert_eq!(world.step(&[Action::Down], &[None])[0].exploration, 0.0);
    assert!(close(
        world.step(&[Action::Left], &[None])[0].exploration,
        0.2
    ));
}

#[test]
fn oscillation_is_a_to_b_to_a() {
    let mut world = World::paper(&[(4, 4)], &[(9, 9)]);
    let first = world.step(&[Action::Up], &[None]);
    let back = world.step(&[Action::Down], &[None]);
    let on = world.step(&[Action::Right], &[None]);
    assert_eq!(first[0].oscillation, 0.0);
    assert!(close(back[0].oscillation, -0.1));
    assert_eq!(on[0].oscillation, 0.0);
}

#[test]
fn a_blocked_spider_is_not_oscillating() {
    // A at (0, 1), B at (0, 0), then blocked at B: the cell two steps earlier
    // is A, not B.
    let mut world = World::paper(&[(0, 1)], &[(9, 9)]);
    world.step(&[Action::Down], &[None]);
    let blocked = world.step(&[Action::Down], &[None]);
    assert_eq!(blocked[0].oscillation, 0.0);
    assert!(close(blocked[0].boundary, -0.2));
}

#[test]
fn boundary_and_collision_blocks() {
    let mut world = World::paper(&[(0, 0), (1, 0)], &[(9, 9)]);
    let c = world.step(&[Action::Left, Action::Left], &[None, None]);
    assert!(close(c[0].boundary, -0.2) && c[0].collision == 0.0);
    assert!(close(c[1].collision, -10.0) && c[1].boundary == 0.0);
    for spider in &c {
        assert!(close(spider.step, -0.1));
    }
    // A component that did not happen is `+0.0` bit for bit, whatever the
    // sign of its weight (the three here are negative): a replay prints it
    // as `0`, not `-0`, and the total's bits do not depend on it.
    let zero = 0.0f32.to_bits();
    assert_eq!(c[0].collision.to_bits(), zero);
    assert_eq!(c[1].boundary.to_bits(), zero);
    assert!(c.iter().all(|spider| spider.oscillation.to_bits() == zero));
    assert!(c.iter().all(|spider| spider.exploration.to_bits() == zero));
}

#[test]
fn baseline_is_minus_one_per_spider() {
    let mut world = World::paper(&[(0, 0), (1, 0)], &[(2, 0)]);
    step(
        &world.scenario,
        &mut world.state,
        &[Action::Up, Action::Right],
        &mut world.rng,
        &mut world.report,
    )
    .unwrap();
    let mut out = [0.0; 2];
    world.tracker.reward(
        &RewardConfig::with_scheme(Scheme::Baseline),
        &world.scenario,
        &world.report,
        &world.state,
        &[Some(0), Some(0)],
        &mut out,
    );
    assert_eq!(out, [-1.0, -1.0]);
}

#[test]
fn weights_load_from_toml_and_reject_unknown_keys() {
    let config: RewardConfig =
        toml::from_str("scheme = \"closest\"\n[weights]\ncollision = -5.0").unwrap();
    assert_eq!(config.scheme, Scheme::Closest);
    assert_eq!(config.weights.collision, -5.0);
    assert_eq!(config.weights.capture, 50.0);
    assert!(toml::from_str::<RewardConfig>("[weights]\ncolision = -5.0").is_err());
}
