//! The shipped configurations load, validate and run.

use std::path::{Path, PathBuf};

use pursuit_experiments::{ExperimentConfig, ResultsFile, Silent, run, write_run};

fn config(name: &str) -> ExperimentConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    ExperimentConfig::from_toml(&text).unwrap()
}

#[test]
fn paper_toml_is_the_default_configuration() {
    let paper = config("paper.toml");
    assert_eq!(paper, ExperimentConfig::default());
    assert_eq!(paper.validate().unwrap().scenarios.len(), 40);
}

#[test]
fn the_smoke_configuration_writes_a_complete_run_folder() {
    let mut smoke = config("smoke.toml");
    let dir: PathBuf = std::env::temp_dir().join(format!("pursuit-smoke-{}", std::process::id()));
    smoke.out = dir.clone();
    let experiment = smoke.validate().unwrap();
    let results = run(&experiment, &Silent).unwrap();
    let files = write_run(&dir, &experiment, &results, 0.0).unwrap();
    for file in &files.written {
        let len = std::fs::metadata(dir.join(file)).unwrap().len();
        assert!(len > 0, "{file:?} is empty");
    }
    let json: ResultsFile =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    assert_eq!(
        json.cells.len(),
        experiment.methods.len() * experiment.scenarios.len()
    );
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), json.cells.len() + 1);
    let saved = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    let reloaded = ExperimentConfig::from_toml(&saved).unwrap();
    assert_eq!(reloaded.rules.resolve(), smoke.rules.resolve());
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("## Paired comparison against `closest`"));
    // Of the paper's methods only Rollout runs here: no figure of them alone.
    assert!(files.written.iter().any(|f| f.ends_with("fig2_length.svg")));
    assert!(!dir.join("fig2_paper.png").exists());
    // 1 × 1 and 2 × 1 are small enough to solve exactly; 1 × 3 and 2 × 3 are not.
    assert!(report.contains("## Optimality gap"));
    let solved: Vec<_> = json.optima.iter().map(|o| (o.spiders, o.flies)).collect();
    assert_eq!(solved, [(1, 1), (2, 1)]);
    assert!((json.optima[0].mean_length - 7.405_160).abs() < 1e-5);
    assert_eq!(json.gaps.len(), 2 * experiment.methods.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn learner_and_ablation_tomls_are_the_defaults() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    let mappo = pursuit_learn::MappoConfig::from_toml(&read("mappo.toml")).unwrap();
    assert_eq!(mappo, pursuit_learn::MappoConfig::default());
    let set = pursuit_learn::MappoConfig::from_toml(&read("mappo-set.toml")).unwrap();
    assert_eq!(set, pursuit_learn::MappoConfig::one_model());
    set.check().unwrap();
    let dqn = pursuit_learn::dqn::DqnConfig::from_toml(&read("dqn.toml")).unwrap();
    assert_eq!(dqn, pursuit_learn::dqn::DqnConfig::default());
    let ablation = pursuit_experiments::AblationConfig::from_toml(&read("ablation.toml")).unwrap();
    assert_eq!(ablation, pursuit_experiments::AblationConfig::default());
    assert_eq!(ablation.validate().unwrap().variants.len(), 3);
    // The shared-actor ablation differs from the default in its name, its
    // folder and its actors, nothing else.
    let shared =
        pursuit_experiments::AblationConfig::from_toml(&read("ablation-shared.toml")).unwrap();
    let expected = pursuit_experiments::AblationConfig {
        name: "ablation-shared".into(),
        out: "runs/ablation-shared".into(),
        mappo: pursuit_learn::MappoConfig {
            actors: pursuit_learn::mappo::ActorSharing::Shared,
            ..ablation.mappo.clone()
        },
        ..ablation.clone()
    };
    assert_eq!(shared, expected);
}

#[test]
fn a_partial_mappo_table_keeps_the_ablation_s_other_mappo_settings() {
    use pursuit_experiments::AblationConfig;
    use pursuit_learn::mappo::ActorSharing;
    let default = AblationConfig::default();
    assert_eq!(default.mappo.actors, ActorSharing::Dedicated);
    let config = AblationConfig::from_toml(
        "[mappo]\nlearning_rate = 0.001\n\n[mappo.obs]\nparity = false\n",
    )
    .unwrap();
    // Only the two keys written change: the actors stay dedicated, and the
    // observation table keeps its other switch.
    let mut expected = default.clone();
    expected.mappo.learning_rate = 0.001;
    expected.mappo.obs.parity = false;
    assert_eq!(config, expected);
    assert!(config.mappo.obs.blocked);
    // Without a [mappo] table, or with a full one (what a run folder saves),
    // nothing changes.
    assert_eq!(
        AblationConfig::from_toml("name = \"x\"\n").unwrap().mappo,
        default.mappo
    );
    let saved = AblationConfig::from_toml(&default.to_toml()).unwrap();
    assert_eq!(saved.mappo, default.mappo);
    // Errors still name their line.
    let error = AblationConfig::from_toml("name = \"x\"\n[mappo]\nlearning_rat = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("learning_rat") && error.contains("line 3"),
        "{error}"
    );
}

#[test]
fn every_shipped_experiment_configuration_validates() {
    for name in [
        "paper.toml",
        "smoke.toml",
        "joint.toml",
        "learned-smoke.toml",
        "full-budget.toml",
        "seeds10.toml",
        "one-model.toml",
    ] {
        let experiment = config(name)
            .validate()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!experiment.scenarios.is_empty(), "{name}");
    }
}
