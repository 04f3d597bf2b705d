//! Configuration files: defaults, round trips, errors that name the key,
//! and the ε schedule.

use pursuit_learn::Backend;
use pursuit_learn::dqn::{DqnConfig, DqnParamsError, ValidDqnConfig};
use pursuit_reward::Scheme;

#[test]
fn defaults_are_documented_values() {
    let c = ValidDqnConfig::paper();
    assert_eq!(c.learning_rate, 5e-4);
    assert_eq!(c.gamma, 0.99);
    assert_eq!(c.buffer_size, 100_000);
    assert_eq!(c.total_steps, 1_000_000);
    assert_eq!(c.patience, 100_000);
    assert_eq!(c.envs, 16);
    assert!(c.double);
    assert_eq!(c.reward.scheme, Scheme::Hungarian);
    assert_eq!(c.backend, Backend::Flex);
}

#[test]
fn a_configuration_round_trips_through_toml() {
    let c = DqnConfig::default();
    assert_eq!(DqnConfig::from_toml(&c.to_toml()).unwrap(), c);
    assert_eq!(DqnConfig::from_toml("").unwrap(), c);
}

#[test]
fn partial_files_override_only_their_keys() {
    let text = "backend = \"ndarray\"\ndouble = false\n[obs]\nparity = false\n[reward]\nscheme = \"closest\"\n";
    let c = ValidDqnConfig::from_toml(text).unwrap();
    assert_eq!(c.backend, Backend::Ndarray);
    assert!(!c.double);
    assert!(!c.obs.parity && c.obs.blocked);
    assert_eq!(c.reward.scheme, Scheme::Closest);
    assert_eq!(c.batch_size, DqnConfig::default().batch_size);
}

fn check(text: &str, key: &str) {
    match ValidDqnConfig::from_toml(text) {
        Err(e @ DqnParamsError::Invalid { .. }) => {
            assert!(e.to_string().contains(&format!("`{key}`")), "{e}")
        }
        Err(e @ DqnParamsError::Toml { .. }) => assert!(e.to_string().contains(key), "{e}"),
        Ok(_) => panic!("{text:?} was accepted"),
    }
}

#[test]
fn errors_name_the_key() {
    check("learning_rate = 0.0", "learning_rate");
    check("gamma = 1.5", "gamma");
    check("buffer_size = 0", "buffer_size");
    check("batch_size = 0", "batch_size");
    check("train_every = 0", "train_every");
    check("target_update = 0", "target_update");
    check("eps_start = 2.0", "eps_start");
    check("eps_end = -0.1", "eps_end");
    check("exploration_fraction = 1.5", "exploration_fraction");
    check("envs = 0", "envs");
    check("envs = 16\nsteps_per_point = 100", "steps_per_point");
    check("hidden = [64, 0]", "hidden");
    check("huber_delta = 0.0", "huber_delta");
    check("max_grad_norm = -1.0", "max_grad_norm");
    check("reward_scale = 0.0", "reward_scale");
    check("[obs]\nmax_flies = 0", "obs.max_flies");
    check("buffer = 3", "buffer");
    check("double = \"yes\"", "double");
}

#[test]
fn epsilon_decays_linearly_then_stays() {
    let c = DqnConfig {
        eps_start: 1.0,
        eps_end: 0.1,
        exploration_fraction: 0.25,
        total_steps: 1000,
        ..DqnConfig::default()
    }
    .check()
    .unwrap();
    let close = |steps: u64, expected: f32| {
        let eps = c.epsilon(steps);
        assert!(
            (eps - expected).abs() < 1e-6,
            "ε({steps}) = {eps}, not {expected}"
        );
    };
    close(0, 1.0);
    close(125, 0.55);
    close(250, 0.1);
    close(900, 0.1);
    close(5000, 0.1);
    let flat = DqnConfig {
        exploration_fraction: 0.0,
        eps_end: 0.2,
        ..DqnConfig::default()
    }
    .check()
    .unwrap();
    assert_eq!(flat.epsilon(0), 0.2);
}
