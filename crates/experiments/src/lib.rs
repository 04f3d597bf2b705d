//! Evaluation and experiments for the Spiders-and-Flies benchmark: methods
//! by name, Monte-Carlo evaluation on paired initial states, the metrics of
//! SPEC section 7 with their confidence intervals, and the run folder with
//! its tables, report and figures.
//!
//! A key design decision of this crate is pairing: every method evaluated
//! with the same seed meets the same initial states ([`episode_seed`]), and
//! each episode runs on its own generators, so comparisons can be made
//! episode by episode and results never depend on the thread count. The crate
//! prints nothing and parses no command line; `xtask` does both.

mod ablation;
mod bootstrap;
mod compare;
mod config;
mod cpu_time;
mod eval;
mod figures;
mod learned;
mod learners;
mod limits;
mod lock;
mod markdown;
mod marl_eval;
mod method;
mod output;
mod report;
mod runner;
mod seeds;
mod stats;
mod training;
mod units;
mod versus;

pub use ablation::{
    Ablation, AblationConfig, AblationError, AblationProgress, AblationResults, VariantTraining,
    ablation_jobs, run_ablation, variant_name, write_ablation,
};
pub use bootstrap::{Bootstrap, Interval, iqm, probability_lower, share_above};
pub use compare::{TIMING_KEYS, run_differences};
pub use config::{
    ConfigError, Experiment, ExperimentConfig, MethodRun, OptimumConfig, unstated_keys,
};
pub use cpu_time::{process_cpu_seconds, thread_cpu_seconds};
pub use eval::{
    CellResult, EpisodeResult, EvalPlan, StepView, Summary, episode_rngs, episode_seed, evaluate,
    evaluate_cells, run_episode, run_episode_observed,
};
pub use learned::{
    Checkpoint, LearnedMethod, LearnedModel, Learner, model_folders, model_folders_at,
};
pub use learners::{
    CellTraining, LEARNED, Layout, LearnersError, TrainingConfig, TrainingJob, cell_dir, seed_dir,
    train_learned, training_jobs,
};
pub use limits::{MAX_EPISODES, MAX_THREADS, MIN_EPISODES, check_episodes, check_threads};
pub use lock::{
    FolderLock, INCOMPLETE_FILE, LOCK_FILE, LockError, is_partial, lock_folder, mark_complete,
    mark_incomplete, remove_partial,
};
pub use markdown::markdown;
pub use marl_eval::{ENV as MARL_EVAL_ENV, export as marl_eval_export};
pub use method::{BUILTIN, Method, MethodError, MethodParams, builtin, method_by_name};
pub use output::{MARL_EVAL_FILE, OutputError, RunFiles, write_run};
pub use report::{
    Analysis, Gap, ResultsFile, TrainingRecord, analyse, csv, gaps, new_trainings_cpu_seconds,
    training_records,
};
pub use runner::{
    CellOutcome, Optimum, Progress, RunResults, Silent, method_names, rules_label, run,
    train_and_run,
};
pub use seeds::{
    ALPHA, Aggregates, Improvement, PAIRS, PairedDiff, Scores, SeedStat, SeedSummary, Tally, Test,
    aggregates, cells_of, normalised_scores, paired_lengths, seed_summaries, summary_of, tally,
    thresholds,
};
pub use stats::{Estimate, Z95, holm, normal_p, one_sample_p, welch_p};
pub use training::{
    CURVE_FILE, LAST_DIR, LearnerConfig, MODEL_DIR, TRAIN_FILE, TrainError, TrainProgress,
    TrainSpec, Trained, read_curve, train_cell, write_curve,
};
pub use units::{
    DONE_FILE, MAX_SHARDS, OUTCOME_FILE, Plan, Shard, ShardReport, UNITS_DIR, Unit, UnitKind,
    UnitProgress, UnitState, UnitsError, collect_units, prepare_folder, run_units, unit_dir,
    unit_seconds,
};
pub use versus::{
    CellVersus, MethodLengths, VersusError, compare_runs, markdown as versus_markdown, read_lengths,
};
