//! Model folders: round trips, missing files and scenarios a model cannot serve.

use std::path::PathBuf;

use pursuit_learn::common::network::Activation;
use pursuit_learn::mappo::{self, MappoConfig, MappoModel, MappoPolicy, Sampling};

use super::support::{self, actions};
use super::{scenario, small_config};

fn temp_dir(name: &str) -> PathBuf {
    support::temp_dir("mappo", name)
}

fn trained(max_flies: Option<usize>) -> MappoModel {
    let mut config = small_config(256).get().clone();
    config.obs.max_flies = max_flies;
    config.activation = Activation::Tanh;
    mappo::train(&config.check().unwrap(), scenario(5, 2, 3), 8, &mut |_| {})
        .unwrap()
        .last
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
    support::assert_missing_files_are_named(
        &temp_dir("missing"),
        |dir| MappoModel::load(dir).map(drop),
        |dir| trained(None).save(dir).unwrap(),
    );
}

#[test]
fn a_model_refuses_scenarios_it_cannot_serve() {
    let model = trained(Some(5));
    support::assert_serves_only_what_it_can(
        |s, other| model.policy_with(s, Sampling::Greedy, other).map(drop),
        "actor input",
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

#[test]
fn a_model_of_other_versions_or_inconsistent_slots_is_refused() {
    let dir = temp_dir("edited");
    trained(Some(5)).save(&dir).unwrap();
    support::assert_edited_descriptions_are_refused(&dir, |dir| MappoModel::load(dir).map(drop));
}

#[test]
fn weights_holding_a_nan_are_refused_and_a_save_leaves_one_folder() {
    let mut model = trained(None);
    let dir = temp_dir("nan");
    // Saving twice replaces the folder and leaves nothing beside it.
    model.save(&dir).unwrap();
    model.save(&dir).unwrap();
    let parent = dir.parent().unwrap();
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    let beside: Vec<String> = std::fs::read_dir(parent)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&name) && *n != name)
        .collect();
    assert!(beside.is_empty(), "{beside:?}");
    let layer = &mut model.net.critic.layers[0];
    layer.weight = burn::module::Param::from_tensor(layer.weight.val().mul_scalar(f32::NAN));
    model.save(&dir).unwrap();
    let error = MappoModel::load(&dir).unwrap_err();
    assert!(error.to_string().contains("NaN"), "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
}
