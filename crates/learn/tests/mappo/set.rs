//! The set architecture: permutation invariance, one model for every
//! size, a mix that trains, reproducibility, and models that load back.

use pursuit_env::{
    Action, AllocationRule, Allocator, ObsConfig, Observer, Policy, Preset, Scenario, SimRng, State,
};
use pursuit_heuristics::Heuristic;
use pursuit_learn::mappo::{self, Architecture, MappoConfig, MappoModel, Sampling, SetModel};
use pursuit_learn::{LearnError, Training};
use rand::SeedableRng;
use rand::seq::SliceRandom;

use super::support::{self, mean_length};
use super::{scenario, small_config};

/// The test configuration under the set architecture on `spider_mix` ×
/// `fly_mix`, `envs` split between the spider counts.
fn set_config(total_steps: u64, spider_mix: &[usize], fly_mix: &[usize]) -> MappoConfig {
    MappoConfig {
        architecture: Architecture::Set,
        spider_mix: spider_mix.to_vec(),
        fly_mix: fly_mix.to_vec(),
        fly_encoder: 16,
        ..small_config(total_steps).get().clone()
    }
}

fn train(config: MappoConfig, scenario: Scenario, seed: u64) -> Training<SetModel> {
    mappo::set::train(&config.check().unwrap(), scenario, seed, &mut |_| {}).unwrap()
}

/// A barely trained model (one update) on 1–2 spiders × 1–3 flies on 5 × 5.
fn small_model() -> SetModel {
    train(set_config(256, &[1, 2], &[1, 3]), scenario(5, 2, 3), 4).last
}

/// Every spider's actor-token rows of `state` under `allocation`, as the
/// model's policy writes them.
fn token_rows(
    model: &SetModel,
    scenario: &Scenario,
    state: &State,
    allocation: &[Option<usize>],
) -> Vec<f32> {
    let obs = ObsConfig {
        max_flies: None,
        ..model.spec.config.obs.to_obs_config()
    };
    let observer = Observer::new(*scenario, obs).unwrap();
    let n = scenario.spiders();
    let layout = model.spec.token_layout(n - 1, scenario.flies());
    let mut agent = vec![0.0; observer.agent_len()];
    let mut rows = vec![0.0; n * layout.len()];
    for (i, row) in rows.chunks_exact_mut(layout.len()).enumerate() {
        observer.write_agent(state, allocation, i, &mut agent);
        layout.write_row(n, i, &agent, None, row);
    }
    rows
}

fn logits(model: &SetModel, scenario: &Scenario, rows: Vec<f32>) -> Vec<f32> {
    let layout = model
        .spec
        .token_layout(scenario.spiders() - 1, scenario.flies());
    let device = model.net.device();
    let tensor = burn::tensor::Tensor::<2>::from_data(
        burn::tensor::TensorData::new(rows, [scenario.spiders(), layout.len()]),
        &device,
    );
    model
        .net
        .actor
        .forward(tensor, &layout)
        .into_data()
        .try_into_vec::<f32>()
        .unwrap()
}

#[test]
fn shuffling_spiders_and_flies_leaves_every_spiders_distribution_unchanged() {
    let model = small_model();
    let scenario = scenario(10, 4, 10);
    let mut rng = SimRng::seed_from_u64(21);
    for _ in 0..20 {
        let mut state = State::random(&scenario, &mut rng);
        state.active[3] = false;
        state.active[7] = false;
        let mut allocation = vec![None; 4];
        Allocator::new().allocate(&state, AllocationRule::Hungarian, &mut allocation);
        let before = logits(
            &model,
            &scenario,
            token_rows(&model, &scenario, &state, &allocation),
        );
        // New identities: spider i becomes spiders[i], fly j becomes flies[j].
        let mut spiders: Vec<usize> = (0..4).collect();
        let mut flies: Vec<usize> = (0..10).collect();
        spiders.shuffle(&mut rng);
        flies.shuffle(&mut rng);
        let mut shuffled = state.clone();
        let mut moved = vec![None; 4];
        for (i, &to) in spiders.iter().enumerate() {
            shuffled.spiders[to] = state.spiders[i];
            moved[to] = allocation[i].map(|j| flies[j]);
        }
        for (j, &to) in flies.iter().enumerate() {
            shuffled.flies[to] = state.flies[j];
            shuffled.active[to] = state.active[j];
        }
        let after = logits(
            &model,
            &scenario,
            token_rows(&model, &scenario, &shuffled, &moved),
        );
        let a = scenario.rules().action_count();
        for i in 0..4 {
            let (x, y) = (&before[i * a..][..a], &after[spiders[i] * a..][..a]);
            for (p, q) in x.iter().zip(y) {
                assert!((p - q).abs() < 1e-5, "spider {i}: {x:?} vs {y:?}");
            }
        }
        // The logits are not trivially equal across spiders (a broken
        // encoder that ignores its input would pass the check above).
        assert!(before[..a] != before[a..2 * a] || before[..a] != before[2 * a..3 * a]);
    }
}

#[test]
fn one_model_loads_and_plays_every_size_and_grid() {
    let model = small_model();
    let dir = support::temp_dir("mappo", "set-sizes");
    model.save(&dir).unwrap();
    let loaded = SetModel::load(&dir).unwrap();
    assert_eq!(loaded.spec, model.spec);
    assert_eq!(mappo::architecture_of(&dir).unwrap(), Architecture::Set);
    // A slots loader refuses the folder with a message that names the right one.
    let refused = MappoModel::load(&dir).unwrap_err().to_string();
    assert!(refused.contains("SetModel::load"), "{refused}");
    for (side, spiders, flies) in [
        (5, 1, 1),
        (10, 4, 10),
        (15, 4, 10),
        (10, 6, 15),
        (20, 8, 30),
    ] {
        let scenario = scenario(side, spiders, flies);
        let mut policy = loaded.policy(&scenario, Sampling::Greedy).unwrap();
        let mut original = model.policy(&scenario, Sampling::Greedy).unwrap();
        let mut world = SimRng::seed_from_u64(side.into());
        let mut rng = SimRng::seed_from_u64(1);
        for _ in 0..5 {
            let state = State::random(&scenario, &mut world);
            let mut actions = vec![Action::Up; spiders];
            let mut expected = actions.clone();
            policy.act(&scenario, &state, &mut rng, &mut actions);
            original.act(&scenario, &state, &mut rng, &mut expected);
            assert_eq!(actions, expected, "{spiders}×{flies} on {side}×{side}");
        }
        // Whole episodes end (capture or the step limit) without an error.
        let length = mean_length(&scenario, &mut policy, 2);
        assert!(length >= 1.0 && length <= f64::from(scenario.rules().max_steps));
    }
    // Another action set is refused, not played.
    let ma_gym = Scenario::new(Preset::MaGym.rules(), 4, 2).unwrap();
    let err = loaded.policy(&ma_gym, Sampling::Greedy).unwrap_err();
    assert!(matches!(err, LearnError::Incompatible { .. }), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_short_run_on_a_mix_beats_random_on_every_cell_of_it() {
    let config = set_config(16_384, &[1, 2], &[1, 2]);
    let training = train(config, scenario(4, 2, 2), 3);
    let model = training.best;
    // Both fly counts were trained, each about half the steps.
    let shares = &training.steps_per_fly_count;
    assert_eq!(shares.len(), 2, "{shares:?}");
    let total: u64 = shares.iter().map(|(_, s)| s).sum();
    assert!(
        shares
            .iter()
            .all(|(_, s)| (*s as f64 / total as f64 - 0.5).abs() < 0.1),
        "{shares:?}"
    );
    for (spiders, flies) in [(1, 1), (1, 2), (2, 1), (2, 2)] {
        let scenario = scenario(4, spiders, flies);
        let random = mean_length(&scenario, Heuristic::Random.policy().as_mut(), 200);
        let mut policy = model.policy(&scenario, Sampling::Greedy).unwrap();
        let learned = mean_length(&scenario, &mut policy, 200);
        // Random walks take 10 to 25 steps on these cells (standard error
        // of 200 episodes about 1); a policy that chases takes a few. Half
        // of random is many standard errors from both.
        assert!(
            learned < random / 2.0,
            "{spiders}×{flies}: learned {learned:.2} vs random {random:.2}"
        );
    }
}

/// The actions of `policy` on `states` random states of `scenario`.
fn actions(policy: &mut dyn Policy, scenario: &Scenario, states: u64) -> Vec<Vec<Action>> {
    let mut world = SimRng::seed_from_u64(11);
    let mut rng = SimRng::seed_from_u64(12);
    (0..states)
        .map(|_| {
            let state = State::random(scenario, &mut world);
            let mut actions = vec![Action::Up; scenario.spiders()];
            policy.act(scenario, &state, &mut rng, &mut actions);
            actions
        })
        .collect()
}

#[test]
fn a_set_run_is_a_pure_function_of_its_seed() {
    let run = |seed| {
        let t = train(set_config(512, &[1, 3], &[2]), scenario(5, 3, 2), seed);
        let curve: Vec<_> = t.curve.iter().map(|p| p.without_timing()).collect();
        let mut policy = t.last.policy(&scenario(5, 3, 2), Sampling::Greedy).unwrap();
        (curve, actions(&mut policy, &scenario(5, 3, 2), 20))
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7).0, run(8).0);
}

#[test]
fn set_only_keys_are_refused_elsewhere_and_checked() {
    let refuse = |config: MappoConfig, key: &str| {
        let err = config.check().unwrap_err().to_string();
        assert!(err.contains(key), "{err}");
    };
    refuse(
        MappoConfig {
            spider_mix: vec![1, 2],
            ..MappoConfig::default()
        },
        "`spider_mix`",
    );
    refuse(set_config(256, &[1, 1], &[]), "`spider_mix`");
    refuse(set_config(256, &[0, 1], &[]), "`spider_mix`");
    // 8 environments do not split evenly between 3 spider counts.
    refuse(set_config(256, &[1, 2, 3], &[]), "`envs`");
    refuse(
        MappoConfig {
            fly_encoder: 0,
            ..set_config(256, &[1], &[])
        },
        "`fly_encoder`",
    );
    // The keys round-trip through TOML and stay out of a slots config's text.
    let text = set_config(256, &[1, 2], &[1, 3]).to_toml();
    assert!(text.contains("architecture = \"set\""), "{text}");
    assert_eq!(
        MappoConfig::from_toml(&text).unwrap(),
        set_config(256, &[1, 2], &[1, 3])
    );
    assert!(!MappoConfig::default().to_toml().contains("architecture"));
}
