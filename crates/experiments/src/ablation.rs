//! The ablation of SPEC section 6: MAPPO trained with each reward scheme on
//! one cell (4 spiders × 10 flies), every variant evaluated on the same
//! seeds beside reference heuristics, written as the paper's Table I (mean
//! reward and episode length with their CIs) and Fig. 3 (learning curves).
//!
//! Variants are named `mappo` (the paper's method: shaped reward with
//! Hungarian allocation), `mappo-closest` (shaped, closest-fly allocation)
//! and `mappo-baseline` (−1 per spider per step). Every variant's episodes are
//! scored with the same reward ([`AblationConfig::score`], the method's
//! shaped Hungarian reward by default), so the reward column compares like
//! with like; each variant's own training reward is in its learning curve.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use pursuit_env::{Preset, Rules, RulesFile, Scenario};
use pursuit_learn::CurvePoint;
use pursuit_learn::mappo::{ActorSharing, MappoConfig, Sampling, ValidMappoConfig};
use pursuit_plot::{Figure, Panel, Point, Series, write_both};
use pursuit_reward::{RewardConfig, Scheme};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::bootstrap::Bootstrap;
use crate::config::{ConfigError, Experiment, ExperimentConfig, MethodRun, OptimumConfig};
use crate::learned::LearnedMethod;
use crate::learners::{TrainingConfig, seed_dir};
use crate::method::{MethodParams, builtin};
use crate::output::OutputError;
use crate::report::csv;
use crate::runner::{Progress, RunResults, run};
use crate::seeds::{PairedDiff, SeedSummary, paired_lengths, seed_summaries, summary_of};
use crate::training::{
    LearnerConfig, TrainError, TrainProgress, TrainSpec, Trained, train_cell, write_curve,
};

/// The ablation as written in TOML; unknown keys are errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AblationConfig {
    /// A name for the run, used in the report's title.
    pub name: String,
    /// The rules: a preset and any overrides.
    pub rules: RulesFile,
    /// Spiders of the cell.
    pub spiders: usize,
    /// Flies of the cell.
    pub flies: usize,
    /// The reward schemes to train MAPPO with, one variant each.
    pub variants: Vec<Scheme>,
    /// Built-in methods evaluated beside the variants on the same seeds.
    pub baselines: Vec<String>,
    /// Training seeds: every variant is trained once per seed.
    pub seeds: Vec<u64>,
    /// Evaluation episodes per method.
    pub episodes: u64,
    /// Evaluation seed: every method meets the same initial states.
    pub eval_seed: u64,
    /// Whether the learned actors act greedily (`greedy`) or sample (`stochastic`).
    pub sampling: Sampling,
    /// The reward that scores every method's evaluation episodes.
    pub score: RewardConfig,
    /// Worker threads for training variants side by side and for
    /// evaluation; 0 means every core. Results do not depend on it.
    pub threads: usize,
    /// Where the run folder goes.
    pub out: PathBuf,
    /// MAPPO's settings, shared by every variant except the reward scheme.
    pub mappo: MappoConfig,
    /// How the seed-level intervals are resampled.
    pub statistics: Bootstrap,
}

impl Default for AblationConfig {
    fn default() -> Self {
        AblationConfig {
            name: "ablation".into(),
            rules: RulesFile {
                preset: Some(Preset::Paper),
                ..RulesFile::default()
            },
            spiders: 4,
            flies: 10,
            variants: Scheme::ALL.into(),
            baselines: vec!["closest".into()],
            seeds: vec![1, 2, 3, 4, 5],
            episodes: 1000,
            eval_seed: 2024,
            sampling: Sampling::Greedy,
            score: RewardConfig::default(),
            threads: 0,
            out: PathBuf::from("runs/ablation"),
            // The paper's dedicated actors: the ablation's committed figures
            // (docs/figures/ablation) were measured with them.
            mappo: MappoConfig {
                actors: ActorSharing::Dedicated,
                ..MappoConfig::default()
            },
            statistics: Bootstrap::default(),
        }
    }
}

/// Writes `over`'s keys into `base`: a table into a table key by key, any
/// other value in place of what was there.
fn overlay(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(inner)), toml::Value::Table(value)) => overlay(inner, value),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// A checked ablation: the cell and one MAPPO configuration per variant
/// (the baselines' names checked).
pub struct Ablation {
    /// The configuration it was built from.
    pub config: AblationConfig,
    /// The cell.
    pub scenario: Scenario,
    /// Per variant: its method name and training configuration.
    pub variants: Vec<(String, ValidMappoConfig)>,
}

/// The method name of the variant trained with `scheme`.
pub fn variant_name(scheme: Scheme) -> String {
    match scheme {
        Scheme::Hungarian => "mappo".into(),
        other => format!("mappo-{}", other.name()),
    }
}

impl AblationConfig {
    /// Parses a configuration file's text. Every key left out is the
    /// default ablation's, inside `[mappo]` too: a `[mappo]` table overrides
    /// the ablation's MAPPO settings key by key (tables within it likewise),
    /// so a file that sets only, say, `learning_rate` keeps the ablation's
    /// dedicated actors rather than taking every other key from
    /// `MappoConfig::default()`. `[mappo]` is the one table laid over the
    /// ablation's default: it is the only one whose ablation default differs
    /// from its type's, and the others keep their own meaning of an absent
    /// key (in `[rules]`, "the preset's").
    pub fn from_toml(text: &str) -> Result<AblationConfig, ConfigError> {
        let toml_error = |e: toml::de::Error| ConfigError::Toml(e.to_string());
        // Keys and types are checked on the text itself, so that an error
        // names its line.
        let config: AblationConfig = toml::from_str(text).map_err(toml_error)?;
        let mut table: toml::Table = text.parse().map_err(toml_error)?;
        let Some(toml::Value::Table(mappo)) = table.get_mut("mappo") else {
            return Ok(config);
        };
        let mut merged = toml::Table::try_from(AblationConfig::default().mappo)
            .expect("MAPPO's settings serialise to a table");
        overlay(&mut merged, std::mem::take(mappo));
        *mappo = merged;
        toml::Value::Table(table).try_into().map_err(toml_error)
    }

    /// The configuration with every default filled in and the rules written
    /// out in full: what the run folder saves.
    pub fn to_toml(&self) -> String {
        let resolved = AblationConfig {
            rules: RulesFile::from(self.rules.resolve()),
            ..self.clone()
        };
        toml::to_string(&resolved).expect("configurations always serialise")
    }

    /// Checks everything and builds the variants' configurations and the baselines.
    pub fn validate(&self) -> Result<Ablation, ConfigError> {
        let invalid = |key, why: String| ConfigError::Invalid { key, why };
        let rules: Rules = self.rules.resolve();
        rules.validate().map_err(|source| ConfigError::Env {
            key: "rules",
            source,
        })?;
        let scenario =
            Scenario::new(rules, self.spiders, self.flies).map_err(|source| ConfigError::Env {
                key: if self.spiders == 0 {
                    "spiders"
                } else {
                    "flies"
                },
                source,
            })?;
        if self.variants.is_empty() {
            return Err(invalid("variants", "the list is empty".into()));
        }
        if let Some(dup) = self
            .variants
            .iter()
            .enumerate()
            .find(|(i, v)| self.variants[..*i].contains(v))
        {
            return Err(invalid(
                "variants",
                format!("{:?} is listed twice", dup.1.name()),
            ));
        }
        crate::limits::check_episodes("episodes", self.episodes)?;
        crate::limits::check_threads("threads", self.threads)?;
        TrainingConfig {
            seeds: self.seeds.clone(),
            ..TrainingConfig::default()
        }
        .check()
        .map_err(|e| invalid("seeds", e.to_string()))?;
        if self.statistics.resamples == 0 {
            return Err(invalid("statistics.resamples", "must be at least 1".into()));
        }
        let mut variants = Vec::new();
        for &scheme in &self.variants {
            let mut mappo = self.mappo.clone();
            mappo.reward = RewardConfig {
                scheme,
                ..self.mappo.reward
            };
            let checked = mappo.check().map_err(|e| invalid("mappo", e.to_string()))?;
            variants.push((variant_name(scheme), checked));
        }
        for name in &self.baselines {
            builtin(name, &MethodParams::default())?;
            if variants.iter().any(|(variant, _)| variant == name) {
                return Err(invalid(
                    "baselines",
                    format!("{name:?} is also a variant's name"),
                ));
            }
        }
        Ok(Ablation {
            config: self.clone(),
            scenario,
            variants,
        })
    }
}

/// What the ablation reports as it goes: its trainings (variant `index`
/// in configuration order) and its evaluation episodes.
pub trait AblationProgress: Progress + TrainProgress {}

impl<T: Progress + TrainProgress> AblationProgress for T {}

/// One training of an ablation: a variant with a seed.
#[derive(Clone, Debug)]
pub struct VariantTraining {
    /// The variant's method name.
    pub variant: String,
    /// The training seed.
    pub seed: u64,
    /// The training.
    pub trained: Trained,
}

/// The trainings and the evaluation of an ablation.
pub struct AblationResults {
    /// Per variant and seed, variants in configuration order: the training.
    pub trainings: Vec<VariantTraining>,
    /// The evaluation of every variant and baseline on the cell.
    pub evaluation: RunResults,
}

/// Why an ablation failed.
#[derive(Debug, thiserror::Error)]
pub enum AblationError {
    /// A training failed or its folder could not be written.
    #[error("training {variant}: {source}")]
    Train {
        /// The variant.
        variant: String,
        /// The cause.
        source: TrainError,
    },
    /// The evaluation could not run.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// The trainings an ablation needs: every variant with every seed, in
/// configuration order (variants-major).
pub fn ablation_jobs(ablation: &Ablation) -> Vec<(String, u64, ValidMappoConfig)> {
    ablation
        .variants
        .iter()
        .flat_map(|(name, mappo)| {
            ablation
                .config
                .seeds
                .iter()
                .map(move |&seed| (name.clone(), seed, mappo.clone()))
        })
        .collect()
}

/// Trains every variant with every seed (side by side, one per worker
/// thread; a training already in its folder `<out>/<variant>/seed-<s>` is
/// loaded instead) and evaluates all of them and the baselines on the same
/// evaluation seeds.
pub fn run_ablation(
    ablation: &Ablation,
    progress: &dyn AblationProgress,
) -> Result<AblationResults, AblationError> {
    let config = &ablation.config;
    let pool = crate::runner::pool(config.threads)?;
    let jobs = ablation_jobs(ablation);
    let trainings = pool.install(|| {
        jobs.par_iter()
            .enumerate()
            .map(|(index, (name, seed, mappo))| {
                let spec = TrainSpec {
                    learner: LearnerConfig::Mappo(mappo.clone()),
                    scenario: ablation.scenario,
                    seed: *seed,
                };
                let dir = seed_dir(&config.out.join(name), *seed);
                let trained = train_cell(&dir, &spec, &mut |point| progress.point(index, point))
                    .map_err(|source| AblationError::Train {
                        variant: format!("{name} (seed {seed})"),
                        source,
                    })?;
                progress.trained(index, &trained);
                Ok(VariantTraining {
                    variant: name.clone(),
                    seed: *seed,
                    trained,
                })
            })
            .collect::<Result<Vec<_>, AblationError>>()
    })?;
    let mut methods: Vec<MethodRun> = trainings
        .iter()
        .map(|t| {
            let models = vec![(config.out.join(&t.variant), t.trained.model.clone())];
            let method = LearnedMethod::from_models(&t.variant, models, config.sampling);
            MethodRun::learned(Box::new(method), t.seed)
        })
        .collect();
    for name in &config.baselines {
        let method = builtin(name, &MethodParams::default()).map_err(ConfigError::from)?;
        methods.push(MethodRun::planner(method));
    }
    let mut names: Vec<String> = Vec::new();
    for run in &methods {
        if !names.contains(&run.name()) {
            names.push(run.name());
        }
    }
    let experiment = Experiment {
        config: ExperimentConfig {
            name: config.name.clone(),
            rules: config.rules.clone(),
            spiders: vec![config.spiders],
            flies: vec![config.flies],
            reference: names[0].clone(),
            extra_references: Vec::new(),
            methods: names,
            episodes: config.episodes,
            seed: config.eval_seed,
            threads: config.threads,
            out: config.out.clone(),
            reward: config.score,
            params: MethodParams::default(),
            optimum: OptimumConfig {
                enabled: false,
                ..OptimumConfig::default()
            },
            training: TrainingConfig {
                seeds: config.seeds.clone(),
                ..TrainingConfig::default()
            },
            statistics: config.statistics,
        },
        rules: *ablation.scenario.rules(),
        scenarios: vec![ablation.scenario],
        methods,
        trainings: Vec::new(),
    };
    let evaluation = run(&experiment, progress)?;
    Ok(AblationResults {
        trainings,
        evaluation,
    })
}

/// Writes the ablation's run folder: `config.toml`, `results.csv` (a row
/// per method run), `results.json`, `curve_<variant>_seed-<s>.csv` (every
/// training's curve), Fig. 3 (`fig3_reward` and `fig3_length`, SVG and PNG:
/// the mean curve over seeds with its band) and `report.md` with Table I
/// (means over seeds with seed-level intervals) and the ordering, decided
/// by paired seed-level intervals. Each model stays in its training folder.
pub fn write_ablation(
    dir: &Path,
    ablation: &Ablation,
    results: &AblationResults,
    wall_seconds: f64,
) -> Result<Vec<PathBuf>, OutputError> {
    fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.to_owned(),
        source,
    })?;
    let mut written = Vec::new();
    let put = |written: &mut Vec<PathBuf>, name: &str, contents: &str| {
        written.push(PathBuf::from(name));
        crate::output::write(dir.join(name), contents)
    };
    put(&mut written, "config.toml", &ablation.config.to_toml())?;
    let evaluation = &results.evaluation;
    let cells: Vec<_> = evaluation.cells.iter().map(|c| c.result.clone()).collect();
    let bootstrap = &ablation.config.statistics;
    let summaries = seed_summaries(evaluation, bootstrap);
    let paired: Vec<PairedDiff> = evaluation
        .methods
        .iter()
        .flat_map(|reference| paired_lengths(evaluation, reference, bootstrap))
        .collect();
    put(&mut written, "results.csv", &csv(&cells)?)?;
    let trainings: Vec<_> = results
        .trainings
        .iter()
        .map(|t| {
            serde_json::json!({
                "method": t.variant,
                "seed": t.seed,
                "steps": t.trained.curve.last().map_or(0, |p| p.steps),
                "wall_seconds": t.trained.wall_seconds,
                "cpu_seconds": t.trained.cpu_seconds,
            })
        })
        .collect();
    let json = serde_json::json!({
        "cells": cells,
        "summaries": summaries,
        "paired": paired,
        "trainings": trainings,
    });
    put(
        &mut written,
        "results.json",
        &serde_json::to_string_pretty(&json).expect("results always serialise"),
    )?;
    for t in &results.trainings {
        let file = format!("curve_{}_seed-{}.csv", t.variant, t.seed);
        let path = dir.join(&file);
        write_curve(&path, &t.trained.curve).map_err(|e| OutputError::Io {
            path,
            source: std::io::Error::other(e.to_string()),
        })?;
        written.push(PathBuf::from(file));
    }
    let figures = write_fig3(dir, ablation, results)?;
    written.extend(figures.iter().map(|(_, f)| PathBuf::from(f)));
    let md = report(
        ablation,
        results,
        &summaries,
        &paired,
        wall_seconds,
        &figures,
    );
    put(&mut written, "report.md", &md)?;
    Ok(written)
}

/// One learning-curve figure.
struct CurveSpec {
    stem: &'static str,
    title: &'static str,
    y_label: &'static str,
    value: fn(&CurvePoint) -> Option<f32>,
}

const FIG3: [CurveSpec; 2] = [
    CurveSpec {
        stem: "fig3_reward",
        title: "Mean episode reward during training (each variant's own reward; mean over seeds)",
        y_label: "mean episode reward (last 100 episodes)",
        value: |p| p.mean_reward,
    },
    CurveSpec {
        stem: "fig3_length",
        title: "Mean episode length during training (mean over seeds)",
        y_label: "mean episode length (steps, last 100 episodes)",
        value: |p| p.mean_length,
    },
];

/// The mean over seeds of a variant's curves at each update, with a 95%
/// normal band over the seeds still training at that update (early
/// stopping ends seeds at different steps).
fn mean_curve(curves: &[&[CurvePoint]], value: fn(&CurvePoint) -> Option<f32>) -> Vec<Point> {
    let longest = curves.iter().map(|c| c.len()).max().unwrap_or(0);
    (0..longest)
        .filter_map(|i| {
            let here: Vec<(u64, f64)> = curves
                .iter()
                .filter_map(|c| c.get(i))
                .filter_map(|p| value(p).map(|v| (p.steps, f64::from(v))))
                .collect();
            let (steps, _) = *here.first()?;
            let values: Vec<f64> = here.iter().map(|(_, v)| *v).collect();
            let e = crate::stats::Estimate::of(&values);
            Some(Point::new(steps as f64, e.mean, e.ci95))
        })
        .collect()
}

fn write_fig3(
    dir: &Path,
    ablation: &Ablation,
    results: &AblationResults,
) -> Result<Vec<(&'static str, String)>, OutputError> {
    let mut written = Vec::new();
    for spec in &FIG3 {
        let series = ablation
            .variants
            .iter()
            .map(|(name, _)| {
                let curves: Vec<&[CurvePoint]> = results
                    .trainings
                    .iter()
                    .filter(|t| t.variant == *name)
                    .map(|t| t.trained.curve.as_slice())
                    .collect();
                Series::new(name.clone(), mean_curve(&curves, spec.value))
            })
            .collect();
        let figure = Figure {
            title: spec.title.into(),
            x_label: "environment steps".into(),
            y_label: spec.y_label.into(),
            panels: vec![Panel::new(
                format!(
                    "{} spiders × {} flies",
                    ablation.config.spiders, ablation.config.flies
                ),
                series,
            )],
            columns: 1,
            log_y: false,
            share_y: true,
            panel_size: (720, 420),
        };
        let stem = dir.join(spec.stem);
        write_both(&figure, &stem).map_err(|e| OutputError::Figure {
            path: stem.clone(),
            why: e.to_string(),
        })?;
        written.push((spec.title, format!("{}.png", spec.stem)));
        written.push((spec.title, format!("{}.svg", spec.stem)));
    }
    Ok(written)
}

/// Whether consecutive variants are ordered `a < b` (shorter), decided by
/// the seed-level interval of their difference.
fn ordering(paired: &[PairedDiff], a: &str, b: &str) -> Option<&'static str> {
    let d = paired.iter().find(|d| d.method == a && d.reference == b)?;
    let (low, high) = d
        .seed_interval
        .map_or((d.mean - d.ci95, d.mean + d.ci95), |i| (i.low, i.high));
    Some(if high < 0.0 {
        "shorter"
    } else if low > 0.0 {
        "longer"
    } else {
        "not distinguishable"
    })
}

fn report(
    ablation: &Ablation,
    results: &AblationResults,
    summaries: &[SeedSummary],
    paired: &[PairedDiff],
    wall_seconds: f64,
    figures: &[(&'static str, String)],
) -> String {
    let c = &ablation.config;
    let mut md = String::new();
    let _ = writeln!(md, "# Ablation: {}\n", c.name);
    let _ = writeln!(
        md,
        "MAPPO on {} spiders × {} flies ({} rules), one variant per reward scheme, each \
         trained once per training seed ({}); every model evaluated on the same {} episodes \
         (seed {}, {} actions), scored with the `{}` reward. Wall time {:.0} s. Learned \
         figures are means over seeds with `[low, high]`, their 95% percentile-bootstrap \
         interval over seeds ({} resamples); `±` is the interval over episodes.\n",
        c.spiders,
        c.flies,
        crate::runner::label_of(&c.rules),
        c.seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        c.episodes,
        c.eval_seed,
        match c.sampling {
            Sampling::Greedy => "greedy",
            Sampling::Stochastic => "sampled",
        },
        c.score.scheme.name(),
        wall_seconds,
        c.statistics.resamples
    );
    let _ = writeln!(md, "## Table I\n");
    let _ = writeln!(
        md,
        "| method | mean reward | mean episode length | episode-level ± | capture rate | trained steps (mean over seeds) | training time (sum) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for method in &results.evaluation.methods {
        let Some(s) = summary_of(summaries, method, c.spiders, c.flies) else {
            continue;
        };
        let mine: Vec<&VariantTraining> = results
            .trainings
            .iter()
            .filter(|t| t.variant == *method)
            .collect();
        let (steps, time) = if mine.is_empty() {
            ("–".into(), "–".into())
        } else {
            let steps: u64 = mine
                .iter()
                .map(|t| t.trained.curve.last().map_or(0, |p| p.steps))
                .sum();
            let time: f64 = mine.iter().map(|t| t.trained.wall_seconds).sum();
            (
                format!("{:.0}", steps as f64 / mine.len() as f64),
                format!("{time:.0} s"),
            )
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | ± {:.2} | {:.1}% | {steps} | {time} |",
            method,
            s.reward.format(2),
            s.length.format(2),
            s.length.episode_ci95,
            100.0 * s.capture_rate
        );
    }
    let _ = writeln!(md);
    let names: Vec<&str> = ablation.variants.iter().map(|(n, _)| n.as_str()).collect();
    let steps: Vec<(String, Option<&'static str>)> = names
        .windows(2)
        .map(|w| {
            (
                format!("`{}` against `{}`", w[0], w[1]),
                ordering(paired, w[0], w[1]),
            )
        })
        .collect();
    let holds = steps.iter().all(|(_, o)| *o == Some("shorter"));
    let _ = writeln!(
        md,
        "Ordering by mean episode length (configuration order {}): **{}**, each step decided \
         by the 95% interval over training seeds of the paired difference in episode length \
         (bootstrap, independent trainings resampled per variant): {}.\n",
        names.join(" < "),
        if holds { "holds" } else { "does not hold" },
        steps
            .iter()
            .map(|(pair, o)| format!("{pair} {}", o.unwrap_or("not compared")))
            .collect::<Vec<_>>()
            .join("; ")
    );
    let reference = &results.evaluation.methods[0];
    let _ = writeln!(md, "## Paired comparison against {reference}\n");
    let _ = writeln!(
        md,
        "Mean per-episode difference in episode length (method − reference) on the same \
         initial states, with its 95% interval over training seeds (and over episodes); \
         significant: p < 0.05, one test per method on the one cell (the tests of the \
         grid's report).\n"
    );
    let _ = writeln!(
        md,
        "| method | difference | over seeds | over episodes | p | significant |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for d in paired.iter().filter(|d| d.reference == *reference) {
        let _ = writeln!(
            md,
            "| {} | {:+.2} | {} | ± {:.2} | {:.2e} | {} |",
            d.method,
            d.mean,
            d.seed_interval
                .map_or("–".into(), |i| format!("[{:+.2}, {:+.2}]", i.low, i.high)),
            d.ci95,
            d.p_value,
            if d.significant { "yes" } else { "no" }
        );
    }
    let _ = writeln!(md, "\n## Fig. 3: learning curves\n");
    for (title, file) in figures.iter().filter(|(_, f)| f.ends_with(".png")) {
        let _ = writeln!(md, "![{title}]({file})\n");
    }
    md
}
