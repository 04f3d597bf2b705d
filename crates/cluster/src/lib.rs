//! Cluster front ends for an experiment grid run in work units
//! (`pursuit_experiments::Plan`): the trainings dealt to the tasks of one
//! job array (or the indices of one Indexed Job), the evaluations and optima
//! to a second one that runs after it, then one merge.
//!
//! Every worker is the same program with a shard: `xtask experiments
//! --config CONFIG --out RUN --shard I/N --units KINDS --threads C`, where
//! `I` comes from the scheduler (`SLURM_ARRAY_TASK_ID`,
//! `JOB_COMPLETION_INDEX`). The units' done markers in the shared run folder
//! make every task idempotent, so a scheduler's retry, a pre-empted task's
//! requeue or a rerun of the whole array redoes only what is not done.
//!
//! The crate writes text ([`slurm`]: batch scripts; [`k8s`]: manifests as
//! JSON); it submits nothing, runs no command and prints nothing.

pub mod k8s;
pub mod slurm;

use std::path::PathBuf;

use thiserror::Error;

/// The two phases of a run in units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The trainings of the learned methods.
    Train,
    /// The evaluations and the exact optima (after the trainings).
    Evaluate,
}

impl Phase {
    /// Both phases, in the order they run.
    pub const ALL: [Phase; 2] = [Phase::Train, Phase::Evaluate];

    /// `train` or `eval`: the phase's name in job and file names.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Train => "train",
            Phase::Evaluate => "eval",
        }
    }

    /// The `--units` argument of the phase's workers.
    pub fn units(self) -> &'static str {
        match self {
            Phase::Train => "train",
            Phase::Evaluate => "eval,exact",
        }
    }
}

/// A plan's size, as a cluster front end needs it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Grid {
    /// Training units.
    pub trainings: usize,
    /// Evaluation and optimum units.
    pub evaluations: usize,
}

impl Grid {
    /// The units of `phase`.
    pub fn units(&self, phase: Phase) -> usize {
        match phase {
            Phase::Train => self.trainings,
            Phase::Evaluate => self.evaluations,
        }
    }

    /// The shards of `phase` when at most `shards` are wanted: no more than
    /// it has units (an empty shard would be a task with nothing to do), and
    /// none for a phase without units.
    pub fn shards(&self, phase: Phase, shards: usize) -> usize {
        self.units(phase).min(shards)
    }
}

/// How every worker is started.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Worker {
    /// The `xtask` program, as the worker's machine sees it.
    pub program: PathBuf,
    /// The configuration file, as the worker's machine sees it.
    pub config: PathBuf,
    /// The shared run folder, as the worker's machine sees it.
    pub run_dir: PathBuf,
    /// Worker threads of each task (its allocated cores).
    pub threads: usize,
}

impl Worker {
    /// The arguments after the program of a worker of `phase` that runs
    /// shard `index` (a scheduler's variable, written the way the caller's
    /// shell or manifest expands it) of `shards`, with `extra` appended.
    pub fn args(&self, phase: Phase, index: &str, shards: usize, extra: &[String]) -> Vec<String> {
        let mut args = vec![
            "experiments".to_owned(),
            "--config".to_owned(),
            self.config.display().to_string(),
            "--out".to_owned(),
            self.run_dir.display().to_string(),
            "--shard".to_owned(),
            format!("{index}/{shards}"),
            "--units".to_owned(),
            phase.units().to_owned(),
            "--threads".to_owned(),
            self.threads.to_string(),
        ];
        args.extend_from_slice(extra);
        args
    }

    /// The arguments of the merge after both phases.
    pub fn merge_args(&self, extra: &[String]) -> Vec<String> {
        let mut args = vec!["merge".to_owned(), self.run_dir.display().to_string()];
        args.extend_from_slice(extra);
        args
    }
}

/// Why a cluster's files could not be written.
#[derive(Debug, Error)]
pub enum ClusterError {
    /// A count that must be positive is zero.
    #[error("{what} must be at least 1")]
    Zero {
        /// What it counts.
        what: &'static str,
    },
    /// A name the scheduler would refuse.
    #[error("{what} {value:?} {why}")]
    Name {
        /// Which name.
        what: &'static str,
        /// The name.
        value: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// A path that cannot be written into a script safely.
    #[error("path {} {why}", path.display())]
    Path {
        /// The path.
        path: PathBuf,
        /// What is wrong with it.
        why: &'static str,
    },
}
