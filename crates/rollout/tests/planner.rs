//! The planner's contract: legal, deterministic, reset-clean, as good as its
//! base policy where it must be, and configuration errors that name the key.

use pursuit_env::{Action, Cell, Policy, Preset, Rules, Scenario, SimRng, State, StepReport, step};
use pursuit_heuristics::ClosestPolicy;
use pursuit_rollout::{
    BasePolicy, Horizon, Rollout, RolloutConfig, RolloutError, Search, ValidRolloutConfig,
};
use rand::{RngCore, SeedableRng};

fn planner(config: RolloutConfig, scenario: &Scenario) -> Rollout {
    Rollout::new(config.validate().unwrap(), scenario).unwrap()
}

fn small() -> RolloutConfig {
    RolloutConfig {
        samples: 3,
        depth: 6,
        ..RolloutConfig::default()
    }
}

/// Plays one episode from the reset drawn from `seed` (at most `limit`
/// steps); returns the length and every joint action taken.
fn episode(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    seed: u64,
    limit: u32,
) -> (u32, Vec<Action>) {
    let mut world = SimRng::seed_from_u64(seed);
    let mut rng = SimRng::seed_from_u64(seed ^ 0x5eed);
    let mut state = State::random(scenario, &mut world);
    let mut actions = vec![Action::Up; scenario.spiders()];
    let mut report = StepReport::new(scenario);
    let mut taken = Vec::new();
    policy.reset(scenario);
    while state.t < limit {
        policy.act(scenario, &state, &mut rng, &mut actions);
        let available = Action::available(scenario.rules());
        assert!(actions.iter().all(|a| available.contains(a)), "{actions:?}");
        taken.extend_from_slice(&actions);
        if step(scenario, &mut state, &actions, &mut world, &mut report)
            .expect("the planner chose available actions")
            .is_over()
        {
            break;
        }
    }
    (state.t, taken)
}

#[test]
fn only_available_actions_under_every_preset_and_option() {
    let options = [
        small(),
        RolloutConfig {
            base: BasePolicy::HungarianGreedy,
            ..small()
        },
        RolloutConfig {
            search: Search::Joint,
            ..small()
        },
        RolloutConfig {
            horizon: Horizon::Episode,
            samples: 1,
            ..small()
        },
    ];
    for preset in Preset::ALL {
        let rules = Rules {
            max_steps: 40,
            ..preset.rules()
        };
        let scenario = Scenario::new(rules, 2, 3).unwrap();
        for config in options {
            episode(&scenario, &mut planner(config, &scenario), 3, 25);
        }
    }
}

#[test]
fn decisions_are_deterministic_and_reset_clean() {
    let scenario = Scenario::paper(3, 4).unwrap();
    let fresh = |seed| episode(&scenario, &mut planner(small(), &scenario), seed, 60);
    assert_eq!(fresh(5), fresh(5));
    // One planner reused across episodes decides as fresh ones do.
    let mut reused = planner(small(), &scenario);
    let other = Scenario::new(Preset::MaGym.rules(), 2, 2).unwrap();
    episode(&other, &mut reused, 1, 30);
    for seed in [5, 6] {
        assert_eq!(episode(&scenario, &mut reused, seed, 60), fresh(seed));
    }
}

#[test]
fn a_decision_draws_exactly_k_seeds_from_the_policy_generator() {
    let scenario = Scenario::paper(2, 2).unwrap();
    let mut rng = SimRng::seed_from_u64(9);
    let state = State::random(&scenario, &mut rng);
    let mut expected = rng.clone();
    for _ in 0..small().samples {
        expected.next_u64();
    }
    planner(small(), &scenario).act(&scenario, &state, &mut rng, &mut [Action::Up; 2]);
    assert_eq!(rng, expected);
}

#[test]
fn agent_by_agent_equals_joint_with_one_spider() {
    for preset in Preset::ALL {
        let scenario = Scenario::new(preset.rules(), 1, 3).unwrap();
        let mut by_agent = planner(small(), &scenario);
        let joint = RolloutConfig {
            search: Search::Joint,
            ..small()
        };
        let mut joint = planner(joint, &scenario);
        for seed in 0..40 {
            let mut world = SimRng::seed_from_u64(seed);
            let state = State::random(&scenario, &mut world);
            let (mut a, mut b) = ([Action::Up], [Action::Up]);
            by_agent.act(&scenario, &state, &mut world.clone(), &mut a);
            joint.act(&scenario, &state, &mut world, &mut b);
            assert_eq!(a, b, "{preset}, seed {seed}");
        }
    }
}

#[test]
fn a_spider_next_to_a_fly_moves_onto_it() {
    let scenario = Scenario::paper(1, 1).unwrap();
    let check = |spider: (u16, u16), fly: (u16, u16), expected: Action| {
        let state = State::from_cells(
            &scenario,
            vec![Cell::new(spider.0, spider.1)],
            vec![Cell::new(fly.0, fly.1)],
        )
        .unwrap();
        let mut actions = [Action::Stay];
        let mut rng = SimRng::seed_from_u64(0);
        planner(RolloutConfig::default(), &scenario).act(&scenario, &state, &mut rng, &mut actions);
        assert_eq!(actions, [expected], "spider {spider:?}, fly {fly:?}");
    };
    check((5, 5), (5, 6), Action::Up);
    check((5, 5), (4, 5), Action::Left);
    check((0, 0), (0, 1), Action::Up);
    check((9, 9), (9, 8), Action::Down);
    check((3, 7), (4, 7), Action::Right);
}

#[test]
fn finished_states_get_the_base_actions_and_draw_nothing() {
    let scenario = Scenario::paper(2, 2).unwrap();
    let rules = scenario.rules();
    // Spider 0 on the top row, so that `Up` leaves the grid.
    let running = State::from_cells(
        &scenario,
        vec![Cell::new(4, 9), Cell::new(2, 2)],
        vec![Cell::new(7, 9), Cell::new(2, 6)],
    )
    .unwrap();
    let mut captured = running.clone();
    captured.active.fill(false);
    let mut truncated = running.clone();
    truncated.t = rules.max_steps;
    // With every fly captured the base policies choose `Up`; at the step
    // limit, their greedy steps (spider 0 right towards fly 0, spider 1 up
    // towards fly 1).
    let cases = [
        (&captured, [Action::Up, Action::Up]),
        (&truncated, [Action::Right, Action::Up]),
    ];
    for config in [
        small(),
        RolloutConfig {
            search: Search::Joint,
            ..small()
        },
        RolloutConfig {
            base: BasePolicy::HungarianGreedy,
            ..small()
        },
    ] {
        let mut policy = planner(config, &scenario);
        for (state, expected) in cases {
            let mut rng = SimRng::seed_from_u64(0);
            let mut actions = [Action::Stay; 2];
            policy.act(&scenario, state, &mut rng, &mut actions);
            assert_eq!(actions, expected, "{config:?}, {state:?}");
            assert_eq!(
                rng,
                SimRng::seed_from_u64(0),
                "a finished state drew samples"
            );
        }
    }
}

#[test]
fn configuration_errors_name_the_key() {
    let check = |text: &str, needle: &str| {
        let err = RolloutConfig::from_toml(text).unwrap_err().to_string();
        assert!(err.contains(needle), "{err:?} should mention {needle:?}");
    };
    check("depth = 0", "depth");
    check("samples = 0", "samples");
    check("parity_penalty = -1.0", "parity_penalty");
    check("colour = 3", "colour");
    check("search = \"exhaustive\"", "exhaustive");
    let joint = RolloutConfig::from_toml("search = \"joint\"").unwrap();
    let err = Rollout::new(joint, &Scenario::paper(5, 2).unwrap()).unwrap_err();
    assert!(matches!(
        err,
        RolloutError::JointTooLarge { spiders: 5, .. }
    ));
    let message = err.to_string();
    assert!(
        message.contains("joint") && message.contains("agent-by-agent"),
        "{message}"
    );
    assert!(Rollout::new(joint, &Scenario::paper(4, 2).unwrap()).is_ok());
}

#[test]
fn configurations_round_trip_through_toml() {
    let config = RolloutConfig {
        depth: 7,
        base: BasePolicy::HungarianGreedy,
        horizon: Horizon::Episode,
        ..RolloutConfig::default()
    };
    let parsed = RolloutConfig::from_toml(&config.to_toml()).unwrap();
    assert_eq!(parsed.get(), &config);
    assert_eq!(
        RolloutConfig::from_toml("").unwrap(),
        ValidRolloutConfig::default()
    );
}

#[test]
fn rollout_beats_closest_on_paired_episodes() {
    let scenario = Scenario::paper(2, 3).unwrap();
    let episodes = 60;
    let mean = |policy: &mut dyn Policy| {
        let total: u32 = (0..episodes)
            .map(|k| episode(&scenario, policy, 1000 + k, 500).0)
            .sum();
        f64::from(total) / episodes as f64
    };
    let closest = mean(&mut ClosestPolicy);
    let rollout = mean(&mut planner(RolloutConfig::default(), &scenario));
    assert!(rollout < closest, "rollout {rollout}, closest {closest}");
}

#[test]
fn the_planner_is_send_and_boxes_as_a_policy() {
    fn send<T: Send>(_: &T) {}
    let scenario = Scenario::paper(2, 2).unwrap();
    let planner = planner(small(), &scenario);
    send(&planner);
    let boxed: Box<dyn Policy + Send> = Box::new(planner);
    drop(boxed);
}
