//! `cargo xtask versus`: one run's method against another run's, cell by
//! cell over training seeds (`pursuit_experiments::compare_runs`), as a
//! Markdown table on standard output or into a file.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use pursuit_experiments::{Bootstrap, compare_runs, versus_markdown};

/// Arguments of `cargo xtask versus`.
#[derive(Args)]
pub struct VersusArgs {
    /// The first side, `RUN:METHOD` (a run folder holding results.csv, and
    /// a method of it), e.g. `runs/one-model:mappo`.
    a: String,
    /// The second side, `RUN:METHOD`, e.g. `runs/paper:mappo`; it must have
    /// been evaluated on the same episodes (episodes, seed, rules).
    b: String,
    /// A planner of the first run shown beside them (e.g. rollout).
    #[arg(long)]
    planner: Option<String>,
    /// Labels of the two sides in the table (default: `a` and `b` as given).
    #[arg(long, num_args = 2, value_names = ["A", "B"])]
    names: Option<Vec<String>>,
    /// Write the table into this file (atomically) instead of printing it.
    #[arg(long)]
    out: Option<PathBuf>,
}

fn side(spec: &str, flag: &str) -> Result<(PathBuf, String)> {
    match spec.rsplit_once(':') {
        Some((run, method)) if !run.is_empty() && !method.is_empty() => {
            Ok((PathBuf::from(run), method.to_owned()))
        }
        _ => bail!("{flag} {spec:?}: expected RUN:METHOD, e.g. runs/paper:mappo"),
    }
}

/// Runs the command.
pub fn run(args: &VersusArgs) -> Result<()> {
    let (run_a, a) = side(&args.a, "A")?;
    let (run_b, b) = side(&args.b, "B")?;
    let cells = compare_runs(
        (&run_a, &a),
        (&run_b, &b),
        args.planner.as_deref(),
        &Bootstrap::default(),
    )?;
    if cells.is_empty() {
        bail!("{} and {} share no cell", args.a, args.b);
    }
    let [name_a, name_b] = match &args.names {
        Some(names) => [names[0].clone(), names[1].clone()],
        None => [args.a.clone(), args.b.clone()],
    };
    let planner = args.planner.clone().unwrap_or_default();
    let table = versus_markdown(&cells, [&name_a, &name_b, &planner]);
    match &args.out {
        Some(path) => {
            pursuit_replay::write_atomic(path, table.as_bytes())
                .with_context(|| format!("--out {}", path.display()))?;
            println!("wrote {}", path.display());
        }
        None => print!("{table}"),
    }
    Ok(())
}
