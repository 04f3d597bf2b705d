//! Slurm batch scripts for a run in units: one job array per phase (split
//! into several when a phase has more shards than the cluster's
//! `MaxArraySize` allows in one array), the evaluations' arrays after the
//! trainings' (`--dependency=afterok`), and a merge job after them.
//!
//! Dependencies name job ids, which exist only once the jobs are submitted,
//! so they are not in the scripts: each [`Script`] says which scripts it
//! runs after, [`sbatch_args`] gives the `sbatch` arguments for the ids its
//! predecessors got, and [`submit_script`] writes the same sequence as a
//! shell script for submitting by hand.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::{ClusterError, Grid, Phase, Worker};

/// What the batch scripts of a run are made of.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Spec {
    /// The jobs' name prefix (`<name>-train`, `<name>-eval`, `<name>-merge`).
    pub name: String,
    /// How every task starts its worker (`threads`: `--cpus-per-task`).
    pub worker: Worker,
    /// At most this many tasks per phase.
    pub shards: usize,
    /// `--partition`, if not the cluster's default.
    pub partition: Option<String>,
    /// `--time` of each task, in any form `sbatch` reads (`30`, `2:00:00`,
    /// `1-00:00:00`), if not the partition's default.
    pub time: Option<String>,
    /// The cluster's `MaxArraySize`: array indices run from 0 to one below it.
    pub max_array_size: usize,
    /// The folder of the tasks' logs, `<phase>-<index>.log`.
    pub logs: PathBuf,
    /// Only the units this file lists (`--unit-list`): a rerun of what
    /// failed.
    pub unit_list: Option<PathBuf>,
}

/// One batch script.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Script {
    /// Its file name, e.g. `train-0.sbatch`.
    pub file_name: String,
    /// Its phase; `None` for the merge.
    pub phase: Option<Phase>,
    /// For an array: the shard of its index 0 and its number of tasks.
    pub array: Option<Array>,
    /// The scripts (indices into the returned list) it runs after.
    pub after: Vec<usize>,
    /// The script.
    pub text: String,
}

/// A job array's slice of its phase's shards.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Array {
    /// The shard that the array's index 0 runs.
    pub offset: usize,
    /// Tasks in the array.
    pub tasks: usize,
    /// Shards of the phase, over all its arrays.
    pub shards: usize,
}

/// The batch scripts of `grid` in submission order: the trainings' arrays,
/// the evaluations' arrays (after every training array), the merge (after
/// every evaluation array). A phase without units has no array.
pub fn scripts(spec: &Spec, grid: &Grid) -> Result<Vec<Script>, ClusterError> {
    check(spec)?;
    let mut out: Vec<Script> = Vec::new();
    let mut previous: Vec<usize> = Vec::new();
    for phase in Phase::ALL {
        let shards = grid.shards(phase, spec.shards);
        let arrays: Vec<usize> = (0..shards.div_ceil(spec.max_array_size))
            .map(|part| {
                let offset = part * spec.max_array_size;
                let array = Array {
                    offset,
                    tasks: spec.max_array_size.min(shards - offset),
                    shards,
                };
                out.push(Script {
                    file_name: format!("{}-{part}.sbatch", phase.name()),
                    phase: Some(phase),
                    array: Some(array),
                    after: previous.clone(),
                    text: array_script(spec, phase, array),
                });
                out.len() - 1
            })
            .collect();
        if !arrays.is_empty() {
            previous = arrays;
        }
    }
    out.push(Script {
        file_name: "merge.sbatch".to_owned(),
        phase: None,
        array: None,
        after: previous,
        text: merge_script(spec),
    });
    Ok(out)
}

fn check(spec: &Spec) -> Result<(), ClusterError> {
    if spec.shards == 0 {
        return Err(ClusterError::Zero { what: "shards" });
    }
    if spec.max_array_size == 0 {
        return Err(ClusterError::Zero {
            what: "MaxArraySize",
        });
    }
    if spec.worker.threads == 0 {
        return Err(ClusterError::Zero {
            what: "cpus per task",
        });
    }
    let plain = |what: &'static str, value: &str| {
        let ok = !value.is_empty()
            && value
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.:,".contains(c));
        if ok {
            Ok(())
        } else {
            Err(ClusterError::Name {
                what,
                value: value.to_owned(),
                why: "may hold only ASCII letters, digits and - _ . : ,",
            })
        }
    };
    plain("job name", &spec.name)?;
    if let Some(partition) = &spec.partition {
        plain("partition", partition)?;
    }
    if let Some(time) = &spec.time {
        plain("time", time)?;
    }
    let paths = [
        Some(&spec.worker.program),
        Some(&spec.worker.config),
        Some(&spec.worker.run_dir),
        Some(&spec.logs),
        spec.unit_list.as_ref(),
    ];
    for path in paths.into_iter().flatten() {
        quote(path)?;
        if path.to_string_lossy().contains('%') {
            return Err(ClusterError::Path {
                path: path.to_owned(),
                why: "holds a %, which sbatch reads as a file name pattern",
            });
        }
    }
    Ok(())
}

/// `path` in single quotes for a shell; refused if it cannot be.
fn quote(path: &Path) -> Result<String, ClusterError> {
    let text = path.to_str().ok_or_else(|| ClusterError::Path {
        path: path.to_owned(),
        why: "is not UTF-8",
    })?;
    if text.contains(['\'', '\n', '\r']) {
        return Err(ClusterError::Path {
            path: path.to_owned(),
            why: "holds a quote or a line break",
        });
    }
    if !path.is_absolute() {
        return Err(ClusterError::Path {
            path: path.to_owned(),
            why: "is not absolute (tasks start in another folder)",
        });
    }
    Ok(format!("'{text}'"))
}

/// The `#SBATCH` lines every job shares.
fn header(spec: &Spec, job: &str, output: &str) -> String {
    let mut text = String::from("#!/bin/bash\n");
    let mut line = |option: String| {
        writeln!(text, "#SBATCH {option}").expect("writing to a String");
    };
    line(format!("--job-name={}-{job}", spec.name));
    line(format!(
        "--output={}",
        quote(&spec.logs.join(output)).expect("checked")
    ));
    line("--ntasks=1".to_owned());
    line(format!("--cpus-per-task={}", spec.worker.threads));
    if let Some(partition) = &spec.partition {
        line(format!("--partition={partition}"));
    }
    if let Some(time) = &spec.time {
        line(format!("--time={time}"));
    }
    // A job whose dependency failed is cancelled, not left pending forever:
    // `--rerun-failed` submits the next try.
    line("--kill-on-invalid-dep=yes".to_owned());
    text
}

fn command_line(program: &Path, args: &[String]) -> String {
    let mut line = format!("exec {}", quote(program).expect("checked"));
    for arg in args {
        line.push(' ');
        if arg.starts_with('/') {
            line.push_str(&quote(Path::new(arg)).expect("checked"));
        } else {
            line.push_str(arg);
        }
    }
    line
}

fn array_script(spec: &Spec, phase: Phase, array: Array) -> String {
    let split = array.tasks < array.shards;
    // One array per phase: the log is named by its array index, which is the
    // shard; split arrays add their part, since every part counts from 0.
    let output = if split {
        format!(
            "{}-part{}-%a.log",
            phase.name(),
            array.offset / spec.max_array_size
        )
    } else {
        format!("{}-%a.log", phase.name())
    };
    let mut text = header(spec, phase.name(), &output);
    writeln!(text, "#SBATCH --array=0-{}", array.tasks - 1).expect("writing to a String");
    let mut extra = Vec::new();
    if let Some(list) = &spec.unit_list {
        extra.push("--unit-list".to_owned());
        extra.push(list.display().to_string());
    }
    let args = spec.worker.args(phase, "\"$SHARD\"", array.shards, &extra);
    let command = command_line(&spec.worker.program, &args);
    write!(
        text,
        "\n# {phase} shards {first}..{last} of {shards}: shard = {offset} + array index.\n\
         set -euo pipefail\n\
         SHARD=$(({offset} + SLURM_ARRAY_TASK_ID))\n\
         echo \"{name} {phase} shard $SHARD/{shards}: job $SLURM_JOB_ID on $(hostname), \
         $(date -u +%FT%TZ)\"\n\
         {command}\n",
        phase = phase.name(),
        first = array.offset,
        last = array.offset + array.tasks - 1,
        shards = array.shards,
        offset = array.offset,
        name = spec.name,
    )
    .expect("writing to a String");
    text
}

fn merge_script(spec: &Spec) -> String {
    let mut text = header(spec, "merge", "merge.log");
    let command = command_line(&spec.worker.program, &spec.worker.merge_args(&[]));
    write!(
        text,
        "\nset -euo pipefail\n\
         echo \"{name} merge: job $SLURM_JOB_ID on $(hostname), $(date -u +%FT%TZ)\"\n\
         {command}\n",
        name = spec.name,
    )
    .expect("writing to a String");
    text
}

/// The `sbatch` arguments that submit `script` (a path to its file) after
/// the jobs `after` (the ids its [`Script::after`] got): `--parsable`, so
/// that `sbatch` prints only the id.
pub fn sbatch_args(script: &Path, after: &[String]) -> Vec<String> {
    let mut args = vec!["--parsable".to_owned()];
    if !after.is_empty() {
        args.push(format!("--dependency=afterok:{}", after.join(":")));
    }
    args.push(script.display().to_string());
    args
}

/// The job id in what `sbatch --parsable` printed (`id` or `id;cluster`).
pub fn parse_job_id(printed: &str) -> Option<String> {
    let id = printed.trim().split(';').next()?.trim();
    (!id.is_empty() && id.chars().all(|c| c.is_ascii_digit())).then(|| id.to_owned())
}

/// A shell script that submits `scripts` (in the folder it is run from) in
/// order, each after the ids its predecessors got, and prints the ids.
pub fn submit_script(scripts: &[Script]) -> String {
    let mut text = String::from(
        "#!/bin/bash\n# Submits the run's jobs in order; each after the jobs it depends on.\n\
         set -euo pipefail\ncd \"$(dirname \"$0\")\"\n",
    );
    for (i, script) in scripts.iter().enumerate() {
        let after: Vec<String> = script.after.iter().map(|a| format!("$job{a}")).collect();
        let dependency = if after.is_empty() {
            String::new()
        } else {
            format!(" --dependency=afterok:{}", after.join(":"))
        };
        writeln!(
            text,
            "job{i}=$(sbatch --parsable{dependency} {file} | cut -d';' -f1)\n\
             echo \"{file}: job $job{i}\"",
            file = script.file_name
        )
        .expect("writing to a String");
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(shards: usize, max_array_size: usize) -> Spec {
        Spec {
            name: "smoke".to_owned(),
            worker: Worker {
                program: "/opt/pursuit/xtask".into(),
                config: "/runs/smoke/config.toml".into(),
                run_dir: "/runs/smoke".into(),
                threads: 2,
            },
            shards,
            partition: Some("debug".to_owned()),
            time: Some("30:00".to_owned()),
            max_array_size,
            logs: "/runs/smoke/slurm/logs".into(),
            unit_list: None,
        }
    }

    const GRID: Grid = Grid {
        trainings: 5,
        evaluations: 40,
    };

    #[test]
    fn phases_run_as_arrays_in_order_with_a_merge_last() {
        let scripts = scripts(&spec(8, 1001), &GRID).unwrap();
        let names: Vec<&str> = scripts.iter().map(|s| s.file_name.as_str()).collect();
        assert_eq!(names, ["train-0.sbatch", "eval-0.sbatch", "merge.sbatch"]);
        // Five trainings make five tasks, not eight.
        assert_eq!(
            scripts[0].array,
            Some(Array {
                offset: 0,
                tasks: 5,
                shards: 5
            })
        );
        assert_eq!(scripts[1].array.unwrap().tasks, 8);
        assert_eq!(scripts[1].after, [0]);
        assert_eq!(scripts[2].after, [1]);
        let train = &scripts[0].text;
        assert!(train.contains("#SBATCH --array=0-4\n"), "{train}");
        assert!(train.contains("#SBATCH --output='/runs/smoke/slurm/logs/train-%a.log'"));
        assert!(train.contains("#SBATCH --cpus-per-task=2\n"));
        assert!(train.contains("#SBATCH --partition=debug\n"));
        assert!(train.contains("#SBATCH --time=30:00\n"));
        assert!(train.contains("SHARD=$((0 + SLURM_ARRAY_TASK_ID))"));
        assert!(
            train.contains(
                "exec '/opt/pursuit/xtask' experiments --config '/runs/smoke/config.toml' \
                 --out '/runs/smoke' --shard \"$SHARD\"/5 --units train --threads 2\n"
            ),
            "{train}"
        );
        assert!(scripts[1].text.contains("--units eval,exact"));
        assert!(
            scripts[2]
                .text
                .contains("exec '/opt/pursuit/xtask' merge '/runs/smoke'\n")
        );
    }

    #[test]
    fn arrays_above_the_maximum_are_split_with_offsets() {
        let scripts = scripts(&spec(8, 3), &GRID).unwrap();
        let names: Vec<&str> = scripts.iter().map(|s| s.file_name.as_str()).collect();
        assert_eq!(
            names,
            [
                "train-0.sbatch",
                "train-1.sbatch",
                "eval-0.sbatch",
                "eval-1.sbatch",
                "eval-2.sbatch",
                "merge.sbatch"
            ]
        );
        let arrays: Vec<Array> = scripts.iter().filter_map(|s| s.array).collect();
        let covered: Vec<(usize, usize)> = arrays.iter().map(|a| (a.offset, a.tasks)).collect();
        assert_eq!(covered, [(0, 3), (3, 2), (0, 3), (3, 3), (6, 2)]);
        assert!(arrays.iter().all(|a| a.tasks <= 3));
        // Every evaluation array waits for both training arrays.
        assert_eq!(scripts[2].after, [0, 1]);
        assert_eq!(scripts[4].after, [0, 1]);
        assert_eq!(scripts[5].after, [2, 3, 4]);
        let second = &scripts[3].text;
        assert!(second.contains("#SBATCH --array=0-2\n"));
        assert!(second.contains("SHARD=$((3 + SLURM_ARRAY_TASK_ID))"));
        assert!(second.contains("--shard \"$SHARD\"/8"));
        assert!(second.contains("eval-part1-%a.log"));
    }

    #[test]
    fn a_grid_without_trainings_has_no_training_array() {
        let grid = Grid {
            trainings: 0,
            evaluations: 3,
        };
        let scripts = scripts(&spec(8, 1001), &grid).unwrap();
        assert_eq!(scripts.len(), 2);
        assert_eq!(scripts[0].file_name, "eval-0.sbatch");
        assert!(scripts[0].after.is_empty());
        assert_eq!(scripts[1].after, [0]);
    }

    #[test]
    fn a_rerun_passes_its_unit_list() {
        let mut spec = spec(2, 1001);
        spec.unit_list = Some("/runs/smoke/slurm/rerun-1.units".into());
        let scripts = scripts(&spec, &GRID).unwrap();
        assert!(
            scripts[0]
                .text
                .contains("--threads 2 --unit-list '/runs/smoke/slurm/rerun-1.units'\n")
        );
    }

    #[test]
    fn bad_input_is_refused_with_a_reason() {
        let mut bad = spec(0, 1001);
        assert!(matches!(
            scripts(&bad, &GRID),
            Err(ClusterError::Zero { what: "shards" })
        ));
        bad = spec(2, 1001);
        bad.partition = Some("a b".to_owned());
        let error = scripts(&bad, &GRID).unwrap_err().to_string();
        assert!(error.contains("partition \"a b\""), "{error}");
        bad = spec(2, 1001);
        bad.worker.run_dir = "/runs/it's".into();
        assert!(matches!(
            scripts(&bad, &GRID),
            Err(ClusterError::Path { .. })
        ));
        bad = spec(2, 1001);
        bad.logs = "logs".into();
        let error = scripts(&bad, &GRID).unwrap_err().to_string();
        assert!(error.contains("not absolute"), "{error}");
    }

    #[test]
    fn submission_chains_dependencies() {
        let args = sbatch_args(Path::new("/x/eval-0.sbatch"), &["12".into(), "13".into()]);
        assert_eq!(
            args,
            [
                "--parsable",
                "--dependency=afterok:12:13",
                "/x/eval-0.sbatch"
            ]
        );
        assert_eq!(sbatch_args(Path::new("t"), &[]), ["--parsable", "t"]);
        assert_eq!(parse_job_id("42\n").as_deref(), Some("42"));
        assert_eq!(parse_job_id("42;cluster\n").as_deref(), Some("42"));
        assert_eq!(parse_job_id("sbatch: error"), None);
        let scripts = scripts(&spec(8, 3), &GRID).unwrap();
        let text = submit_script(&scripts);
        assert!(text.contains(
            "job2=$(sbatch --parsable --dependency=afterok:$job0:$job1 eval-0.sbatch | cut -d';' -f1)"
        ));
        assert!(text.contains(
            "job5=$(sbatch --parsable --dependency=afterok:$job2:$job3:$job4 merge.sbatch"
        ));
    }
}
