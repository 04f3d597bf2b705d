//! Learned methods through the experiment crate: training folders, model
//! discovery, the ablation's run folder, and resuming.

use std::path::PathBuf;

use pursuit_env::{Preset, RulesFile, Scenario};
use pursuit_experiments::{
    AblationConfig, LearnedMethod, Learner, LearnerConfig, Method, MethodError, Progress,
    TrainProgress, TrainSpec, read_curve, run_ablation, train_cell, write_ablation,
};
use pursuit_learn::mappo::{MappoConfig, Sampling};

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pursuit-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// MAPPO small enough to train in a fraction of a second.
fn tiny_mappo() -> MappoConfig {
    MappoConfig {
        envs: 4,
        steps_per_update: 128,
        epochs: 2,
        minibatch: 64,
        total_steps: 256,
        actor_hidden: vec![16],
        critic_hidden: vec![16],
        fly_encoder: 8,
        ..MappoConfig::default()
    }
}

/// DQN small enough to train in a fraction of a second.
fn tiny_dqn() -> pursuit_learn::dqn::DqnConfig {
    pursuit_learn::dqn::DqnConfig {
        envs: 4,
        total_steps: 512,
        steps_per_point: 256,
        learning_starts: 128,
        batch_size: 32,
        buffer_size: 1000,
        train_every: 4,
        target_update: 128,
        hidden: vec![16],
        fly_encoder: 8,
        ..pursuit_learn::dqn::DqnConfig::default()
    }
}

fn small_rules() -> RulesFile {
    RulesFile {
        preset: Some(Preset::Paper),
        width: Some(5),
        height: Some(5),
        max_steps: Some(60),
        ..RulesFile::default()
    }
}

/// A grid of `methods` on the small rules with the tiny learners, trained
/// with `layout` into `dir`, its reference the first learned method.
fn learned_grid(
    dir: &std::path::Path,
    spiders: Vec<usize>,
    flies: Vec<usize>,
    methods: &[&str],
    layout: pursuit_experiments::Layout,
) -> pursuit_experiments::ExperimentConfig {
    pursuit_experiments::ExperimentConfig {
        rules: small_rules(),
        spiders,
        flies,
        methods: methods.iter().map(|m| m.to_string()).collect(),
        reference: if methods.contains(&"closest") {
            "closest".into()
        } else {
            "mappo".into()
        },
        episodes: 10,
        out: dir.to_path_buf(),
        params: pursuit_experiments::MethodParams {
            mappo: tiny_mappo(),
            dqn: tiny_dqn(),
            ..Default::default()
        },
        training: pursuit_experiments::TrainingConfig {
            layout,
            seeds: vec![1],
            ..Default::default()
        },
        ..Default::default()
    }
}

fn lengths(results: &pursuit_experiments::RunResults) -> Vec<f64> {
    results.cells.iter().map(|c| c.result.mean_length).collect()
}

/// `config` evaluated with its models loaded from the run folder `dir`
/// (`--models`) instead of trained.
fn run_with_models_from(
    config: pursuit_experiments::ExperimentConfig,
    dir: &std::path::Path,
) -> pursuit_experiments::RunResults {
    let mut loaded = pursuit_experiments::ExperimentConfig {
        training: pursuit_experiments::TrainingConfig {
            models: Some(dir.to_path_buf()),
            ..config.training.clone()
        },
        ..config
    }
    .validate()
    .unwrap();
    let trained =
        pursuit_experiments::train_learned(&mut loaded, &Count(Default::default())).unwrap();
    assert!(trained.is_empty(), "loaded, not trained");
    pursuit_experiments::run(&loaded, &pursuit_experiments::Silent).unwrap()
}

#[test]
fn a_training_folder_is_reused_and_serves_only_its_shape() {
    let dir = temp("train");
    let scenario = Scenario::new(small_rules().resolve(), 2, 2).unwrap();
    let spec = TrainSpec {
        learner: LearnerConfig::Mappo(tiny_mappo().check().unwrap()),
        scenario,
        seed: 3,
    };
    let mut points = 0;
    let first = train_cell(&dir, &spec, &mut |_| points += 1).unwrap();
    assert!(!first.reused);
    assert_eq!(points, first.curve.len());
    let again = train_cell(&dir, &spec, &mut |_| panic!("trained again")).unwrap();
    assert!(again.reused);
    let strip = |c: &[pursuit_learn::CurvePoint]| -> Vec<_> {
        c.iter().map(|p| p.without_timing()).collect()
    };
    assert_eq!(strip(&again.curve), strip(&first.curve));
    assert_eq!(read_curve(&dir.join("curve.csv")).unwrap(), again.curve);
    // The folder says which SIMD level Burn's kernels ran at; a folder
    // trained under another (edited in here) or before the record is
    // still reused, and says so.
    let here = pursuit_learn::kernels();
    assert_eq!(first.kernels.as_deref(), Some(here.as_str()));
    assert_eq!(again.kernels, first.kernels);
    let timing_path = dir.join("timing.json");
    let timing = std::fs::read_to_string(&timing_path).unwrap();
    let recorded = format!("\"kernels\": \"{here}\"");
    assert!(timing.contains(&recorded), "{timing}");
    std::fs::write(
        &timing_path,
        timing.replace(&recorded, "\"kernels\": \"elsewhere V9\""),
    )
    .unwrap();
    let elsewhere = train_cell(&dir, &spec, &mut |_| panic!("trained again")).unwrap();
    assert!(elsewhere.reused);
    assert_eq!(elsewhere.kernels.as_deref(), Some("elsewhere V9"));
    // The training's thread CPU time is recorded and read back: on Unix it
    // is there, positive and no more than the wall time (tolerance 10 ms:
    // the two clocks are read a few instructions apart), since a training
    // runs on one thread.
    #[cfg(unix)]
    {
        let cpu = first.cpu_seconds.expect("Unix has a thread CPU clock");
        assert!(
            cpu > 0.0 && cpu <= first.wall_seconds + 0.01,
            "{cpu} s of CPU in {} s",
            first.wall_seconds
        );
        assert_eq!(again.cpu_seconds, first.cpu_seconds);
    }
    let mut older: serde_json::Value = serde_json::from_str(&timing).unwrap();
    older.as_object_mut().unwrap().remove("kernels");
    older.as_object_mut().unwrap().remove("cpu_seconds");
    std::fs::write(&timing_path, older.to_string()).unwrap();
    let older = train_cell(&dir, &spec, &mut |_| panic!("trained again")).unwrap();
    assert_eq!((older.reused, older.kernels), (true, None));
    assert_eq!(older.cpu_seconds, None);
    // Another seed is another training: the folder is trained over.
    let other = TrainSpec { seed: 4, ..spec };
    assert!(!train_cell(&dir, &other, &mut |_| {}).unwrap().reused);

    // The training folder (above model/) is enough to find the model.
    let method = LearnedMethod::load(
        "mappo",
        Learner::Mappo,
        std::slice::from_ref(&dir),
        Sampling::Greedy,
    )
    .unwrap();
    assert!(method.policy(&scenario).is_ok());
    let fewer = Scenario::new(small_rules().resolve(), 2, 1).unwrap();
    assert!(
        method.policy(&fewer).is_ok(),
        "fewer flies fit the fly slots"
    );
    let more_spiders = Scenario::new(small_rules().resolve(), 3, 2).unwrap();
    match method.policy(&more_spiders) {
        Err(MethodError::Unsupported { why, .. }) => assert!(why.contains("3"), "{why}"),
        other => panic!("expected Unsupported, got {:?}", other.map(|_| ())),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_model_paths_are_errors_naming_the_path() {
    let dir = temp("no-model");
    let err = LearnedMethod::load(
        "mappo",
        Learner::Mappo,
        std::slice::from_ref(&dir),
        Sampling::Greedy,
    )
    .err()
    .expect("no model there");
    assert!(err.to_string().contains("does not exist"), "{err}");
    std::fs::create_dir_all(&dir).unwrap();
    let err = LearnedMethod::load(
        "mappo",
        Learner::Mappo,
        std::slice::from_ref(&dir),
        Sampling::Greedy,
    )
    .err()
    .expect("an empty folder");
    assert!(err.to_string().contains("no model folder"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

struct Count(std::sync::atomic::AtomicUsize);

impl Progress for Count {}

impl TrainProgress for Count {
    fn point(&self, _: usize, _: &pursuit_learn::CurvePoint) {
        self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
}

#[test]
fn the_ablation_writes_table_one_and_figure_three_and_resumes() {
    let dir = temp("ablation");
    let config = AblationConfig {
        rules: small_rules(),
        spiders: 2,
        flies: 2,
        episodes: 20,
        out: dir.clone(),
        mappo: tiny_mappo(),
        seeds: vec![1, 2],
        ..AblationConfig::default()
    };
    let ablation = config.validate().unwrap();
    let progress = Count(Default::default());
    let results = run_ablation(&ablation, &progress).unwrap();
    assert_eq!(
        progress.0.load(std::sync::atomic::Ordering::Relaxed),
        3 * 2 * 2,
        "two updates per variant and seed"
    );
    let methods: Vec<_> = results
        .evaluation
        .cells
        .iter()
        .map(|c| c.result.method.as_str())
        .collect();
    assert_eq!(
        methods,
        [
            "mappo",
            "mappo",
            "mappo-closest",
            "mappo-closest",
            "mappo-baseline",
            "mappo-baseline",
            "closest"
        ]
    );
    let seeds: Vec<_> = results.evaluation.cells.iter().map(|c| c.seed).collect();
    assert_eq!(seeds[..2], [Some(1), Some(2)]);
    assert_eq!(seeds[6], None);
    let files = write_ablation(&dir, &ablation, &results, 1.0).unwrap();
    for file in &files {
        assert!(
            std::fs::metadata(dir.join(file)).unwrap().len() > 0,
            "{file:?}"
        );
    }
    for name in [
        "fig3_reward.png",
        "fig3_length.svg",
        "curve_mappo-baseline_seed-2.csv",
    ] {
        assert!(files.iter().any(|f| f.to_str() == Some(name)), "{name}");
    }
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("## Table I"));
    assert!(report.contains("| mappo-closest |"));
    // The ordering is decided by seed-level intervals, and says so.
    assert!(
        report.contains("Ordering by mean episode length"),
        "{report}"
    );
    assert!(report.contains("interval over training seeds"), "{report}");
    let saved =
        AblationConfig::from_toml(&std::fs::read_to_string(dir.join("config.toml")).unwrap())
            .unwrap();
    assert_eq!(saved.rules.resolve(), config.rules.resolve());

    // A second run finds every variant trained and gives the same table.
    let again = run_ablation(&ablation, &Count(Default::default())).unwrap();
    assert!(again.trainings.iter().all(|t| t.trained.reused));
    let table = |r: &pursuit_experiments::AblationResults| -> Vec<_> {
        r.evaluation
            .cells
            .iter()
            .map(|c| c.result.clone())
            .map(|mut c| {
                c.planning_ms = 0.0;
                c
            })
            .collect()
    };
    assert_eq!(table(&again), table(&results));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_ablation_configurations_name_the_key() {
    let error = |text: &str| match AblationConfig::from_toml(text).and_then(|c| c.validate()) {
        Ok(_) => panic!("{text:?} was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(error("variant = []").contains("variant"));
    assert!(error("variants = []").contains("`variants`"));
    assert!(error("variants = [\"closest\", \"closest\"]").contains("twice"));
    assert!(error("baselines = [\"greedy\"]").contains("greedy"));
    assert!(error("flies = 0").contains("`flies`"));
    assert!(error("[mappo]\nclip = -1.0").contains("clip"));
    assert!(error("[mappo]\nclipp = 1.0").contains("clipp"));
}

#[test]
fn the_grid_trains_learned_methods_per_cell_and_resumes() {
    let dir = temp("grid");
    let config = learned_grid(
        &dir,
        vec![1, 2],
        vec![1],
        &["closest", "mappo"],
        pursuit_experiments::Layout::PerCell,
    );
    let mut experiment = config.validate().unwrap();
    let Err(err) = pursuit_experiments::run(&experiment, &pursuit_experiments::Silent) else {
        panic!("mappo has no models yet");
    };
    assert!(err.to_string().contains("not trained yet"), "{err}");
    let trainings =
        pursuit_experiments::train_learned(&mut experiment, &Count(Default::default())).unwrap();
    assert_eq!(trainings.len(), 2);
    assert!(
        dir.join("models/mappo/seed-1/2x1/model/model.toml")
            .is_file()
    );
    let results = pursuit_experiments::run(&experiment, &pursuit_experiments::Silent).unwrap();
    assert_eq!(results.cells.len(), 4);

    let mut again = config.validate().unwrap();
    let trainings =
        pursuit_experiments::train_learned(&mut again, &Count(Default::default())).unwrap();
    assert!(trainings.iter().all(|t| t.trained.reused));
    // Loading from the run folder instead of training serves the same cells.
    assert_eq!(
        lengths(&run_with_models_from(config.clone(), &dir)),
        lengths(&results)
    );
    // `checkpoint = "last"` serves every training's `last/` model, trained or loaded.
    let last = pursuit_experiments::ExperimentConfig {
        methods: vec!["mappo".into()],
        reference: "mappo".into(),
        training: pursuit_experiments::TrainingConfig {
            checkpoint: pursuit_experiments::Checkpoint::Last,
            ..config.training.clone()
        },
        ..config.clone()
    };
    let mut reused = last.validate().unwrap();
    pursuit_experiments::train_learned(&mut reused, &Count(Default::default())).unwrap();
    let from_run =
        lengths(&pursuit_experiments::run(&reused, &pursuit_experiments::Silent).unwrap());
    let direct = pursuit_experiments::ExperimentConfig {
        training: pursuit_experiments::TrainingConfig {
            models: Some(dir.join("models/mappo/seed-1/2x1/last")),
            ..last.training.clone()
        },
        spiders: vec![2],
        ..last.clone()
    };
    let mut direct = direct.validate().unwrap();
    pursuit_experiments::train_learned(&mut direct, &Count(Default::default())).unwrap();
    let direct = lengths(&pursuit_experiments::run(&direct, &pursuit_experiments::Silent).unwrap());
    assert_eq!(from_run[1..], direct[..], "2 × 1 played by its last model");
    assert_eq!(lengths(&run_with_models_from(last, &dir)), from_run);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn per_spider_count_trains_one_model_per_spider_count_for_every_fly_count() {
    let dir = temp("per-n");
    let config = learned_grid(
        &dir,
        vec![1, 2],
        vec![1, 2, 3],
        &["mappo", "dqn"],
        pursuit_experiments::Layout::PerSpiderCount,
    );
    let mut experiment = config.validate().unwrap();
    let trainings =
        pursuit_experiments::train_learned(&mut experiment, &Count(Default::default())).unwrap();
    let shapes: Vec<_> = trainings
        .iter()
        .map(|t| (t.scenario.spiders(), t.fly_mix.clone()))
        .collect();
    let mix = vec![1, 2, 3];
    assert_eq!(
        shapes,
        [
            (1, mix.clone()),
            (2, mix.clone()),
            (1, mix.clone()),
            (2, mix)
        ]
    );
    assert!(
        dir.join("models/mappo/seed-1/2x1-3/model/model.toml")
            .is_file()
    );
    assert!(
        dir.join("models/dqn/seed-1/1x1-3/model/model.toml")
            .is_file()
    );
    let results = pursuit_experiments::run(&experiment, &pursuit_experiments::Silent).unwrap();
    assert_eq!(results.cells.len(), 12);
    // With two of the paper's methods the run folder draws them alone too.
    let files = pursuit_experiments::write_run(&dir, &experiment, &results, 0.0).unwrap();
    for name in ["fig2_paper.png", "fig2_paper.svg", "fig2_length.png"] {
        assert!(files.written.iter().any(|f| f.ends_with(name)), "{name}");
    }
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("(fig2_paper.png)"), "{report}");
    let json: pursuit_experiments::ResultsFile =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let recorded: Vec<_> = json
        .trainings
        .iter()
        .map(|t| (t.method.as_str(), t.spiders, t.flies.clone(), t.reused))
        .collect();
    assert_eq!(
        recorded,
        [
            ("mappo", 1, vec![1, 2, 3], false),
            ("mappo", 2, vec![1, 2, 3], false),
            ("dqn", 1, vec![1, 2, 3], false),
            ("dqn", 2, vec![1, 2, 3], false)
        ]
    );
    assert!(json.trainings.iter().all(|t| t.steps > 0));
    // A run folder serves `--models`: each learner finds its own models.
    assert_eq!(
        lengths(&run_with_models_from(config, &dir)),
        lengths(&results)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn one_model_trains_one_set_model_for_the_whole_grid_and_serves_every_cell() {
    let dir = temp("one-model");
    let mut config = learned_grid(
        &dir,
        vec![1, 2],
        vec![1, 3],
        &["closest", "mappo", "dqn"],
        pursuit_experiments::Layout::OneModel,
    );
    // A slots configuration cannot serve two spider counts: refused, named.
    let err = config
        .validate()
        .err()
        .expect("slots under one-model")
        .to_string();
    assert!(
        err.contains("params.mappo") && err.contains("architecture"),
        "{err}"
    );
    config.params.mappo.architecture = pursuit_learn::mappo::Architecture::Set;
    let mut experiment = config.validate().unwrap();
    let trainings =
        pursuit_experiments::train_learned(&mut experiment, &Count(Default::default())).unwrap();
    // MAPPO: one model for both spider counts; DQN: one per spider count.
    let shapes: Vec<_> = trainings
        .iter()
        .map(|t| {
            (
                t.method.as_str(),
                t.spider_mix.clone(),
                t.scenario.spiders(),
            )
        })
        .collect();
    assert_eq!(
        shapes,
        [
            ("mappo", vec![1, 2], 2),
            ("dqn", vec![], 1),
            ("dqn", vec![], 2)
        ]
    );
    assert!(
        dir.join("models/mappo/seed-1/1-2x1-3/model/model.toml")
            .is_file()
    );
    let results = pursuit_experiments::run(&experiment, &pursuit_experiments::Silent).unwrap();
    assert_eq!(results.cells.len(), 12);
    let files = pursuit_experiments::write_run(&dir, &experiment, &results, 0.0).unwrap();
    assert!(!files.written.is_empty());
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("| mappo | 1 | 1–2×1–3 |"), "{report}");
    // Nothing was reused, so nothing is said of reused trainings.
    assert!(report.contains("summed over trainings: "), "{report}");
    assert!(!report.contains("reused trainings"), "{report}");
    // Run again: every training is reused, and the report says what they took.
    let mut again = config.validate().unwrap();
    let reused =
        pursuit_experiments::train_learned(&mut again, &Count(Default::default())).unwrap();
    assert!(reused.iter().all(|t| t.trained.reused));
    let results_again = pursuit_experiments::run(&again, &pursuit_experiments::Silent).unwrap();
    pursuit_experiments::write_run(&dir, &again, &results_again, 0.0).unwrap();
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        report.contains("summed over trainings: 0 s (the reused trainings took"),
        "{report}"
    );
    // Served from the run folder instead of trained: the same cells.
    assert_eq!(
        lengths(&run_with_models_from(config, &dir)),
        lengths(&results)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn trainings_do_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let dir = temp(&format!("threads-{threads}"));
        let config = pursuit_experiments::ExperimentConfig {
            threads,
            ..learned_grid(
                &dir,
                vec![1, 2],
                vec![1, 2],
                &["mappo", "dqn"],
                pursuit_experiments::Layout::PerCell,
            )
        };
        let mut experiment = config.validate().unwrap();
        let trainings =
            pursuit_experiments::train_learned(&mut experiment, &Count(Default::default()))
                .unwrap();
        let curves: Vec<Vec<_>> = trainings
            .iter()
            .map(|t| t.trained.curve.iter().map(|p| p.without_timing()).collect())
            .collect();
        let results = pursuit_experiments::run(&experiment, &pursuit_experiments::Silent).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        (curves, lengths(&results))
    };
    assert_eq!(run(1), run(3));
}

#[test]
fn training_seeds_are_runs_of_their_own_with_seed_level_statistics() {
    let dir = temp("seeds");
    let config = pursuit_experiments::ExperimentConfig {
        training: pursuit_experiments::TrainingConfig {
            layout: pursuit_experiments::Layout::PerCell,
            seeds: vec![4, 9],
            ..Default::default()
        },
        ..learned_grid(
            &dir,
            vec![1],
            vec![1, 2],
            &["random", "closest", "mappo"],
            pursuit_experiments::Layout::PerCell,
        )
    };
    let mut experiment = config.validate().unwrap();
    let trainings =
        pursuit_experiments::train_learned(&mut experiment, &Count(Default::default())).unwrap();
    let trained: Vec<_> = trainings
        .iter()
        .map(|t| (t.seed, t.scenario.flies()))
        .collect();
    assert_eq!(trained, [(4, 1), (4, 2), (9, 1), (9, 2)]);
    assert!(
        dir.join("models/mappo/seed-9/1x2/model/model.toml")
            .is_file()
    );
    let results = pursuit_experiments::run(&experiment, &pursuit_experiments::Silent).unwrap();
    // One row per (method, cell, training seed); planners have no training seed.
    let rows: Vec<_> = results
        .cells
        .iter()
        .map(|c| {
            (
                c.result.method.as_str(),
                c.result.flies,
                c.result.training_seed,
            )
        })
        .collect();
    assert_eq!(
        rows,
        [
            ("random", 1, None),
            ("random", 2, None),
            ("closest", 1, None),
            ("closest", 2, None),
            ("mappo", 1, Some(4)),
            ("mappo", 2, Some(4)),
            ("mappo", 1, Some(9)),
            ("mappo", 2, Some(9)),
        ]
    );
    let files = pursuit_experiments::write_run(&dir, &experiment, &results, 0.0).unwrap();
    let json: pursuit_experiments::ResultsFile =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let summary = json
        .summaries
        .iter()
        .find(|s| s.method == "mappo" && s.flies == 2)
        .unwrap();
    assert_eq!(summary.seeds, [Some(4), Some(9)]);
    let per_seed: Vec<f64> = results
        .runs("mappo", 1, 2)
        .map(|c| c.result.mean_length)
        .collect();
    assert_eq!(summary.length.per_seed, per_seed);
    assert_eq!(
        summary.length.mean.estimate,
        (per_seed[0] + per_seed[1]) / 2.0
    );
    // A bootstrap over two seeds' means lies between them.
    let (lo, hi) = (per_seed[0].min(per_seed[1]), per_seed[0].max(per_seed[1]));
    assert!(summary.length.mean.low >= lo && summary.length.mean.high <= hi);
    let vs_closest = json
        .paired
        .iter()
        .find(|d| d.method == "mappo" && d.reference == "closest" && d.flies == 1)
        .unwrap();
    assert_eq!(vs_closest.test, pursuit_experiments::Test::SeedsAgainstRun);
    assert!(vs_closest.seed_interval.is_some());
    let aggregates = json.aggregates.as_ref().unwrap();
    assert!(
        !aggregates.iqm.is_empty(),
        "random is in the run: scores and an IQM"
    );
    assert!(
        aggregates.improvement.is_empty(),
        "no pair of the claims ran"
    );
    assert!(files.written.iter().any(|f| f.ends_with("profile.png")));
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("## Training seeds"), "{report}");
    assert!(report.contains("| seed 4 | seed 9 |"), "{report}");
    assert!(report.contains("IQM"), "{report}");
    // The marl-eval export holds every episode of every run.
    let export: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join(pursuit_experiments::MARL_EVAL_FILE)).unwrap(),
    )
    .unwrap();
    let task = &export["spiders-and-flies"]["custom_1x2"];
    assert_eq!(
        task["mappo"]["seed_9"]["absolute_metrics"]["episode_length"]
            .as_array()
            .unwrap()
            .len(),
        10
    );
    assert!(task["closest"]["planner"]["absolute_metrics"]["return"].is_array());
    // Loading the run folder's models finds each seed's, in order.
    assert_eq!(
        lengths(&run_with_models_from(config, &dir)),
        lengths(&results)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_training_folder_keeps_the_best_and_the_last_model_under_its_versions() {
    let dir = temp("best-last");
    let scenario = Scenario::new(small_rules().resolve(), 1, 1).unwrap();
    let config = MappoConfig {
        total_steps: 2048,
        ..tiny_mappo()
    };
    let spec = TrainSpec {
        learner: LearnerConfig::Mappo(config.check().unwrap()),
        scenario,
        seed: 5,
    };
    let first = train_cell(&dir, &spec, &mut |_| {}).unwrap();
    for folder in ["model", "last"] {
        assert!(dir.join(folder).join("model.toml").is_file(), "{folder}");
    }
    let best_reward = first
        .curve
        .iter()
        .filter_map(|p| p.mean_reward)
        .fold(f32::NEG_INFINITY, f32::max);
    let at_best = first.curve.iter().find(|p| p.steps == first.best_step);
    assert_eq!(at_best.and_then(|p| p.mean_reward), Some(best_reward));
    let again = train_cell(&dir, &spec, &mut |_| panic!("trained again")).unwrap();
    assert_eq!(again.best_step, first.best_step);
    assert_eq!(
        pursuit_experiments::model_folders(&dir, Learner::Mappo).unwrap(),
        [dir.join("model")],
        "a training folder serves its best model only"
    );
    // Other capture rules are served only when asked for.
    let contact = RulesFile {
        preset: Some(Preset::Contact),
        ..small_rules()
    };
    let contact = Scenario::new(contact.resolve(), 1, 1).unwrap();
    let load = || {
        LearnedMethod::load(
            "mappo",
            Learner::Mappo,
            std::slice::from_ref(&dir),
            Sampling::Greedy,
        )
        .unwrap()
    };
    let refused = load().policy(&contact).err().expect("other rules refused");
    assert!(
        refused.to_string().contains("capture_on_fly_landing"),
        "{refused}"
    );
    let allowed = load().with_other_rules(pursuit_learn::OtherRules::Allow);
    assert!(allowed.policy(&contact).is_ok());

    // The reuse key holds the code's semantic versions.
    let train_toml = dir.join("train.toml");
    let text = std::fs::read_to_string(&train_toml).unwrap();
    let learn = format!("learn = {}", pursuit_learn::Versions::CURRENT.learn);
    assert!(
        text.contains("[versions]") && text.contains(&learn),
        "{text}"
    );
    std::fs::write(&train_toml, text.replace(&learn, "learn = 0")).unwrap();
    assert!(!train_cell(&dir, &spec, &mut |_| {}).unwrap().reused);

    // A header-only curve is an error naming the file, not a panic.
    let curve = dir.join("curve.csv");
    let header = std::fs::read_to_string(&curve).unwrap();
    let header = header.lines().next().unwrap().to_owned();
    std::fs::write(&curve, format!("{header}\n")).unwrap();
    let error = read_curve(&curve).unwrap_err().to_string();
    assert!(
        error.contains("curve.csv") && error.contains("no rows"),
        "{error}"
    );
    // A folder that does not read back is trained again: a rerun repairs it.
    let repaired = train_cell(&dir, &spec, &mut |_| {}).unwrap();
    assert!(!repaired.reused);
    assert_eq!(read_curve(&curve).unwrap().len(), repaired.curve.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn evaluating_each_training_as_it_ends_gives_what_training_then_running_gives() {
    use pursuit_experiments::Layout;
    // Every layout, two seeds, both learners and a planner: `train_and_run`
    // evaluates each training's cells on the worker that trained it, with
    // the model its layout says serves them; `train_learned` then `run`
    // evaluates every cell with all of a seed's models. Same cells, in the
    // same order, with the same episodes.
    for layout in [Layout::PerCell, Layout::PerSpiderCount, Layout::OneModel] {
        let dir = temp(&format!("early-{layout:?}"));
        let mut config = learned_grid(
            &dir,
            vec![1, 2],
            vec![1, 3],
            &["closest", "mappo", "dqn"],
            layout,
        );
        config.training.seeds = vec![1, 2];
        if layout == Layout::OneModel {
            config.params.mappo.architecture = pursuit_learn::mappo::Architecture::Set;
        }
        let mut early = config.validate().unwrap();
        let early = pursuit_experiments::train_and_run(
            &mut early,
            &Count(Default::default()),
            &pursuit_experiments::Silent,
        )
        .unwrap();
        let mut after = config.validate().unwrap();
        let trainings =
            pursuit_experiments::train_learned(&mut after, &Count(Default::default())).unwrap();
        assert!(trainings.iter().all(|t| t.trained.reused), "{layout:?}");
        let after = pursuit_experiments::run(&after, &pursuit_experiments::Silent).unwrap();
        let key = |results: &pursuit_experiments::RunResults| {
            results
                .cells
                .iter()
                .map(|c| {
                    let lengths: Vec<u32> = c.episodes.iter().map(|e| e.length).collect();
                    (
                        c.method,
                        c.seed,
                        c.scenario,
                        c.result.method.clone(),
                        lengths,
                    )
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(early.cells.len(), 4 * (1 + 2 * 2), "{layout:?}");
        assert_eq!(key(&early), key(&after), "{layout:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// What happened, in order: `"trained"` as a training finishes, the
/// method's name as one of its cells does.
#[derive(Default)]
struct Events(std::sync::Mutex<Vec<String>>);

impl Progress for Events {
    fn cell_done(&self, result: &pursuit_experiments::CellResult) {
        self.0.lock().unwrap().push(result.method.clone());
    }
}

impl TrainProgress for Events {
    fn trained(&self, _: usize, _: &pursuit_experiments::Trained) {
        self.0.lock().unwrap().push("trained".into());
    }
}

#[test]
fn planners_wait_for_a_free_worker_instead_of_running_beside_the_trainings() {
    // With one worker, the planners' cells are evaluated only once every
    // training is done: beside the trainings, on threads of their own, they
    // would share the trainings' cores and time their planning on a
    // shared core (the closest cells here take far less than a training).
    let dir = temp("backfill");
    let mut config = learned_grid(
        &dir,
        vec![1, 2],
        vec![1, 3],
        &["closest", "mappo", "dqn"],
        pursuit_experiments::Layout::PerSpiderCount,
    );
    config.threads = 1;
    let mut experiment = config.validate().unwrap();
    let events = Events::default();
    let results = pursuit_experiments::train_and_run(&mut experiment, &events, &events).unwrap();
    let events = events.0.into_inner().unwrap();
    let last_training = events.iter().rposition(|e| e == "trained").unwrap();
    let first_planner = events.iter().position(|e| e == "closest").unwrap();
    assert_eq!(events.iter().filter(|e| *e == "trained").count(), 4);
    assert_eq!(events.iter().filter(|e| *e == "closest").count(), 4);
    assert!(first_planner > last_training, "{events:?}");
    assert_eq!(results.cells.len(), 4 * (1 + 2));
    std::fs::remove_dir_all(&dir).unwrap();
}
