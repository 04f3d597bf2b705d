//! `cargo xtask`: the command line of the pursuit workspace. Only this crate
//! prints, parses command lines or uses `anyhow`; the library crates return
//! typed errors and data.

mod cli;
mod eval;
mod exact;
mod experiments;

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
    /// Solve a small scenario exactly (value iteration) and evaluate
    /// heuristics exactly.
    Exact(exact::ExactArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Eval(args) => eval::run(&args),
        Command::Experiments(args) => experiments::run_command(&args),
        Command::Exact(args) => exact::run(&args),
    }
}
