//! Helpers that both learners' test binaries share (each includes this
//! file as its `support` module), so that a rule the learners share is
//! tested the same way for both.

use std::path::{Path, PathBuf};

use pursuit_env::{Action, Env, Policy, Preset, Rules, Scenario, SimRng, State, Status};
use pursuit_learn::{CurvePoint, LearnError, OtherRules};
use rand::SeedableRng;

/// `spiders × flies` under the `paper` rules on a `side × side` grid.
pub fn scenario(side: u16, spiders: usize, flies: usize) -> Scenario {
    let rules = Rules {
        width: side,
        height: side,
        ..Rules::default()
    };
    Scenario::new(rules, spiders, flies).expect("a valid scenario")
}

/// A fresh, empty folder under the system's temporary directory.
pub fn temp_dir(learner: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pursuit-{learner}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The actions of `policy` on `states` random states of the 2 spiders × 3
/// flies scenario on 5 × 5 that the model tests train on.
pub fn actions(policy: &mut dyn Policy, states: u64) -> Vec<[Action; 2]> {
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

/// Mean episode length of `policy` over `episodes` resets (seeds `0..`).
pub fn mean_length(scenario: &Scenario, policy: &mut dyn Policy, episodes: u64) -> f64 {
    let mut total = 0u64;
    for seed in 0..episodes {
        let mut env = Env::new(*scenario, 1000 + seed);
        let mut rng = SimRng::seed_from_u64(seed);
        let mut actions = vec![Action::Up; scenario.spiders()];
        policy.reset(scenario);
        loop {
            policy.act(scenario, env.state(), &mut rng, &mut actions);
            if env.step(&actions).unwrap().status != Status::Running {
                break;
            }
        }
        total += u64::from(env.state().t);
    }
    total as f64 / episodes as f64
}

/// Asserts that a run with `patience` stopped before `budget`, exactly
/// `patience` steps after its best mean episode reward; returns the step of
/// that best (the first of equal means).
#[allow(
    dead_code,
    reason = "DQN's rule has a warmup; only the MAPPO tests use this"
)]
pub fn assert_stopped_early(curve: &[CurvePoint], patience: u64, budget: u64) -> u64 {
    let last = curve.last().unwrap().steps;
    assert!(last < budget, "ran to the budget");
    let best = curve
        .iter()
        .filter_map(|p| p.mean_reward.map(|r| (r, p.steps)))
        .fold((f32::NEG_INFINITY, 0), |best, (r, s)| {
            if r > best.0 { (r, s) } else { best }
        });
    assert_eq!(last - best.1, patience);
    best.1
}

/// Asserts that loading from `dir` names the missing file: first the
/// description, then (after `save` wrote a model and its weights were
/// deleted) the weights.
pub fn assert_missing_files_are_named(
    dir: &Path,
    load: impl Fn(&Path) -> Result<(), LearnError>,
    save: impl Fn(&Path),
) {
    match load(dir) {
        Err(LearnError::MissingModel { path }) => assert_eq!(path, dir.join("model.toml")),
        other => panic!("{other:?}"),
    }
    save(dir);
    std::fs::remove_file(dir.join("model.bpk")).unwrap();
    let error = load(dir).unwrap_err();
    assert!(matches!(&error, LearnError::MissingModel { path } if *path == dir.join("model.bpk")));
    assert!(error.to_string().contains("model.bpk"), "{error}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Asserts what a model trained on 2 spiders × 3 flies on 5 × 5 with
/// `max_flies = 5` serves (`serve` makes its policy): not another spider
/// count (the message names `per_spider`), more flies than its slots,
/// another grid or another action set, even when other rules are allowed;
/// fewer flies, up to its slots, and another reset margin; other dynamics
/// (collisions, captures, fly moves, step limit) only when allowed.
pub fn assert_serves_only_what_it_can(
    serve: impl Fn(&Scenario, OtherRules) -> Result<(), LearnError>,
    per_spider: &str,
) {
    let refuse = |s: Scenario, needle: &str| match serve(&s, OtherRules::Allow) {
        Err(e @ LearnError::Incompatible { .. }) => {
            assert!(e.to_string().contains(needle), "{e}")
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(()) => panic!("served {s:?}"),
    };
    refuse(scenario(5, 3, 3), &format!("{per_spider} per spider"));
    refuse(scenario(5, 2, 6), "max_flies");
    refuse(scenario(6, 2, 3), "grid");
    let mut stay = *scenario(5, 2, 3).rules();
    stay.stay = true;
    refuse(Scenario::new(stay, 2, 3).unwrap(), "actions");
    for flies in [1, 3, 5] {
        assert!(
            serve(&scenario(5, 2, flies), OtherRules::Refuse).is_ok(),
            "{flies} flies"
        );
    }
    let trained = *scenario(5, 2, 3).rules();
    let margin = Rules {
        reset_margin: 1,
        ..trained
    };
    assert!(serve(&Scenario::new(margin, 2, 3).unwrap(), OtherRules::Refuse).is_ok());
    let others = [
        (
            "max_steps",
            Rules {
                max_steps: 900,
                ..trained
            },
        ),
        (
            "spider_collisions",
            Rules {
                spider_collisions: false,
                ..trained
            },
        ),
        (
            "capture_on_fly_landing",
            Rules {
                capture_on_fly_landing: true,
                ..trained
            },
        ),
        ("fly_moves", Preset::MaGym.rules()),
    ];
    for (key, rules) in others {
        let rules = Rules {
            width: 5,
            height: 5,
            stay: false,
            ..rules
        };
        let other = Scenario::new(rules, 2, 3).unwrap();
        match serve(&other, OtherRules::Refuse) {
            Err(e @ LearnError::OtherRules { .. }) => {
                let message = e.to_string();
                assert!(
                    message.contains(key) && message.contains("allow"),
                    "{message}"
                );
            }
            Err(e) => panic!("unexpected error {e}"),
            Ok(()) => panic!("served {key} silently"),
        }
        assert!(serve(&other, OtherRules::Allow).is_ok(), "{key} allowed");
    }
}

/// Asserts that the model saved in `dir` (with `max_flies = 5`) fails to
/// load (`load`) once its description claims other semantic versions, or
/// top-level fly slots that disagree with its configuration's; removes `dir`.
pub fn assert_edited_descriptions_are_refused(
    dir: &Path,
    load: impl Fn(&Path) -> Result<(), LearnError>,
) {
    let learn = format!("learn = {}", pursuit_learn::Versions::CURRENT.learn);
    assert_edited_description_is_refused(
        dir,
        &load,
        |t| t.replace(&learn, "learn = 0"),
        "versions",
    );
    // Another activation keeps every shape, so the weights would load into
    // it: the checksums recorded at saving catch it.
    assert_edited_description_is_refused(
        dir,
        &load,
        |text| {
            let (tanh, relu) = ("activation = \"tanh\"", "activation = \"relu\"");
            if text.contains(tanh) {
                text.replacen(tanh, relu, 1)
            } else {
                text.replacen(relu, tanh, 1)
            }
        },
        "not the file saved with this model",
    );
    // The top-level count comes first in the file, `[config.obs]`'s later.
    assert_edited_description_is_refused(
        dir,
        &load,
        |text| text.replacen("max_flies = 5", "max_flies = 4", 1),
        "disagrees",
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// Asserts that a saved model whose `model.toml` was edited (`edit` maps
/// its text) fails to load (`load`) with an error containing `needle`.
fn assert_edited_description_is_refused(
    dir: &Path,
    load: impl Fn(&Path) -> Result<(), LearnError>,
    edit: impl Fn(&str) -> String,
    needle: &str,
) {
    assert!(load(dir).is_ok(), "the unedited model loads");
    let path = dir.join("model.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let edited = edit(&text);
    assert_ne!(edited, text, "the edit changed nothing");
    std::fs::write(&path, edited).unwrap();
    match load(dir) {
        Err(e) => assert!(e.to_string().contains(needle), "{e}"),
        Ok(()) => panic!("loaded an edited model"),
    }
    std::fs::write(&path, text).unwrap();
}
