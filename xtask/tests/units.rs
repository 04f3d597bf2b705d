//! Work units (`experiments --shard`, `merge`) through the command line: a
//! sharded run merges to exactly the unsharded run; a unit killed with
//! `SIGKILL` before its done marker, or mid-training, is never merged and a
//! rerun finishes it; a corrupted unit file fails its checksum and is
//! redone; two workers racing on the same units each finish and leave one
//! uncorrupted result.

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const XTASK: &str = env!("CARGO_BIN_EXE_xtask");

/// Two spider counts, two fly counts, a heuristic, the exact optimum of the
/// small cells and a tiny MAPPO with two training seeds: every kind of unit.
const CONFIG: &str = "name = \"units\"\nspiders = [1, 2]\nflies = [1, 2]\n\
    methods = [\"closest\", \"mappo\"]\nepisodes = 20\nseed = 5\nreference = \"closest\"\n\
    extra_references = []\n[statistics]\nresamples = 200\n[training]\nseeds = [1, 2]\n\
    [params.mappo]\nenvs = 4\nsteps_per_update = 128\nepochs = 2\nminibatch = 64\n\
    total_steps = 512\npatience = 0\nactor_hidden = [16]\ncritic_hidden = [16]\nfly_encoder = 8\n";

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pursuit-units-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The configuration file, written once.
fn config() -> &'static Path {
    static CONFIG_FILE: OnceLock<PathBuf> = OnceLock::new();
    CONFIG_FILE.get_or_init(|| {
        let path = temp("config").join("units.toml");
        std::fs::write(&path, CONFIG).unwrap();
        path
    })
}

fn xtask(args: &[&str], fault: Option<&str>) -> Output {
    let mut command = Command::new(XTASK);
    command.args(args).env_remove("PURSUIT_FAULT");
    if let Some(fault) = fault {
        command.env("PURSUIT_FAULT", fault);
    }
    command.output().unwrap()
}

fn text(output: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// Runs `args`, which must succeed; their standard output.
fn succeeds(args: &[&str]) -> String {
    let output = xtask(args, None);
    assert!(
        output.status.success(),
        "{args:?} failed: {}",
        text(&output)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Runs `args`, which must fail; everything they printed.
fn fails(args: &[&str]) -> String {
    let output = xtask(args, None);
    assert!(
        !output.status.success(),
        "{args:?} succeeded: {}",
        text(&output)
    );
    text(&output)
}

/// `experiments --config CONFIG --out DIR` and more.
fn experiments<'a>(dir: &'a Path, more: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "experiments",
        "--config",
        config().to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(more);
    args
}

/// The unsharded run, made once for every test.
fn reference() -> &'static Path {
    static REFERENCE: OnceLock<PathBuf> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = temp("reference").join("run");
        succeeds(&experiments(&dir, &[]));
        dir
    })
}

/// `merge DIR --against` the unsharded run, which must succeed.
fn merges_identically(dir: &Path) {
    let out = succeeds(&[
        "merge",
        dir.to_str().unwrap(),
        "--against",
        reference().to_str().unwrap(),
    ]);
    assert!(out.contains("identical to"), "{out}");
    assert!(!dir.join("INCOMPLETE").exists());
}

/// The plan's unit ids, by kind.
fn unit_ids(dir: &Path, kind: &str) -> Vec<String> {
    let out = succeeds(&experiments(dir, &["--plan", "--json"]));
    let plan: serde_json::Value = serde_json::from_str(&out).unwrap();
    plan["units"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|u| u["kind"] == kind)
        .map(|u| u["id"].as_str().unwrap().to_owned())
        .collect()
}

/// How many units a shard's output says it ran.
fn ran(out: &str) -> usize {
    let line = out
        .lines()
        .find(|l| l.starts_with("ran "))
        .unwrap_or_else(|| panic!("no summary in {out}"));
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

#[test]
fn three_shards_merged_give_the_unsharded_run() {
    let dir = temp("sharded").join("run");
    let units = unit_ids(&dir, "train").len()
        + unit_ids(&dir, "eval").len()
        + unit_ids(&dir, "exact").len();
    // 4 trainings (2 seeds × 2 spider counts), 4 cells × 3 method runs, and
    // the optima of the cells the exact solver reaches.
    assert_eq!(unit_ids(&dir, "train").len(), 4);
    assert_eq!(unit_ids(&dir, "eval").len(), 12);
    // Evaluations of models not trained yet wait: the shard says so and fails.
    let waiting = fails(&experiments(&dir, &["--shard", "0/3", "--units", "eval"]));
    assert!(waiting.contains("wait for trainings"), "{waiting}");
    let merged_early = fails(&["merge", dir.to_str().unwrap()]);
    assert!(merged_early.contains("not done"), "{merged_early}");
    let mut total = 0;
    for shard in ["0/3", "1/3", "2/3"] {
        total += ran(&succeeds(&experiments(
            &dir,
            &["--shard", shard, "--units", "train"],
        )));
    }
    for shard in ["0/3", "1/3", "2/3"] {
        total += ran(&succeeds(&experiments(
            &dir,
            &["--shard", shard, "--units", "eval,exact"],
        )));
    }
    // Shard 0/3's evaluations ran before; the first try ran the ones that
    // did not wait (the closest heuristic's).
    assert!(total <= units, "{total} of {units}");
    merges_identically(&dir);
    // A rerun of a finished run does nothing.
    assert_eq!(ran(&succeeds(&experiments(&dir, &["--shard", "0/1"]))), 0);
}

#[test]
fn a_unit_killed_before_its_marker_is_not_merged_and_a_rerun_finishes_it() {
    let dir = temp("killed").join("run");
    for fault in [
        "training-update@2",
        "unit-written-unmarked@1",
        "unit-written-unmarked@7",
    ] {
        let output = xtask(&experiments(&dir, &["--shard", "0/1"]), Some(fault));
        assert_eq!(
            output.status.signal(),
            Some(9),
            "not killed at {fault}: {}",
            text(&output)
        );
        let refused = fails(&["merge", dir.to_str().unwrap()]);
        assert!(refused.contains("not done"), "after {fault}: {refused}");
        assert!(dir.join("INCOMPLETE").is_file(), "after {fault}");
    }
    succeeds(&experiments(&dir, &["--shard", "0/1"]));
    merges_identically(&dir);
}

#[test]
fn a_corrupted_unit_file_fails_its_checksum_and_is_redone() {
    let dir = temp("corrupt").join("run");
    succeeds(&experiments(&dir, &["--shard", "0/1"]));
    let eval = &unit_ids(&dir, "eval")[0];
    let train = &unit_ids(&dir, "train")[0];
    // One byte of an evaluation's outcome, and a training's done marker's
    // list of its model files: a model file of that training is changed.
    let outcome = dir.join("units").join(eval).join("outcome.json");
    let mut bytes = std::fs::read(&outcome).unwrap();
    let at = bytes.iter().position(|b| b.is_ascii_digit()).unwrap();
    bytes[at] = if bytes[at] == b'9' {
        b'8'
    } else {
        bytes[at] + 1
    };
    std::fs::write(&outcome, bytes).unwrap();
    let marker: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("units").join(train).join("done.json")).unwrap(),
    )
    .unwrap();
    let model = marker["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["path"].as_str().unwrap())
        .find(|p| p.starts_with("models/"))
        .unwrap();
    let model = dir.join(model);
    let mut bytes = std::fs::read(&model).unwrap();
    bytes.push(b'\n');
    std::fs::write(&model, bytes).unwrap();
    let refused = fails(&["merge", dir.to_str().unwrap()]);
    assert!(refused.contains("2 of"), "{refused}");
    assert!(
        refused.contains(eval.as_str()) && refused.contains(train.as_str()),
        "{refused}"
    );
    // The training again, and every evaluation of its models with it? No:
    // an evaluation depends on a training's id, not on its files, so the
    // rerun redoes exactly the two units that fail their checksums.
    let out = succeeds(&experiments(&dir, &["--shard", "0/1"]));
    assert_eq!(ran(&out), 2, "{out}");
    merges_identically(&dir);
}

#[test]
fn two_workers_racing_on_the_same_units_both_finish_and_merge_identically() {
    let dir = temp("race").join("run");
    let args = experiments(&dir, &["--shard", "0/1"]);
    let spawn = || {
        Command::new(XTASK)
            .args(&args)
            .env_remove("PURSUIT_FAULT")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(a.status.success(), "{}", text(&a));
    assert!(b.status.success(), "{}", text(&b));
    let units = unit_ids(&dir, "train").len()
        + unit_ids(&dir, "eval").len()
        + unit_ids(&dir, "exact").len();
    // Each unit ran once: the second worker to reach it found it done.
    assert_eq!(ran(&text(&a)) + ran(&text(&b)), units);
    merges_identically(&dir);
}
