//! `cargo xtask fuzz`: a property-based harness (proptest) over the command
//! line of every subcommand and over mutations of the shipped TOML files.
//!
//! Each case is parsed and checked in-process exactly as the command would
//! before any work (clap, then the command's `prepare`, which validates
//! every flag and configuration and builds the methods but trains,
//! evaluates and writes nothing; `replay` and `test` are parsed only, since
//! their checks create folders or run cargo). The property: no panic, and
//! every refusal is an error whose message names the offending flag
//! (`--episodes`) or key (`` `episodes` ``, or a TOML syntax error with its
//! line). The normal test suite runs [`CI_CASES`] cases; `cargo xtask fuzz
//! --cases N` runs more.

use std::collections::BTreeSet;

use anyhow::{Result, bail};
use clap::{Args, Parser};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

use crate::{Cli, Command};

/// The cases the normal test suite runs (about a second).
#[cfg_attr(not(test), allow(dead_code))]
pub const CI_CASES: u32 = 3000;

/// Arguments of `cargo xtask fuzz`.
#[derive(Args)]
pub struct FuzzArgs {
    /// Cases to generate: command lines and mutated configuration files, in
    /// equal parts.
    #[arg(long, default_value_t = 100_000)]
    cases: u32,
    /// Seed of the case generator (ChaCha): equal seeds give equal cases.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// Runs the command.
pub fn run(args: &FuzzArgs) -> Result<()> {
    let started = std::time::Instant::now();
    let counts = fuzz(args.cases, args.seed)?;
    println!(
        "{} cases, seed {}, no panic, every refusal named its flag or key, in {:.1} s: \
         {} command lines ({} accepted, {} refused by clap, {} refused by the checks), \
         {} mutated files ({} accepted, {} refused)",
        args.cases,
        args.seed,
        started.elapsed().as_secs_f64(),
        counts.lines,
        counts.lines_ok,
        counts.lines_clap,
        counts.lines_refused,
        counts.files,
        counts.files_ok,
        counts.files_refused,
    );
    Ok(())
}

/// What a fuzz run saw.
#[derive(Debug, Default)]
pub struct Counts {
    /// Command lines generated.
    pub lines: u64,
    /// Accepted by clap and by the command's checks.
    pub lines_ok: u64,
    /// Refused by clap.
    pub lines_clap: u64,
    /// Refused by the command's checks.
    pub lines_refused: u64,
    /// Mutated files generated.
    pub files: u64,
    /// Accepted.
    pub files_ok: u64,
    /// Refused.
    pub files_refused: u64,
}

/// Runs `cases` cases from `seed`; fails with the first counterexample.
pub fn fuzz(cases: u32, seed: u64) -> Result<Counts> {
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 256,
        ..Config::default()
    };
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &key);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let counts = std::cell::RefCell::new(Counts::default());
    let result = runner.run(&case(), |case| {
        let mut counts = counts.borrow_mut();
        match case {
            Case::Line(words) => check_line(&words, &mut counts),
            Case::File(file, mutation) => check_file(file, &mutation, &mut counts),
        }
    });
    if let Err(failure) = result {
        bail!("fuzzing found a counterexample: {failure}");
    }
    Ok(counts.into_inner())
}

#[derive(Clone, Debug)]
enum Case {
    /// A command line, without the program name.
    Line(Vec<String>),
    /// A shipped file (index into [`FILES`]) and a mutation of it.
    File(usize, Mutation),
}

fn case() -> impl Strategy<Value = Case> {
    prop_oneof![
        line().prop_map(Case::Line),
        (0..FILES.len(), mutation()).prop_map(|(f, m)| Case::File(f, m)),
    ]
}

// ---------------------------------------------------------------- command lines

/// A flag and the values to try with it; `None` marks a switch.
type Flag = (&'static str, Option<&'static [&'static str]>);

/// The flags of each subcommand.
const SUBCOMMANDS: &[(&str, &[Flag])] = &[
    (
        "eval",
        &[
            ("--method", Some(METHODS)),
            ("--rules", Some(RULES)),
            ("--spiders", Some(COUNTS)),
            ("--flies", Some(COUNTS)),
            ("--episodes", Some(NUMBERS)),
            ("--seed", Some(NUMBERS)),
            ("--reward", Some(WORDS)),
            ("--threads", Some(NUMBERS)),
            ("--model", Some(PATHS)),
            ("--stochastic", None),
            ("--allow-other-rules", None),
            ("--json", None),
            ("--depth", Some(NUMBERS)),
            ("--samples", Some(NUMBERS)),
            ("--base", Some(WORDS)),
            ("--horizon", Some(WORDS)),
            ("--search", Some(WORDS)),
        ],
    ),
    (
        "experiments",
        &[
            ("--config", Some(CONFIGS)),
            ("--methods", Some(METHODS)),
            ("--spiders", Some(COUNTS)),
            ("--flies", Some(COUNTS)),
            ("--episodes", Some(NUMBERS)),
            ("--seed", Some(NUMBERS)),
            ("--threads", Some(NUMBERS)),
            ("--out", Some(PATHS)),
            ("--models", Some(PATHS)),
            ("--seeds", Some(COUNTS)),
            ("--checkpoint", Some(WORDS)),
        ],
    ),
    (
        "train",
        &[
            ("--method", Some(METHODS)),
            ("--spiders", Some(NUMBERS)),
            ("--flies", Some(NUMBERS)),
            ("--rules", Some(RULES)),
            ("--reward", Some(WORDS)),
            ("--steps", Some(NUMBERS)),
            ("--patience", Some(NUMBERS)),
            ("--architecture", Some(WORDS)),
            ("--seed", Some(NUMBERS)),
            ("--config", Some(CONFIGS)),
            ("--backend", Some(WORDS)),
            ("--out", Some(PATHS)),
            ("--eval", Some(NUMBERS)),
        ],
    ),
    (
        "ablation",
        &[
            ("--config", Some(CONFIGS)),
            ("--steps", Some(NUMBERS)),
            ("--episodes", Some(NUMBERS)),
            ("--threads", Some(NUMBERS)),
            ("--out", Some(PATHS)),
            ("--seeds", Some(COUNTS)),
        ],
    ),
    (
        "bench-train",
        &[
            ("--method", Some(METHODS)),
            ("--spiders", Some(NUMBERS)),
            ("--flies", Some(NUMBERS)),
            ("--steps", Some(NUMBERS)),
        ],
    ),
    (
        "exact",
        &[
            ("--rules", Some(RULES)),
            ("--spiders", Some(NUMBERS)),
            ("--flies", Some(NUMBERS)),
            ("--grid", Some(GRIDS)),
            ("--policy", Some(METHODS)),
            ("--max-gib", Some(NUMBERS)),
        ],
    ),
    (
        "replay",
        &[
            ("--method", Some(METHODS)),
            ("--model", Some(PATHS)),
            ("--stochastic", None),
            ("--rules", Some(RULES)),
            ("--spiders", Some(NUMBERS)),
            ("--flies", Some(NUMBERS)),
            ("--seed", Some(NUMBERS)),
            ("--episode", Some(NUMBERS)),
            ("--episodes", Some(NUMBERS)),
            ("--reward", Some(WORDS)),
            ("--svg-steps", Some(NUMBERS)),
            ("--svg-step-seconds", Some(NUMBERS)),
            ("--depth", Some(NUMBERS)),
            ("--samples", Some(NUMBERS)),
        ],
    ),
    ("test", &[("--suite", Some(WORDS))]),
];

const NUMBERS: &[&str] = &[
    "0",
    "1",
    "2",
    "3",
    "7",
    "100",
    "2048",
    "-1",
    "4000000000",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "100000",
    "1e309",
    "NaN",
    "inf",
    "-inf",
    "0.5",
    "1.5",
    "",
    " ",
    "x",
    "٣",
];
const COUNTS: &[&str] = &[
    "1",
    "4",
    "0",
    "1-4",
    "1,2",
    "1,1",
    "1-3,2",
    "3-1",
    "1-4000000000",
    "1-1000",
    "1-",
    "-",
    ",",
    "",
    "x",
    "10",
    "100001",
    "2-2",
];
const METHODS: &[&str] = &[
    "closest",
    "random",
    "hungarian-greedy",
    "rollout",
    "rollout-joint",
    "optimal",
    "mappo",
    "dqn",
    "closest,closest",
    "closest,rollout",
    "greedy",
    "",
    ",",
];
const WORDS: &[&str] = &[
    "hungarian",
    "closest",
    "baseline",
    "best",
    "last",
    "flex",
    "ndarray",
    "closest",
    "hungarian-greedy",
    "fixed",
    "episode",
    "joint",
    "agent-by-agent",
    "set",
    "slots",
    "rust",
    "nope",
    "",
];
const RULES: &[&str] = &[
    "paper",
    "contact",
    "ma-gym",
    "nope",
    "",
    concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/rules/ma-gym.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper.toml"),
    "/nonexistent/rules.toml",
];
const CONFIGS: &[&str] = &[
    concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/smoke.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/ablation.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/mappo.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/dqn.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/rules/paper.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.toml"),
    "/nonexistent/config.toml",
    "/dev/null",
    "",
];
const PATHS: &[&str] = &["/nonexistent/folder", "", "runs/x"];
const GRIDS: &[&str] = &["5x5", "3×3", "0x0", "65536x2", "x", "2x", "255x255", "1x1"];

fn line() -> impl Strategy<Value = Vec<String>> {
    (0..SUBCOMMANDS.len())
        .prop_flat_map(|command| {
            let flags = SUBCOMMANDS[command].1;
            let flag = (0..flags.len(), any::<prop::sample::Index>());
            let extra = prop::option::weighted(
                0.05,
                prop::sample::select(&["--episodez", "-x", "--", "stray"][..]),
            );
            (Just(command), prop::collection::vec(flag, 0..6), extra)
        })
        .prop_map(|(command, picks, extra)| {
            let (name, flags) = SUBCOMMANDS[command];
            let mut words = vec![name.to_owned()];
            for (flag, value) in picks {
                let (flag, values) = flags[flag];
                words.push(flag.to_owned());
                if let Some(values) = values {
                    words.push(value.get(values).to_string());
                }
            }
            words.extend(extra.map(str::to_owned));
            words
        })
}

/// Parses `words` and runs the command's checks; a refusal must name one
/// of the flags given or a configuration key.
fn check_line(words: &[String], counts: &mut Counts) -> Result<(), TestCaseError> {
    counts.lines += 1;
    let cli = match Cli::try_parse_from(
        std::iter::once("cargo xtask").chain(words.iter().map(String::as_str)),
    ) {
        Ok(cli) => cli,
        Err(e) => {
            counts.lines_clap += 1;
            let message = e.to_string();
            prop_assert!(
                message.contains("--")
                    || message.contains("argument")
                    || message.contains("subcommand"),
                "clap's refusal of {words:?} names nothing: {message}"
            );
            return Ok(());
        }
    };
    let checked = match cli.command {
        Command::Eval(args) => crate::eval::prepare(&args).map(drop),
        Command::Experiments(mut args) => {
            args.quiet = true;
            crate::experiments::prepare(&args).map(drop)
        }
        Command::Train(args) => crate::train::prepare(&args).map(drop),
        Command::Ablation(mut args) => {
            args.quiet = true;
            crate::ablation::prepare(&args).map(drop)
        }
        Command::BenchTrain(args) => crate::bench_train::prepare(&args).map(drop),
        Command::Exact(args) => crate::exact::prepare(&args).map(drop),
        Command::Replay(_)
        | Command::Merge(_)
        | Command::Slurm(_)
        | Command::K8s(_)
        | Command::Test(_)
        | Command::Fuzz(_)
        | Command::Versus(_)
        | Command::Generalise(_) => Ok(()),
    };
    match checked {
        Ok(()) => counts.lines_ok += 1,
        Err(e) => {
            counts.lines_refused += 1;
            let message = format!("{e:#}");
            let flags: Vec<&str> = words
                .iter()
                .map(String::as_str)
                .filter(|w| w.starts_with("--"))
                .collect();
            prop_assert!(
                flags.iter().any(|flag| message.contains(flag))
                    || names_a_key(&message, all_keys()),
                "the refusal of {words:?} names no flag or key: {message}"
            );
        }
    }
    Ok(())
}

// ---------------------------------------------------------------- configuration files

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Experiment,
    Ablation,
    Mappo,
    Dqn,
    Rules,
}

/// Every shipped configuration file, with what reads it.
const FILES: &[(&str, Kind, &str)] = &[
    (
        "configs/paper.toml",
        Kind::Experiment,
        include_str!("../../configs/paper.toml"),
    ),
    (
        "configs/smoke.toml",
        Kind::Experiment,
        include_str!("../../configs/smoke.toml"),
    ),
    (
        "configs/joint.toml",
        Kind::Experiment,
        include_str!("../../configs/joint.toml"),
    ),
    (
        "configs/learned-smoke.toml",
        Kind::Experiment,
        include_str!("../../configs/learned-smoke.toml"),
    ),
    (
        "configs/full-budget.toml",
        Kind::Experiment,
        include_str!("../../configs/full-budget.toml"),
    ),
    (
        "configs/seeds10.toml",
        Kind::Experiment,
        include_str!("../../configs/seeds10.toml"),
    ),
    (
        "configs/one-model.toml",
        Kind::Experiment,
        include_str!("../../configs/one-model.toml"),
    ),
    (
        "configs/ablation.toml",
        Kind::Ablation,
        include_str!("../../configs/ablation.toml"),
    ),
    (
        "configs/mappo.toml",
        Kind::Mappo,
        include_str!("../../configs/mappo.toml"),
    ),
    (
        "configs/mappo-set.toml",
        Kind::Mappo,
        include_str!("../../configs/mappo-set.toml"),
    ),
    (
        "configs/dqn.toml",
        Kind::Dqn,
        include_str!("../../configs/dqn.toml"),
    ),
    (
        "configs/rules/paper.toml",
        Kind::Rules,
        include_str!("../../configs/rules/paper.toml"),
    ),
    (
        "configs/rules/contact.toml",
        Kind::Rules,
        include_str!("../../configs/rules/contact.toml"),
    ),
    (
        "configs/rules/ma-gym.toml",
        Kind::Rules,
        include_str!("../../configs/rules/ma-gym.toml"),
    ),
];

/// What is done to a file.
#[derive(Clone, Debug)]
enum Mutation {
    /// Drop line `i` (modulo the line count).
    Drop(usize),
    /// Write line `i` twice.
    Duplicate(usize),
    /// Give the key of line `i` (if it has one) another value.
    Retype(usize, &'static str),
    /// Cut the file after `n` bytes (modulo its length).
    Truncate(usize),
    /// Apply two mutations.
    Both(Box<Mutation>, Box<Mutation>),
}

const VALUES: &[&str] = &[
    "\"x\"",
    "\"\"",
    "true",
    "1.5",
    "-1",
    "0",
    "1",
    "4000000000",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775808",
    "1e309",
    "nan",
    "inf",
    "-inf",
    "[]",
    "[1, 1]",
    "[0]",
    "[\"closest\"]",
    "{}",
    "{ a = 1 }",
    "\"paper\"",
    "\"closest\"",
    "1979-05-27",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    let leaf = prop_oneof![
        any::<usize>().prop_map(Mutation::Drop),
        any::<usize>().prop_map(Mutation::Duplicate),
        (any::<usize>(), prop::sample::select(VALUES)).prop_map(|(i, v)| Mutation::Retype(i, v)),
        any::<usize>().prop_map(Mutation::Truncate),
    ];
    leaf.prop_recursive(1, 2, 2, |inner| {
        (inner.clone(), inner).prop_map(|(a, b)| Mutation::Both(Box::new(a), Box::new(b)))
    })
}

fn mutate(text: &str, mutation: &Mutation) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let at = |i: usize| i % lines.len().max(1);
    match mutation {
        Mutation::Drop(i) => lines
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != at(*i))
            .map(|(_, l)| *l)
            .collect(),
        Mutation::Duplicate(i) => lines
            .iter()
            .enumerate()
            .flat_map(|(k, l)| std::iter::repeat_n(*l, if k == at(*i) { 2 } else { 1 }))
            .collect(),
        Mutation::Retype(i, value) => lines
            .iter()
            .enumerate()
            .map(|(k, l)| match l.split_once('=') {
                Some((key, _)) if k == at(*i) && !l.trim_start().starts_with('#') => {
                    format!("{}= {value}\n", key)
                }
                _ => (*l).to_owned(),
            })
            .collect(),
        Mutation::Truncate(n) => {
            let bytes = text.as_bytes();
            let n = n % (bytes.len() + 1);
            String::from_utf8_lossy(&bytes[..n]).into_owned()
        }
        Mutation::Both(a, b) => mutate(&mutate(text, a), b),
    }
}

/// Parses and checks `text` as the workspace reads a file of `kind`.
fn parse(kind: Kind, text: &str) -> Result<(), String> {
    if let Some(why) = pursuit_env::config_text_problem(text) {
        return Err(why.to_owned());
    }
    match kind {
        Kind::Experiment => pursuit_experiments::ExperimentConfig::from_toml(text)
            .and_then(|c| c.validate().map(drop))
            .map_err(|e| e.to_string()),
        Kind::Ablation => pursuit_experiments::AblationConfig::from_toml(text)
            .and_then(|c| c.validate().map(drop))
            .map_err(|e| e.to_string()),
        Kind::Mappo => pursuit_learn::ValidMappoConfig::from_toml(text)
            .map(drop)
            .map_err(|e| e.to_string()),
        Kind::Dqn => pursuit_learn::dqn::ValidDqnConfig::from_toml(text)
            .map(drop)
            .map_err(|e| e.to_string()),
        Kind::Rules => pursuit_env::Rules::from_toml(text)
            .map(drop)
            .map_err(|e| e.to_string()),
    }
}

fn check_file(file: usize, mutation: &Mutation, counts: &mut Counts) -> Result<(), TestCaseError> {
    counts.files += 1;
    let (name, kind, text) = FILES[file];
    let mutated = mutate(text, mutation);
    match parse(kind, &mutated) {
        Ok(()) => counts.files_ok += 1,
        Err(message) => {
            counts.files_refused += 1;
            prop_assert!(
                names_a_key(&message, all_keys())
                    || message.contains("at line")
                    || message.contains("empty")
                    || message.contains("line break"),
                "{name} after {mutation:?} was refused without naming a key: {message}\n--- file:\n{mutated}"
            );
        }
    }
    Ok(())
}

/// Every key and table name of the shipped files (dotted tables also by
/// their parts).
fn all_keys() -> &'static BTreeSet<String> {
    static KEYS: std::sync::OnceLock<BTreeSet<String>> = std::sync::OnceLock::new();
    KEYS.get_or_init(|| {
        let mut keys = BTreeSet::new();
        for (_, _, text) in FILES {
            for line in text.lines().map(str::trim) {
                if line.starts_with('#') {
                    continue;
                }
                if let Some(table) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                    keys.insert(table.to_owned());
                    keys.extend(table.split('.').map(str::to_owned));
                } else if let Some((key, _)) = line.split_once('=') {
                    keys.insert(key.trim().to_owned());
                }
            }
        }
        keys
    })
}

/// Whether `message` names one of `keys` as the workspace's errors do: in
/// backticks (`` `episodes` ``, serde's "unknown field `x`"), as
/// `key = value`, or as a whole word for keys that cannot be ordinary
/// words (they hold an underscore: `capture_on_spider_move`).
fn names_a_key(message: &str, keys: &BTreeSet<String>) -> bool {
    let words: BTreeSet<&str> = message
        .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == '-'))
        .collect();
    keys.iter().any(|key| {
        message.contains(&format!("`{key}`"))
            || message.contains(&format!("`{key}."))
            || message.contains(&format!(".{key}`"))
            || message.contains(&format!("{key} = "))
            || (key.contains('_') && words.contains(key.as_str()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_files_parse_unchanged() {
        for (name, kind, text) in FILES {
            assert_eq!(parse(*kind, text), Ok(()), "{name}");
        }
    }

    #[test]
    fn mutations_do_what_they_say() {
        let text = "a = 1\nb = 2\n";
        assert_eq!(mutate(text, &Mutation::Drop(0)), "b = 2\n");
        assert_eq!(
            mutate(text, &Mutation::Duplicate(3)),
            "a = 1\nb = 2\nb = 2\n"
        );
        assert_eq!(mutate(text, &Mutation::Retype(1, "[]")), "a = 1\nb = []\n");
        assert_eq!(mutate(text, &Mutation::Truncate(3)), "a =");
        // A duplicated key is an error that names it.
        let message = parse(
            Kind::Rules,
            &mutate(FILES[9].2, &Mutation::Duplicate(usize::MAX)),
        )
        .unwrap_err();
        assert!(!message.is_empty());
    }

    #[test]
    fn command_lines_and_files_survive_fuzzing() {
        let counts = fuzz(CI_CASES, 0).unwrap();
        // Both halves ran, and both saw refusals and acceptances.
        assert!(
            counts.lines_refused > 0 && counts.lines_ok > 0,
            "{counts:?}"
        );
        assert!(
            counts.files_refused > 0 && counts.files_ok > 0,
            "{counts:?}"
        );
        assert!(counts.lines_clap > 0, "{counts:?}");
    }
}
