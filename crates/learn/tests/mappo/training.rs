//! Short training runs: learning beats chance, seeds fix everything, and
//! early stopping stops.

use pursuit_env::Policy;
use pursuit_heuristics::Heuristic;
use pursuit_learn::mappo::{self, ActorSharing, Credit, MappoConfig, Sampling};
use pursuit_learn::{Backend, Training};

use super::support::{self, mean_length};
use super::{scenario, small_config};

/// Both backends learn: flex (the default) and the deprecated ndarray,
/// which stays selectable.
#[test]
fn a_short_run_beats_the_random_policy_on_one_spider_and_one_fly() {
    let scenario = scenario(3, 1, 1);
    let random = mean_length(&scenario, Heuristic::Random.policy().as_mut(), 200);
    for backend in Backend::ALL {
        let config = MappoConfig {
            backend,
            ..small_config(8192).get().clone()
        }
        .check()
        .unwrap();
        let Training {
            last: model, curve, ..
        } = mappo::train(&config, scenario, 1, &mut |_| {}).unwrap();
        assert_eq!(curve.len(), 32);
        assert_eq!(model.spec.config.backend, backend);
        let mut learned = model.policy(&scenario, Sampling::Greedy).unwrap();
        let learned = mean_length(&scenario, &mut learned, 200);
        // Random walks take about 15 steps here; the parity bit lets the
        // learner catch the fly in about 2.
        assert!(
            learned < random / 3.0,
            "{}: learned {learned:.2} vs random {random:.2}",
            backend.name()
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_curve_and_model() {
    let scenario = scenario(5, 2, 2);
    let config = small_config(768);
    let run = |seed| {
        let t = mappo::train(&config, scenario, seed, &mut |_| {}).unwrap();
        (t.last, t.curve)
    };
    let ((a, curve_a), (b, curve_b), (_, curve_c)) = (run(3), run(3), run(4));
    let strip = |curve: &[pursuit_learn::CurvePoint]| -> Vec<_> {
        curve.iter().map(|p| p.without_timing()).collect()
    };
    assert_eq!(strip(&curve_a), strip(&curve_b));
    assert_ne!(strip(&curve_a), strip(&curve_c));
    let mut pa = a.policy(&scenario, Sampling::Stochastic).unwrap();
    let mut pb = b.policy(&scenario, Sampling::Stochastic).unwrap();
    let (mut world, mut ra, mut rb) = (rng(0), rng(1), rng(1));
    let (mut x, mut y) = ([pursuit_env::Action::Up; 2], [pursuit_env::Action::Up; 2]);
    for _ in 0..50 {
        let state = pursuit_env::State::random(&scenario, &mut world);
        pa.act(&scenario, &state, &mut ra, &mut x);
        pb.act(&scenario, &state, &mut rb, &mut y);
        assert_eq!(x, y);
    }
}

fn rng(seed: u64) -> pursuit_env::SimRng {
    rand::SeedableRng::seed_from_u64(seed)
}

#[test]
fn the_progress_callback_sees_every_point() {
    let mut seen = Vec::new();
    let Training { curve, .. } = mappo::train(&small_config(512), scenario(4, 1, 2), 0, &mut |p| {
        seen.push(*p)
    })
    .unwrap();
    assert_eq!(seen, curve);
    assert_eq!(
        curve.iter().map(|p| p.steps).collect::<Vec<_>>(),
        [256, 512]
    );
    assert!(curve.iter().all(|p| p.timing.steps_per_second > 0.0));
}

#[test]
fn dedicated_actors_with_team_credit_train_and_act() {
    let config = MappoConfig {
        actors: ActorSharing::Dedicated,
        credit: Credit::Team,
        ..small_config(8192).get().clone()
    }
    .check()
    .unwrap();
    let scenario = scenario(4, 2, 1);
    let Training {
        best: model, curve, ..
    } = mappo::train(&config, scenario, 2, &mut |_| {}).unwrap();
    assert_eq!(model.shape.actor.groups, 2);
    assert_eq!(model.shape.values(), 1);
    assert!(
        curve
            .iter()
            .all(|p| p.policy_loss.is_finite() && p.value_loss.is_finite())
    );
    let mut policy = model.policy(&scenario, Sampling::Greedy).unwrap();
    let learned = mean_length(&scenario, &mut policy, 200);
    let random = mean_length(&scenario, Heuristic::Random.policy().as_mut(), 200);
    // Random walks take about 15 steps here (the mean of 200 episodes has a
    // standard error of about 1); this run's greedy policy takes about 4.1.
    // A third of random, about 5, lies ten standard errors below random, so
    // the test fails for a learner that does not learn. It is closer to the
    // learned mean: a changed seed may need a look before the bound moves.
    assert!(
        learned < random / 3.0,
        "learned {learned:.2} vs random {random:.2}"
    );
}

#[test]
fn early_stopping_ends_a_run_whose_reward_stopped_improving() {
    // One spider, one fly on 3×3 is learned within a few updates, after
    // which the 100-episode mean reward plateaus.
    let config = MappoConfig {
        patience: 1024,
        ..small_config(200_000).get().clone()
    }
    .check()
    .unwrap();
    let training = mappo::train(&config, scenario(3, 1, 1), 5, &mut |_| {}).unwrap();
    let best = support::assert_stopped_early(&training.curve, 1024, 200_000);
    // The best model is kept: the networks of the best update, not the
    // last, which trained `patience` steps past it.
    assert_eq!(training.best_step, best);
    let dir = support::temp_dir("mappo", "best-and-last");
    training.best.save(dir.join("best")).unwrap();
    training.last.save(dir.join("last")).unwrap();
    let weights = |name: &str| std::fs::read(dir.join(name).join("model.bpk")).unwrap();
    assert_ne!(weights("best"), weights("last"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_fly_mix_trains_one_model_for_every_count() {
    let config = MappoConfig {
        fly_mix: vec![1, 2, 3],
        ..small_config(16384).get().clone()
    }
    .check()
    .unwrap();
    // The training scenario names the spiders; the mix names the flies.
    let Training {
        last: model, curve, ..
    } = mappo::train(&config, scenario(4, 1, 3), 1, &mut |_| {}).unwrap();
    assert_eq!(model.spec.max_flies, 3);
    assert!(curve.last().unwrap().episodes > 0);
    for flies in 1..=3 {
        let cell = scenario(4, 1, flies);
        let mut learned = model.policy(&cell, Sampling::Greedy).unwrap();
        let learned = mean_length(&cell, &mut learned, 100);
        let random = mean_length(&cell, Heuristic::Random.policy().as_mut(), 100);
        assert!(
            learned < random,
            "{flies} flies: learned {learned:.2} vs random {random:.2}"
        );
    }
    assert!(model.policy(&scenario(4, 1, 4), Sampling::Greedy).is_err());
    let too_many = MappoConfig {
        fly_mix: vec![1, 5],
        obs: pursuit_learn::mappo::ObsSwitches {
            max_flies: Some(4),
            ..Default::default()
        },
        ..MappoConfig::default()
    };
    assert!(
        too_many
            .check()
            .unwrap_err()
            .to_string()
            .contains("fly_mix")
    );
}
