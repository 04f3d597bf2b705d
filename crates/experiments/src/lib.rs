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
mod config;
mod eval;
mod figures;
mod learned;
mod learners;
mod method;
mod output;
mod report;
mod runner;
mod stats;
mod training;

pub use ablation::{
    Ablation, AblationConfig, AblationError, AblationProgress, AblationResults, run_ablation,
    variant_name, write_ablation,
};
pub use config::{ConfigError, Experiment, ExperimentConfig, OptimumConfig};
pub use eval::{
    CellResult, EpisodeResult, Summary, episode_rngs, episode_seed, evaluate, run_episode,
};
pub use learned::{LearnedMethod, LearnedModel, Learner, model_folders};
pub use learners::{
    CellTraining, LEARNED, Layout, LearnersError, TrainingConfig, cell_dir, train_learned,
};
pub use method::{BUILTIN, Method, MethodError, MethodParams, builtin};
pub use output::{OutputError, RunFiles, write_run};
pub use report::{
    Gap, PairedDiff, ResultsFile, TrainingRecord, csv, gaps, markdown, paired_lengths,
    training_records,
};
pub use runner::{CellOutcome, Optimum, Progress, RunResults, Silent, rules_label, run};
pub use stats::{Estimate, Z95};
pub use training::{
    CURVE_FILE, LAST_DIR, LearnerConfig, MODEL_DIR, TRAIN_FILE, TrainError, TrainProgress,
    TrainSpec, Trained, read_curve, train_cell, write_curve,
};
