//! Short training runs: learning beats chance, seeds fix everything, and
//! the curve is made as documented.

use pursuit_env::{Action, Policy, SimRng, State};
use pursuit_heuristics::Heuristic;
use pursuit_learn::dqn::{self, DqnConfig};
use pursuit_learn::{CurvePoint, Training};
use rand::SeedableRng;

use super::support::{self, mean_length};
use super::{scenario, small_config};

#[test]
fn a_short_run_beats_the_random_policy_on_one_spider_and_one_fly() {
    let scenario = scenario(3, 1, 1);
    let Training {
        last: model, curve, ..
    } = dqn::train(&small_config(6144), scenario, 1, &mut |_| {}).unwrap();
    assert_eq!(curve.len(), 24);
    let mut learned = model.policy(&scenario).unwrap();
    let learned = mean_length(&scenario, &mut learned, 200);
    let random = mean_length(&scenario, Heuristic::Random.policy().as_mut(), 200);
    // Random walks take about 15 steps here; with the parity and blocked
    // bits the learner catches the fly in about 2.
    assert!(
        learned < random / 3.0,
        "learned {learned:.2} vs random {random:.2}"
    );
}

fn strip(curve: &[CurvePoint]) -> Vec<CurvePoint> {
    curve.iter().map(|p| p.without_timing()).collect()
}

#[test]
fn the_same_seed_gives_the_same_curve_and_model() {
    let scenario = scenario(5, 2, 2);
    let config = small_config(1024);
    let run = |seed| {
        let t = dqn::train(&config, scenario, seed, &mut |_| {}).unwrap();
        (t.last, t.curve)
    };
    let ((a, curve_a), (b, curve_b), (_, curve_c)) = (run(3), run(3), run(4));
    assert_eq!(strip(&curve_a), strip(&curve_b));
    assert_ne!(strip(&curve_a), strip(&curve_c));
    assert!(curve_a.last().unwrap().updates > 0, "it learned something");
    let mut pa = a.policy(&scenario).unwrap();
    let mut pb = b.policy(&scenario).unwrap();
    let (mut world, mut rng) = (SimRng::seed_from_u64(0), SimRng::seed_from_u64(1));
    let (mut x, mut y) = ([Action::Up; 2], [Action::Up; 2]);
    for _ in 0..50 {
        let state = State::random(&scenario, &mut world);
        pa.act(&scenario, &state, &mut rng, &mut x);
        pb.act(&scenario, &state, &mut rng, &mut y);
        assert_eq!(x, y);
    }
}

#[test]
fn curve_points_follow_the_schedule() {
    let mut seen = Vec::new();
    let config = small_config(1000);
    let Training { curve, .. } =
        dqn::train(&config, scenario(4, 1, 2), 0, &mut |p| seen.push(*p)).unwrap();
    assert_eq!(seen, curve);
    // Points every 256 steps and at the end (1000 rounded up to 1000, a
    // multiple of 8 environments).
    assert_eq!(
        curve.iter().map(|p| p.steps).collect::<Vec<_>>(),
        [256, 512, 768, 1000]
    );
    // No update before learning starts; one per 4 steps after it.
    assert_eq!(curve[0].updates, 0);
    assert_eq!(curve[0].policy_loss, 0.0);
    assert_eq!(curve.last().unwrap().updates, (1000 - 256) / 4);
    // The entropy field carries ε.
    for p in &curve {
        assert_eq!(p.entropy, config.epsilon(p.steps));
        assert_eq!(p.policy_loss, p.value_loss);
        assert!(p.timing.steps_per_second > 0.0);
    }
}

#[test]
fn plain_dqn_and_the_raw_observation_train_too() {
    let config = DqnConfig {
        double: false,
        fly_encoder: 0,
        ..small_config(8192).get().clone()
    }
    .check()
    .unwrap();
    let scenario = scenario(5, 3, 2);
    let Training {
        best: model, curve, ..
    } = dqn::train(&config, scenario, 2, &mut |_| {}).unwrap();
    assert!(model.shape.slots.is_none());
    assert!(curve.iter().all(|p| p.policy_loss.is_finite()));
    let mut policy = model.policy(&scenario).unwrap();
    let learned = mean_length(&scenario, &mut policy, 200);
    let random = mean_length(&scenario, Heuristic::Random.policy().as_mut(), 200);
    // Random walks take about 25 steps here (standard error of the
    // 200-episode mean about 2); this run's policy takes about 7.6, so
    // half of random leaves a margin of several standard errors each way.
    assert!(
        learned < random / 2.0,
        "learned {learned:.2} vs random {random:.2}"
    );
}

#[test]
fn early_stopping_ends_a_run_whose_reward_stopped_improving() {
    let config = DqnConfig {
        patience: 1024,
        exploration_fraction: 0.025,
        ..small_config(200_000).get().clone()
    }
    .check()
    .unwrap();
    let warmup = config.exploration_steps();
    assert_eq!(warmup, 5_000);
    let training = dqn::train(&config, scenario(3, 1, 1), 5, &mut |_| {}).unwrap();
    let last = training.curve.last().unwrap().steps;
    assert!(last < 200_000, "ran to the budget");
    let best = training.best_step;
    // Patience counts from the best mean or the end of the ε decay,
    // whichever is later, and the rule is checked at every curve point.
    let from = best.max(warmup);
    assert!(
        (1024..1024 + config.steps_per_point).contains(&(last - from)),
        "stopped at {last}, best at {best}, ε decayed at {warmup}"
    );
    let means = training
        .curve
        .iter()
        .filter_map(|p| p.mean_reward.map(|r| (r, p.steps)));
    let (_, first_best) = means.fold(
        (f32::NEG_INFINITY, 0),
        |top, (r, s)| {
            if r > top.0 { (r, s) } else { top }
        },
    );
    // The best model is kept: the networks of the best update, not the
    // last, which trained `patience` steps past it.
    assert_eq!(best, first_best);
    let dir = support::temp_dir("dqn", "best-and-last");
    training.best.save(dir.join("best")).unwrap();
    training.last.save(dir.join("last")).unwrap();
    let weights = |name: &str| std::fs::read(dir.join(name).join("model.bpk")).unwrap();
    assert_ne!(weights("best"), weights("last"));
    std::fs::remove_dir_all(&dir).unwrap();
}
