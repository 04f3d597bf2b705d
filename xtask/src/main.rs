//! `cargo xtask`: the command line of the pursuit workspace. Only this crate
//! prints, parses command lines or uses `anyhow`; the library crates return
//! typed errors and data.

mod ablation;
mod bench_train;
mod browser;
mod cli;
mod cluster;
mod eval;
mod exact;
mod experiments;
mod fuzz;
mod generalise;
mod python;
mod replay;
mod slurm_suite;
mod test;
mod train;
mod units;
mod versus;

use clap::{Parser, Subcommand};

/// Tasks of the pursuit workspace.
#[derive(Parser)]
#[command(name = "cargo xtask", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate methods over Monte-Carlo episodes and print a summary.
    Eval(eval::EvalArgs),
    /// Evaluate every method on a grid of cells and write a run folder
    /// (results, report, figures).
    Experiments(experiments::ExperimentsArgs),
    /// Train a learner (MAPPO or DQN) on one cell and write its model and learning curve.
    Train(train::TrainArgs),
    /// Train MAPPO with each reward scheme on 4 spiders × 10 flies and write
    /// Table I and Fig. 3.
    Ablation(ablation::AblationArgs),
    /// Train the same budget on every Burn backend and print steps per second.
    BenchTrain(bench_train::BenchTrainArgs),
    /// Solve a small scenario exactly (value iteration) and evaluate
    /// heuristics exactly.
    Exact(exact::ExactArgs),
    /// Write one evaluation episode, one or more methods side by side, as a
    /// self-contained HTML player (and optionally JSON and an animated SVG).
    Replay(replay::ReplayArgs),
    /// Build a run folder's results, report and figures from the work units
    /// that `experiments --shard` wrote into it.
    Merge(units::MergeArgs),
    /// Write sbatch scripts for the work units (a job array for the
    /// trainings, one for the evaluations after it, a merge job) and, with
    /// --submit, submit them.
    Slurm(cluster::SlurmArgs),
    /// Write a Kubernetes manifest for the work units: Indexed Jobs for the
    /// trainings and the evaluations, a merge Job.
    K8s(cluster::K8sArgs),
    /// Run every test suite of the project (what CI runs).
    Test(test::TestArgs),
    /// Evaluate a learned model, with no retraining, on scenarios outside its
    /// training mix beside the planners (configs/generalise.toml).
    Generalise(generalise::GeneraliseArgs),
    /// Compare one run's method with another run's, cell by cell over
    /// training seeds (bootstrap intervals, Holm-corrected tests).
    Versus(versus::VersusArgs),
    /// Fuzz every subcommand's command line and the shipped configuration
    /// files (proptest), checking only: nothing is trained or written.
    Fuzz(fuzz::FuzzArgs),
}

/// mimalloc instead of the system allocator: Burn allocates a fresh buffer
/// for nearly every tensor operation, and glibc's malloc and free were a
/// large share of a training's time (docs/DECISIONS.md, "Training speed").
/// Allocation does not change any value computed, so results are the same
/// bits either way.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Eval(args) => eval::run(&args),
        Command::Experiments(args) => experiments::run_command(&args),
        Command::Exact(args) => exact::run(&args),
        Command::Train(args) => train::run(&args),
        Command::Ablation(args) => ablation::run(&args),
        Command::BenchTrain(args) => bench_train::run(&args),
        Command::Replay(args) => replay::run(&args),
        Command::Merge(args) => units::merge(&args),
        Command::Slurm(args) => cluster::slurm(&args),
        Command::K8s(args) => cluster::k8s(&args),
        Command::Test(args) => test::run(&args),
        Command::Fuzz(args) => fuzz::run(&args),
        Command::Versus(args) => versus::run(&args),
        Command::Generalise(args) => generalise::run(&args),
    }
}
