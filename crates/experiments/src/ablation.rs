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
use pursuit_learn::mappo::{MappoConfig, Sampling, ValidMappoConfig};
use pursuit_plot::{Figure, Panel, Point, Series, write_both};
use pursuit_reward::{RewardConfig, Scheme};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, Experiment, ExperimentConfig, OptimumConfig};
use crate::learned::LearnedMethod;
use crate::learners::TrainingConfig;
use crate::method::{Method, MethodParams, builtin};
use crate::output::OutputError;
use crate::report::{PairedDiff, csv, paired_lengths};
use crate::runner::{Progress, RunResults, run};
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
    /// Training seed, the same for every variant.
    pub seed: u64,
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
            seed: 1,
            episodes: 1000,
            eval_seed: 2024,
            sampling: Sampling::Greedy,
            score: RewardConfig::default(),
            threads: 0,
            out: PathBuf::from("runs/ablation"),
            mappo: MappoConfig::default(),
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
    /// Parses a configuration file's text.
    pub fn from_toml(text: &str) -> Result<AblationConfig, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Toml(e.to_string()))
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
        if self.episodes == 0 {
            return Err(invalid("episodes", "must be at least 1".into()));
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

/// The trainings and the evaluation of an ablation.
pub struct AblationResults {
    /// Per variant, in configuration order: its method name and training.
    pub trainings: Vec<(String, Trained)>,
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

/// Trains every variant (side by side, one per worker thread; a variant
/// already trained in its folder under `config.out` is loaded instead) and
/// evaluates all of them and the baselines on the same seeds.
pub fn run_ablation(
    ablation: &Ablation,
    progress: &dyn AblationProgress,
) -> Result<AblationResults, AblationError> {
    let config = &ablation.config;
    let pool = crate::runner::pool(config.threads)?;
    let trainings = pool.install(|| {
        ablation
            .variants
            .par_iter()
            .enumerate()
            .map(|(index, (name, mappo))| {
                let spec = TrainSpec {
                    learner: LearnerConfig::Mappo(mappo.clone()),
                    scenario: ablation.scenario,
                    seed: config.seed,
                };
                let trained = train_cell(&config.out.join(name), &spec, &mut |point| {
                    progress.point(index, point)
                })
                .map_err(|source| AblationError::Train {
                    variant: name.clone(),
                    source,
                })?;
                progress.trained(index, &trained);
                Ok((name.clone(), trained))
            })
            .collect::<Result<Vec<_>, AblationError>>()
    })?;
    let mut methods: Vec<Box<dyn Method>> = trainings
        .iter()
        .map(|(name, trained)| {
            let models = vec![(config.out.join(name), trained.model.clone())];
            Box::new(LearnedMethod::from_models(name, models, config.sampling)) as Box<dyn Method>
        })
        .collect();
    for name in &config.baselines {
        methods.push(builtin(name, &MethodParams::default()).map_err(ConfigError::from)?);
    }
    let names: Vec<String> = methods.iter().map(|m| m.name()).collect();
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
            training: TrainingConfig::default(),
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

/// Writes the ablation's run folder: `config.toml`, `results.csv`,
/// `results.json`, `curves.csv` (every variant's curve), Fig. 3
/// (`fig3_reward` and `fig3_length`, SVG and PNG) and `report.md` with
/// Table I. Each variant's model and curve stay in its training folder.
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
        let path = dir.join(name);
        fs::write(&path, contents).map_err(|source| OutputError::Io { path, source })
    };
    put(&mut written, "config.toml", &ablation.config.to_toml())?;
    let cells: Vec<_> = results
        .evaluation
        .cells
        .iter()
        .map(|c| c.result.clone())
        .collect();
    let reference = &results.evaluation.methods[0];
    let paired = paired_lengths(&results.evaluation, reference);
    put(&mut written, "results.csv", &csv(&cells)?)?;
    let trainings: Vec<_> = results
        .trainings
        .iter()
        .map(|(name, t)| {
            serde_json::json!({
                "method": name,
                "steps": t.curve.last().map_or(0, |p| p.steps),
                "wall_seconds": t.wall_seconds,
            })
        })
        .collect();
    let json = serde_json::json!({ "cells": cells, "paired": paired, "trainings": trainings });
    put(
        &mut written,
        "results.json",
        &serde_json::to_string_pretty(&json).expect("results always serialise"),
    )?;
    for (name, trained) in &results.trainings {
        let file = format!("curve_{name}.csv");
        let path = dir.join(&file);
        write_curve(&path, &trained.curve).map_err(|e| OutputError::Io {
            path,
            source: std::io::Error::other(e.to_string()),
        })?;
        written.push(PathBuf::from(file));
    }
    let figures = write_fig3(dir, ablation, results)?;
    written.extend(figures.iter().map(|(_, f)| PathBuf::from(f)));
    let md = report(ablation, results, &paired, wall_seconds, &figures);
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
        title: "Mean episode reward during training (each variant's own reward)",
        y_label: "mean episode reward (last 100 episodes)",
        value: |p| p.mean_reward,
    },
    CurveSpec {
        stem: "fig3_length",
        title: "Mean episode length during training",
        y_label: "mean episode length (steps, last 100 episodes)",
        value: |p| p.mean_length,
    },
];

fn write_fig3(
    dir: &Path,
    ablation: &Ablation,
    results: &AblationResults,
) -> Result<Vec<(&'static str, String)>, OutputError> {
    let mut written = Vec::new();
    for spec in &FIG3 {
        let series = results
            .trainings
            .iter()
            .map(|(name, trained)| {
                let points = trained
                    .curve
                    .iter()
                    .filter_map(|p| {
                        (spec.value)(p).map(|v| Point::new(p.steps as f64, f64::from(v), 0.0))
                    })
                    .collect();
                Series::new(name.clone(), points)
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

fn report(
    ablation: &Ablation,
    results: &AblationResults,
    paired: &[PairedDiff],
    wall_seconds: f64,
    figures: &[(&'static str, String)],
) -> String {
    let c = &ablation.config;
    let mut md = String::new();
    let _ = writeln!(md, "# Ablation: {}\n", c.name);
    let _ = writeln!(
        md,
        "MAPPO on {} spiders × {} flies ({} rules), one variant per reward scheme, \
         training seed {}; every method evaluated on the same {} episodes (seed {}, {} actions), \
         scored with the `{}` reward. Wall time {:.0} s.\n",
        c.spiders,
        c.flies,
        crate::runner::label_of(&c.rules),
        c.seed,
        c.episodes,
        c.eval_seed,
        match c.sampling {
            Sampling::Greedy => "greedy",
            Sampling::Stochastic => "sampled",
        },
        c.score.scheme.name(),
        wall_seconds
    );
    let _ = writeln!(md, "## Table I\n");
    let _ = writeln!(
        md,
        "| method | mean reward ± 95% CI | mean episode length ± 95% CI | capture rate | trained steps | training time |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for cell in &results.evaluation.cells {
        let r = &cell.result;
        let training = results.trainings.iter().find(|(n, _)| *n == r.method);
        let (steps, time) = match training {
            Some((_, t)) => (
                t.curve.last().map_or(0, |p| p.steps).to_string(),
                format!("{:.0} s", t.wall_seconds),
            ),
            None => ("–".into(), "–".into()),
        };
        let _ = writeln!(
            md,
            "| {} | {:.2} ± {:.2} | {:.2} ± {:.2} | {:.1}% | {steps} | {time} |",
            r.method,
            r.mean_reward,
            r.ci95_reward,
            r.mean_length,
            r.ci95_length,
            100.0 * r.capture_rate
        );
    }
    let _ = writeln!(md);
    let lengths: Vec<(String, f64)> = results
        .evaluation
        .cells
        .iter()
        .filter(|cell| {
            results
                .trainings
                .iter()
                .any(|(n, _)| *n == cell.result.method)
        })
        .map(|cell| (cell.result.method.clone(), cell.result.mean_length))
        .collect();
    let ordered = lengths.windows(2).all(|w| w[0].1 <= w[1].1);
    let _ = writeln!(
        md,
        "Ordering by mean episode length (configuration order {}): {}.\n",
        lengths
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(" ≤ "),
        if ordered { "holds" } else { "does not hold" }
    );
    let _ = writeln!(
        md,
        "## Paired comparison against {}\n",
        results.evaluation.methods[0]
    );
    let _ = writeln!(
        md,
        "Mean per-episode difference in episode length (method − reference) on the same initial states, with its 95% CI.\n"
    );
    let _ = writeln!(md, "| method | difference ± 95% CI | significant |");
    let _ = writeln!(md, "|---|---|---|");
    for d in paired {
        let _ = writeln!(
            md,
            "| {} | {:+.2} ± {:.2} | {} |",
            d.method,
            d.mean,
            d.ci95,
            if d.significant() { "yes" } else { "no" }
        );
    }
    let _ = writeln!(md, "\n## Fig. 3: learning curves\n");
    for (title, file) in figures.iter().filter(|(_, f)| f.ends_with(".png")) {
        let _ = writeln!(md, "![{title}]({file})\n");
    }
    md
}
