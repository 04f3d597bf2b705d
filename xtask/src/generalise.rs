//! `cargo xtask generalise`: a learned model evaluated, with no retraining,
//! on scenarios outside its training mix (other grids, more spiders, more
//! flies) beside the planners on the same episodes
//! (`configs/generalise.toml`); writes `results.csv`, `report.md`, a
//! figure and the configuration into a run folder.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pursuit_env::{Rules, Scenario};
use pursuit_experiments::{
    Bootstrap, CellResult, EvalPlan, LearnedMethod, Learner, Method, MethodParams, builtin, csv,
    evaluate_cells, model_folders, seed_dir,
};
use pursuit_learn::mappo::Sampling;
use pursuit_plot::{Figure, Panel, Point, Series};
use pursuit_replay::write_atomic;
use pursuit_reward::RewardConfig;
use serde::{Deserialize, Serialize};

/// Arguments of `cargo xtask generalise`.
#[derive(Args)]
pub struct GeneraliseArgs {
    /// The configuration (default: configs/generalise.toml).
    #[arg(long, default_value = "configs/generalise.toml")]
    config: PathBuf,
    /// The run folder (default: the configuration's `out`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One scenario of the configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// A rule preset or a rules TOML file, as `--rules` takes it.
    pub rules: String,
    /// Spiders.
    pub spiders: usize,
    /// Flies.
    pub flies: usize,
}

/// What `configs/generalise.toml` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneraliseConfig {
    /// A name for the report.
    pub name: String,
    /// The learned method's models: a run folder whose `models/mappo/seed-S/`
    /// hold one model per training seed (`configs/one-model.toml`'s).
    pub models: PathBuf,
    /// The training seeds to evaluate, one model each.
    pub seeds: Vec<u64>,
    /// Planners evaluated beside the model (built-in method names).
    pub planners: Vec<String>,
    /// Episodes per scenario and method.
    pub episodes: u64,
    /// Evaluation seed: every method plays the same episodes.
    pub seed: u64,
    /// The run folder.
    pub out: PathBuf,
    /// The scenarios, none of them in the model's training mix.
    pub scenarios: Vec<ScenarioSpec>,
}

/// The configuration read, checked and turned into what runs.
pub struct Prepared {
    config: GeneraliseConfig,
    scenarios: Vec<(String, Scenario)>,
    planners: Vec<Box<dyn Method>>,
    learned: Vec<(u64, Box<dyn Method>)>,
    out: PathBuf,
}

/// Checks the configuration and loads every model; evaluates nothing.
pub fn prepare(args: &GeneraliseArgs) -> Result<Prepared> {
    let text = pursuit_env::read_config_file(&args.config).context("--config")?;
    let config: GeneraliseConfig =
        toml::from_str(&text).with_context(|| format!("--config {}", args.config.display()))?;
    pursuit_experiments::check_episodes("episodes", config.episodes)?;
    if config.scenarios.is_empty() || config.seeds.is_empty() {
        bail!("`scenarios` and `seeds` each need at least one entry");
    }
    let mut scenarios = Vec::new();
    for (i, s) in config.scenarios.iter().enumerate() {
        let rules = Rules::from_spec(&s.rules).with_context(|| format!("scenarios[{i}].rules"))?;
        let scenario = Scenario::new(rules, s.spiders, s.flies)
            .with_context(|| format!("scenarios[{i}]: {} × {}", s.spiders, s.flies))?;
        scenarios.push((s.rules.clone(), scenario));
    }
    let params = MethodParams::default();
    let planners = config
        .planners
        .iter()
        .map(|name| builtin(name, &params).with_context(|| format!("planners: {name}")))
        .collect::<Result<Vec<_>>>()?;
    let mut learned = Vec::new();
    for &seed in &config.seeds {
        let dir = seed_dir(&config.models.join("models").join("mappo"), seed);
        let folders =
            model_folders(&dir, Learner::Mappo).with_context(|| format!("models, seed {seed}"))?;
        let method = LearnedMethod::load("mappo", Learner::Mappo, &folders, Sampling::Greedy)?;
        for (_, scenario) in &scenarios {
            method
                .policy(scenario)
                .with_context(|| format!("seed {seed}"))?;
        }
        learned.push((seed, Box::new(method) as Box<dyn Method>));
    }
    let out = args.out.clone().unwrap_or_else(|| config.out.clone());
    Ok(Prepared {
        config,
        scenarios,
        planners,
        learned,
        out,
    })
}

/// Runs the command.
pub fn run(args: &GeneraliseArgs) -> Result<()> {
    let p = prepare(args)?;
    let c = &p.config;
    let runs = (p.planners.len() + p.learned.len()) * p.scenarios.len();
    let bar = ProgressBar::new(runs as u64 * c.episodes).with_style(
        ProgressStyle::with_template(
            "{msg} [{bar:30}] {human_pos}/{human_len} episodes, ETA {eta}",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    let mut results: Vec<CellResult> = Vec::new();
    for (label, scenario) in &p.scenarios {
        let plan = EvalPlan {
            rules: label.clone(),
            reward: RewardConfig::default(),
            episodes: c.episodes,
            seed: c.seed,
        };
        let on_cell = |name: &str, s: &Scenario| {
            bar.set_message(format!("{name} {}×{} on {label}", s.spiders(), s.flies()));
        };
        let on_episode = || bar.inc(1);
        results.extend(evaluate_cells(
            &p.planners,
            std::slice::from_ref(scenario),
            &plan,
            &on_cell,
            &on_episode,
        )?);
        for (seed, method) in &p.learned {
            let methods = std::slice::from_ref(method);
            for mut cell in evaluate_cells(
                methods,
                std::slice::from_ref(scenario),
                &plan,
                &on_cell,
                &on_episode,
            )? {
                cell.training_seed = Some(*seed);
                results.push(cell);
            }
        }
    }
    bar.finish_and_clear();
    std::fs::create_dir_all(&p.out).with_context(|| format!("{}", p.out.display()))?;
    let write = |name: &str, bytes: &[u8]| -> Result<()> {
        let path = p.out.join(name);
        write_atomic(&path, bytes).with_context(|| format!("{}", path.display()))
    };
    write("config.toml", toml::to_string(c)?.as_bytes())?;
    write("results.csv", csv(&results)?.as_bytes())?;
    let report = report(c, &p.scenarios, &results);
    write("report.md", report.as_bytes())?;
    let stem = p.out.join("generalise_length");
    pursuit_plot::write_both(&figure(c, &p.scenarios, &results), &stem)
        .map_err(|e| anyhow::anyhow!("{}: {e}", stem.display()))?;
    print!("{report}");
    println!("wrote {}", p.out.display());
    Ok(())
}

/// The grid label of a scenario.
fn label(scenario: &Scenario) -> String {
    let r = scenario.rules();
    format!(
        "{} × {} on {}×{}",
        scenario.spiders(),
        scenario.flies(),
        r.width,
        r.height
    )
}

/// Every method's name in the order of the results.
fn method_names(results: &[CellResult]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in results {
        if !names.contains(&r.method) {
            names.push(r.method.clone());
        }
    }
    names
}

/// A method's mean length on a scenario: over training seeds with a
/// bootstrap interval for the learned method, over episodes for planners.
fn mean_of(
    results: &[CellResult],
    method: &str,
    scenario: &Scenario,
    label: &str,
) -> Option<(f64, f64, f64, f64)> {
    let rows: Vec<&CellResult> = results
        .iter()
        .filter(|r| {
            r.method == method
                && r.rules == label
                && r.spiders == scenario.spiders()
                && r.flies == scenario.flies()
        })
        .collect();
    let planning = rows.iter().map(|r| r.planning_ms).sum::<f64>() / rows.len().max(1) as f64;
    match rows.as_slice() {
        [] => None,
        [one] if one.training_seed.is_none() => Some((
            one.mean_length,
            one.mean_length - one.ci95_length,
            one.mean_length + one.ci95_length,
            planning,
        )),
        rows => {
            let means: Vec<f64> = rows.iter().map(|r| r.mean_length).collect();
            let i = Bootstrap::default().mean(&means);
            Some((i.estimate, i.low, i.high, planning))
        }
    }
}

fn report(
    c: &GeneraliseConfig,
    scenarios: &[(String, Scenario)],
    results: &[CellResult],
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# {}: one model on scenarios outside its training mix\n\n\
         Models: `{}` (training seeds {:?}), greedy, no retraining. {} episodes per scenario \
         and method on seed {}, the same initial states and fly moves for every method. The \
         learned method's figure is the mean over training seeds with a 95% bootstrap \
         interval over seeds; planners' intervals are over episodes. Planning time: mean \
         milliseconds to choose every spider's action in one step, on this machine.\n",
        c.name,
        c.models.display(),
        c.seeds,
        c.episodes,
        c.seed
    );
    let names = method_names(results);
    let _ = write!(md, "| scenario |");
    for name in &names {
        let _ = write!(md, " {name} | ms/step |");
    }
    let _ = write!(md, "\n|---|");
    for _ in &names {
        let _ = write!(md, "---|---|");
    }
    md.push('\n');
    for (rules, scenario) in scenarios {
        let _ = write!(md, "| {} |", label(scenario));
        for name in &names {
            match mean_of(results, name, scenario, rules) {
                Some((mean, low, high, ms)) => {
                    let _ = write!(md, " {mean:.2} [{low:.2}, {high:.2}] | {ms:.3} |");
                }
                None => md.push_str(" – | – |"),
            }
        }
        md.push('\n');
    }
    md
}

fn figure(
    c: &GeneraliseConfig,
    scenarios: &[(String, Scenario)],
    results: &[CellResult],
) -> Figure {
    let series = method_names(results)
        .iter()
        .map(|name| {
            let points = scenarios
                .iter()
                .enumerate()
                .filter_map(|(i, (rules, s))| {
                    mean_of(results, name, s, rules)
                        .map(|(mean, low, high, _)| Point::between((i + 1) as f64, mean, low, high))
                })
                .collect();
            Series::new(name.clone(), points)
        })
        .collect();
    let title = scenarios
        .iter()
        .enumerate()
        .map(|(i, (_, s))| {
            let r = s.rules();
            format!(
                "{}: {}×{} on {}×{}",
                i + 1,
                s.spiders(),
                s.flies(),
                r.width,
                r.height
            )
        })
        .collect::<Vec<_>>()
        .join(" · ");
    Figure {
        title: format!("{} — mean episode length", c.name),
        x_label: "scenario".into(),
        y_label: "mean episode length".into(),
        panels: vec![Panel::new(title, series)],
        columns: 1,
        log_y: true,
        // Wide enough for the scenarios' names in the panel title.
        panel_size: (190 * scenarios.len().max(4) as u32, 400),
        ..Figure::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_configuration_parses_and_missing_models_are_named() {
        let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
        let path = root.join("configs/generalise.toml");
        let config: GeneraliseConfig =
            toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(config.scenarios.len(), 4);
        for s in &config.scenarios {
            // Rules files are relative to the repository root, where commands run.
            let spec = match s.rules.ends_with(".toml") {
                true => root.join(&s.rules).display().to_string(),
                false => s.rules.clone(),
            };
            Scenario::new(Rules::from_spec(&spec).unwrap(), s.spiders, s.flies).unwrap();
        }
        // Prepared from a folder without the models: refused, naming the seed.
        let dir = std::env::temp_dir().join(format!("pursuit-generalise-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace(
                "models = \"runs/one-model\"",
                &format!("models = {:?}", dir.join("none")),
            )
            .replace(
                "configs/generalise/",
                concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/generalise/"),
            );
        let file = dir.join("generalise.toml");
        std::fs::write(&file, text).unwrap();
        let err = prepare(&GeneraliseArgs {
            config: file.clone(),
            out: None,
        })
        .err()
        .expect("no models there");
        assert!(format!("{err:#}").contains("seed 1"), "{err:#}");
        // An unknown key is refused by name.
        std::fs::write(&file, "nmae = \"x\"\n").unwrap();
        let err = prepare(&GeneraliseArgs {
            config: file,
            out: None,
        })
        .err()
        .unwrap();
        assert!(format!("{err:#}").contains("nmae"), "{err:#}");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
