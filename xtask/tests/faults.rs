//! Fault tests: a training and an experiment killed with `SIGKILL` at
//! chosen points (`pursuit_fault`'s `PURSUIT_FAULT`), checked to leave
//! nothing that is served in between, and run again to give exactly the
//! files of an uninterrupted run.

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const XTASK: &str = env!("CARGO_BIN_EXE_xtask");

/// MAPPO small enough to train four updates in a moment.
const TINY_MAPPO: &str = "envs = 4\nsteps_per_update = 128\nepochs = 2\nminibatch = 64\n\
    total_steps = 512\npatience = 0\nactor_hidden = [16]\ncritic_hidden = [16]\nfly_encoder = 8\n";

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pursuit-faults-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn xtask(args: &[&str], fault: Option<&str>) -> Output {
    let mut command = Command::new(XTASK);
    command.args(args).env_remove("PURSUIT_FAULT");
    if let Some(fault) = fault {
        command.env("PURSUIT_FAULT", fault);
    }
    command.output().unwrap()
}

fn succeeds(args: &[&str]) {
    let output = xtask(args, None);
    assert!(
        output.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn killed_at(args: &[&str], fault: &str) {
    let output = xtask(args, Some(fault));
    assert_eq!(
        output.status.signal(),
        Some(9),
        "{args:?} was not killed at {fault}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Asserts that `eval --model dir` refuses the folder as incomplete.
fn not_served(dir: &Path, fault: &str) {
    let model = dir.to_str().unwrap();
    let args = [
        "eval",
        "--method",
        "mappo",
        "--model",
        model,
        "--spiders",
        "1",
        "--flies",
        "2",
        "--episodes",
        "2",
    ];
    let output = xtask(&args, None);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && stderr.contains("incomplete"),
        "after a kill at {fault}, {} was served: {stderr}",
        dir.display()
    );
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// Every file below `dir` (relative paths, sorted), failing on leftovers
/// of a killed writer.
fn files(dir: &Path) -> Vec<PathBuf> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            assert!(
                !name.contains(".tmp") && !name.ends_with(".old"),
                "leftover {}",
                path.display()
            );
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                out.push(path.strip_prefix(root).unwrap().to_owned());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// A CSV file without the named columns (wall-clock timings differ between
/// identical runs).
fn csv_without(path: &Path, dropped: &[&str]) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !dropped.contains(&header[i]))
        .collect();
    std::iter::once(header.join(","))
        .chain(lines.map(str::to_owned))
        .map(|line| {
            let cells: Vec<&str> = line.split(',').collect();
            keep.iter().map(|&i| cells[i].to_owned()).collect()
        })
        .collect()
}

/// The curve's timing columns are among these.
const CURVE_TIMINGS: &[&str] = &pursuit_experiments::TIMING_KEYS;

/// Asserts that two training folders hold the same training: the model
/// folders byte for byte (so their SHA-256 sums agree), the description and
/// the curve but for its timings.
fn same_training(a: &Path, b: &Path) {
    for file in [
        "train.toml",
        "model/model.bpk",
        "model/model.toml",
        "model/checksums.toml",
        "last/model.bpk",
        "last/model.toml",
    ] {
        assert!(
            std::fs::read(a.join(file)).unwrap() == std::fs::read(b.join(file)).unwrap(),
            "{file} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
    assert_eq!(
        csv_without(&a.join("curve.csv"), CURVE_TIMINGS),
        csv_without(&b.join("curve.csv"), CURVE_TIMINGS)
    );
}

#[test]
fn a_killed_training_is_never_served_and_its_rerun_is_identical() {
    let root = temp("train");
    let config = root.join("mappo.toml");
    std::fs::write(&config, TINY_MAPPO).unwrap();
    let train = |out: &Path, seed: &str| -> Vec<String> {
        [
            "train",
            "--method",
            "mappo",
            "--spiders",
            "1",
            "--flies",
            "2",
            "--eval",
            "0",
            "--seed",
            seed,
            "--config",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([
            config.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ])
        .collect()
    };
    let run = |out: &Path, seed: &str| succeeds(&as_strs(&train(out, seed)));
    let reference = root.join("reference");
    run(&reference, "1");
    // Identical runs write identical model files.
    let again = root.join("again");
    run(&again, "1");
    same_training(&reference, &again);
    // Each kill lands in a folder holding a finished training of another
    // seed, whose files must not be mixed with the new one's.
    let previous = root.join("previous");
    run(&previous, "2");
    for fault in [
        "training-update@2",
        "model-description-written@1",
        "model-written-unpublished@2",
        "training-written-undescribed@1",
    ] {
        let dir = root.join(fault.replace('@', "-"));
        copy_dir(&previous, &dir);
        killed_at(&as_strs(&train(&dir, "1")), fault);
        not_served(&dir, fault);
        run(&dir, "1");
        files(&dir);
        same_training(&reference, &dir);
    }
    std::fs::remove_dir_all(&root).unwrap();
}

/// The one training folder of a run folder, relative to it.
fn training_folder(run: &Path) -> PathBuf {
    let seeds = run.join("models/mappo/seed-1");
    let mut entries: Vec<_> = std::fs::read_dir(&seeds)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    assert_eq!(entries.len(), 1, "{entries:?}");
    entries.pop().unwrap().strip_prefix(run).unwrap().to_owned()
}

fn as_strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn a_killed_experiment_says_so_and_its_rerun_gives_the_same_results() {
    let root = temp("experiment");
    let config = root.join("fault.toml");
    let mappo: String = TINY_MAPPO.lines().map(|l| format!("{l}\n")).collect();
    std::fs::write(
        &config,
        format!(
            "name = \"fault\"\nspiders = [1]\nflies = [2]\nmethods = [\"closest\", \"mappo\"]\n\
             episodes = 20\nseed = 3\nreference = \"closest\"\nextra_references = []\n\
             [optimum]\nenabled = false\n[statistics]\nresamples = 200\n\
             [training]\nseeds = [1]\n[params.mappo]\n{mappo}"
        ),
    )
    .unwrap();
    let experiment = |out: &Path| -> Vec<String> {
        vec![
            "experiments".into(),
            "--config".into(),
            config.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ]
    };
    let reference = root.join("reference");
    succeeds(&as_strs(&experiment(&reference)));
    let expected = files(&reference);
    assert!(!reference.join("INCOMPLETE").exists());
    let dir = root.join("killed");
    for fault in ["training-update@2", "figure@1", "run-written-unmarked@1"] {
        killed_at(&as_strs(&experiment(&dir)), fault);
        assert!(dir.join("INCOMPLETE").is_file(), "no marker after {fault}");
        not_served(&dir, fault);
        succeeds(&as_strs(&experiment(&dir)));
        assert!(
            !dir.join("INCOMPLETE").exists(),
            "marker left after {fault}"
        );
        assert_eq!(files(&dir), expected, "after {fault}");
        assert_eq!(
            csv_without(&dir.join("results.csv"), &["planning_ms"]),
            csv_without(&reference.join("results.csv"), &["planning_ms"]),
            "after {fault}"
        );
        let training = training_folder(&reference);
        same_training(&reference.join(&training), &dir.join(&training));
    }
    std::fs::remove_dir_all(&root).unwrap();
}
