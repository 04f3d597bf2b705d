//! Configuration files: defaults, round trips and errors that name the key.

use pursuit_learn::Backend;
use pursuit_learn::mappo::{ActorSharing, MappoConfig, MappoParamsError, ValidMappoConfig};
use pursuit_reward::Scheme;

#[test]
fn defaults_are_the_papers() {
    let c = ValidMappoConfig::paper();
    assert_eq!(c.learning_rate, 3e-4);
    assert_eq!(c.clip, 0.2);
    assert_eq!(c.gamma, 0.99);
    assert_eq!(c.gae_lambda, 0.95);
    assert_eq!(c.steps_per_update, 2048);
    assert_eq!(c.epochs, 10);
    assert_eq!(c.minibatch, 64);
    assert_eq!(c.total_steps, 1_000_000);
    assert_eq!(c.patience, 100_000);
    assert_eq!(c.reward.scheme, Scheme::Hungarian);
    assert_eq!(c.backend, Backend::Flex);
}

#[test]
fn a_configuration_round_trips_through_toml() {
    let c = MappoConfig::default();
    assert_eq!(MappoConfig::from_toml(&c.to_toml()).unwrap(), c);
    assert_eq!(MappoConfig::from_toml("").unwrap(), c);
}

#[test]
fn partial_files_override_only_their_keys() {
    let text = "backend = \"ndarray\"\nactors = \"dedicated\"\n[obs]\nparity = false\n[reward]\nscheme = \"closest\"\n";
    let c = ValidMappoConfig::from_toml(text).unwrap();
    assert_eq!(c.backend, Backend::Ndarray);
    assert_eq!(c.actors, ActorSharing::Dedicated);
    assert!(!c.obs.parity && c.obs.blocked);
    assert_eq!(c.reward.scheme, Scheme::Closest);
    assert_eq!(c.epochs, 10);
}

fn check(text: &str, key: &str) {
    match ValidMappoConfig::from_toml(text) {
        Err(e @ MappoParamsError::Invalid { .. }) => {
            assert!(e.to_string().contains(&format!("`{key}`")), "{e}")
        }
        Err(e @ MappoParamsError::Toml { .. }) => assert!(e.to_string().contains(key), "{e}"),
        Ok(_) => panic!("{text:?} was accepted"),
    }
}

#[test]
fn errors_name_the_key() {
    check("clip = -1.0", "clip");
    check("learning_rate = 0.0", "learning_rate");
    check("gamma = 1.5", "gamma");
    check("envs = 0", "envs");
    check("envs = 16\nsteps_per_update = 100", "steps_per_update");
    check("minibatch = 5000", "minibatch");
    check("actor_hidden = [64, 0]", "actor_hidden");
    check("reward_scale = 0.0", "reward_scale");
    check("[obs]\nmax_flies = 0", "obs.max_flies");
    check("epoch = 3", "epoch");
    check("backend = \"cuda\"", "backend");
}
