//! Model folders: round trips, missing files and scenarios a model cannot serve.

use std::path::PathBuf;

use pursuit_env::{Action, Policy, Scenario, SimRng, State};
use pursuit_learn::LearnError;
use pursuit_learn::dqn::{self, DqnModel, DqnPolicy};
use rand::SeedableRng;

use super::{scenario, small_config};

/// A fresh, empty folder under the system's temporary directory.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pursuit-dqn-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn trained(max_flies: Option<usize>) -> DqnModel {
    let mut config = small_config(512).get().clone();
    config.obs.max_flies = max_flies;
    let (model, _) =
        dqn::train(&config.check().unwrap(), scenario(5, 2, 3), 8, &mut |_| {}).unwrap();
    model
}

fn actions(policy: &mut DqnPolicy, states: u64) -> Vec<[Action; 2]> {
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
    let loaded = DqnModel::load(&dir).unwrap();
    assert_eq!(loaded.spec, model.spec);
    assert_eq!(loaded.spec.max_flies, 3);
    let scenario = scenario(5, 2, 3);
    let mut a = model.policy(&scenario).unwrap();
    let mut b = loaded.policy(&scenario).unwrap();
    let (x, y) = (actions(&mut a, 200), actions(&mut b, 200));
    assert_eq!(x, y);
    // Not a constant policy, or the comparison would prove little.
    assert!(x.iter().any(|a| *a != x[0]), "{x:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_description_with_a_foreign_key_is_refused() {
    let dir = temp_dir("not-dqn");
    trained(None).save(&dir).unwrap();
    let text = std::fs::read_to_string(dir.join("model.toml")).unwrap();
    std::fs::write(
        dir.join("model.toml"),
        text.replace("double = true", "clip = 0.2"),
    )
    .unwrap();
    let error = DqnModel::load(&dir).unwrap_err();
    assert!(matches!(error, LearnError::ModelToml { .. }), "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_files_are_errors_naming_the_path() {
    let dir = temp_dir("missing");
    match DqnModel::load(&dir) {
        Err(LearnError::MissingModel { path }) => assert_eq!(path, dir.join("model.toml")),
        other => panic!("{other:?}"),
    }
    trained(None).save(&dir).unwrap();
    std::fs::remove_file(dir.join("model.bpk")).unwrap();
    let error = DqnModel::load(&dir).unwrap_err();
    assert!(matches!(&error, LearnError::MissingModel { path } if *path == dir.join("model.bpk")));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_model_refuses_scenarios_it_cannot_serve() {
    let model = trained(Some(5));
    let refuse = |s: Scenario, needle: &str| match model.policy(&s) {
        Err(e @ LearnError::Incompatible { .. }) => {
            assert!(e.to_string().contains(needle), "{e}")
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("served {s:?}"),
    };
    refuse(scenario(5, 3, 3), "Q-network per spider");
    refuse(scenario(5, 2, 6), "max_flies");
    refuse(scenario(6, 2, 3), "grid");
    let mut stay = *scenario(5, 2, 3).rules();
    stay.stay = true;
    refuse(Scenario::new(stay, 2, 3).unwrap(), "actions");
    for flies in [1, 3, 5] {
        assert!(model.policy(&scenario(5, 2, flies)).is_ok());
    }
    let mut longer = *scenario(5, 2, 3).rules();
    longer.max_steps = 900;
    assert!(model.policy(&Scenario::new(longer, 2, 3).unwrap()).is_ok());
}

#[test]
fn policies_can_move_between_threads_and_models_be_shared() {
    fn send<T: Send>() {}
    fn sync<T: Sync>() {}
    send::<DqnPolicy>();
    send::<DqnModel>();
    sync::<DqnModel>();
}
