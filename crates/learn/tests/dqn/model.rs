//! Model folders: round trips, missing files and scenarios a model cannot serve.

use std::path::PathBuf;

use pursuit_learn::LearnError;
use pursuit_learn::dqn::{self, DqnModel, DqnPolicy};

use super::support::{self, actions};
use super::{scenario, small_config};

fn temp_dir(name: &str) -> PathBuf {
    support::temp_dir("dqn", name)
}

fn trained(max_flies: Option<usize>) -> DqnModel {
    let mut config = small_config(512).get().clone();
    config.obs.max_flies = max_flies;
    dqn::train(&config.check().unwrap(), scenario(5, 2, 3), 8, &mut |_| {})
        .unwrap()
        .last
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
    support::assert_missing_files_are_named(
        &temp_dir("missing"),
        |dir| DqnModel::load(dir).map(drop),
        |dir| trained(None).save(dir).unwrap(),
    );
}

#[test]
fn a_model_refuses_scenarios_it_cannot_serve() {
    let model = trained(Some(5));
    support::assert_serves_only_what_it_can(
        |s, other| model.policy_with(s, other).map(drop),
        "Q-network",
    );
}

#[test]
fn policies_can_move_between_threads_and_models_be_shared() {
    fn send<T: Send>() {}
    fn sync<T: Sync>() {}
    send::<DqnPolicy>();
    send::<DqnModel>();
    sync::<DqnModel>();
}

#[test]
fn a_model_of_other_versions_or_inconsistent_slots_is_refused() {
    let dir = temp_dir("edited");
    trained(Some(5)).save(&dir).unwrap();
    support::assert_edited_descriptions_are_refused(&dir, |dir| DqnModel::load(dir).map(drop));
}

#[test]
fn a_dqn_model_loaded_as_mappo_names_its_learner() {
    let dir = temp_dir("as-mappo");
    trained(None).save(&dir).unwrap();
    let error = pursuit_learn::mappo::MappoModel::load(&dir).unwrap_err();
    assert!(error.to_string().contains("this is a DQN model"), "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
}
