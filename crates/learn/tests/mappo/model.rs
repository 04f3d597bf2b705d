//! Model folders: round trips, missing files and scenarios a model cannot serve.

use std::path::PathBuf;

use pursuit_env::{Action, Policy, SimRng, State};
use pursuit_learn::mappo::{self, MappoConfig, MappoModel, MappoPolicy, Sampling};
use pursuit_learn::{LearnError, common::network::Activation};
use rand::SeedableRng;

use super::{scenario, small_config};

/// A fresh, empty folder under the system's temporary directory.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pursuit-learn-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn trained(max_flies: Option<usize>) -> MappoModel {
    let mut config = small_config(256).get().clone();
    config.obs.max_flies = max_flies;
    config.activation = Activation::Tanh;
    let (model, _) =
        mappo::train(&config.check().unwrap(), scenario(5, 2, 3), 8, &mut |_| {}).unwrap();
    model
}

fn actions(policy: &mut MappoPolicy, states: u64) -> Vec<[Action; 2]> {
    let scenario = scenario(5, 2, 3);
    let mut world = SimRng::seed_from_u64(11);
    let mut rng = SimRng::seed_from_u64(12);
    (0..states)
        .map(|_| {
            let state = State::random(&scenario, &mut world);
            let mut actions = [Action::Up; 2];
            policy.act(&scenario, &state, &mut rng, &mut actions);
            actions
        })
        .collect()
}

#[test]
fn a_saved_model_loads_and_acts_identically() {
    let model = trained(None);
    let dir = temp_dir("round-trip");
    model.save(&dir).unwrap();
    assert!(dir.join("model.bpk").is_file() && dir.join("model.toml").is_file());
    let loaded = MappoModel::load(&dir).unwrap();
    assert_eq!(loaded.spec, model.spec);
    assert_eq!(loaded.spec.max_flies, 3);
    let scenario = scenario(5, 2, 3);
    for sampling in [Sampling::Greedy, Sampling::Stochastic] {
        let mut a = model.policy(&scenario, sampling).unwrap();
        let mut b = loaded.policy(&scenario, sampling).unwrap();
        assert_eq!(actions(&mut a, 100), actions(&mut b, 100), "{sampling:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn greedy_and_stochastic_policies_differ_only_in_sampling() {
    let model = trained(None);
    let scenario = scenario(5, 2, 3);
    let mut greedy = model.policy(&scenario, Sampling::Greedy).unwrap();
    let mut again = model.policy(&scenario, Sampling::Greedy).unwrap();
    let mut stochastic = model.policy(&scenario, Sampling::Stochastic).unwrap();
    let greedy = actions(&mut greedy, 200);
    assert_eq!(greedy, actions(&mut again, 200));
    // A barely trained actor is close to uniform: sampling disagrees with
    // the argmax most of the time.
    let same = greedy
        .iter()
        .zip(actions(&mut stochastic, 200))
        .filter(|(a, b)| **a == *b)
        .count();
    assert!(same < 150, "{same} of 200 equal");
}

#[test]
fn missing_files_are_errors_naming_the_path() {
    let dir = temp_dir("missing");
    match MappoModel::load(&dir) {
        Err(LearnError::MissingModel { path }) => assert_eq!(path, dir.join("model.toml")),
        other => panic!("{other:?}"),
    }
    trained(None).save(&dir).unwrap();
    std::fs::remove_file(dir.join("model.bpk")).unwrap();
    let error = MappoModel::load(&dir).unwrap_err();
    assert!(matches!(&error, LearnError::MissingModel { path } if *path == dir.join("model.bpk")));
    assert!(error.to_string().contains("model.bpk"), "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_model_refuses_scenarios_it_cannot_serve() {
    let model = trained(Some(5));
    let refuse = |s: pursuit_env::Scenario, needle: &str| match model.policy(&s, Sampling::Greedy) {
        Err(e @ LearnError::Incompatible { .. }) => {
            assert!(e.to_string().contains(needle), "{e}")
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("served {s:?}"),
    };
    refuse(scenario(5, 3, 3), "spiders");
    refuse(scenario(5, 2, 6), "max_flies");
    refuse(scenario(6, 2, 3), "grid");
    let mut stay = *scenario(5, 2, 3).rules();
    stay.stay = true;
    refuse(pursuit_env::Scenario::new(stay, 2, 3).unwrap(), "actions");
    // Fewer flies, or up to max_flies, are served.
    for flies in [1, 3, 5] {
        assert!(
            model
                .policy(&scenario(5, 2, flies), Sampling::Greedy)
                .is_ok()
        );
    }
    // Other rules may differ.
    let mut longer = *scenario(5, 2, 3).rules();
    longer.max_steps = 900;
    assert!(
        model
            .policy(
                &pursuit_env::Scenario::new(longer, 2, 3).unwrap(),
                Sampling::Greedy
            )
            .is_ok()
    );
}

#[test]
fn policies_can_move_between_threads_and_models_be_shared() {
    fn send<T: Send>() {}
    fn sync<T: Sync>() {}
    send::<MappoPolicy>();
    send::<MappoModel>();
    // The experiment runner's `Method` is `Send + Sync` and holds a model.
    sync::<MappoModel>();
    let _ = MappoConfig::default();
}
