//! Training a learner on one cell into a folder: the model, its learning
//! curve and a description of the training, so that a later run can tell a
//! finished training from one it still has to do.
//!
//! A training folder holds
//! - `train.toml`: what was trained (learner and its configuration, cell,
//!   rules, seed, and the code's semantic versions,
//!   `pursuit_learn::Versions`); two trainings with equal descriptions give
//!   equal models;
//! - `model/`: the model folder (`model.bpk`, `model.toml`) that
//!   [`LearnedMethod`](crate::LearnedMethod) and `cargo xtask eval --model`
//!   load: the best model by the early-stopping criterion (the highest mean
//!   training episode reward; `pursuit_learn::Training`);
//! - `last/`: the model folder of the last model (for resuming, and to
//!   measure what training past the best did);
//! - `curve.csv`: one row per update (environment steps, mean episode
//!   reward and length, capture rate, losses, entropy, timing);
//! - `timing.json`: the wall time and where it went, the step of the best
//!   model, the steps of each fly count, and the SIMD level of Burn's
//!   kernels on the machine that trained it ([`pursuit_learn::kernels`]:
//!   not part of the description, so models trained elsewhere are reused,
//!   but reported, since this machine would train other ones).

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use pursuit_env::{RulesFile, Scenario};
use pursuit_learn::dqn::{self, DqnConfig, ValidDqnConfig};
use pursuit_learn::mappo::{self, Architecture, MappoConfig, ValidMappoConfig};
use pursuit_learn::{CurvePoint, LearnError, Timing, Versions};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::learned::{LearnedModel, Learner};
use crate::output::write_atomic;

/// What to train on a cell.
#[derive(Clone, Debug, PartialEq)]
pub enum LearnerConfig {
    /// MAPPO with this configuration.
    Mappo(ValidMappoConfig),
    /// Independent DQN with this configuration.
    Dqn(ValidDqnConfig),
}

impl LearnerConfig {
    /// The learner.
    pub fn learner(&self) -> Learner {
        match self {
            LearnerConfig::Mappo(_) => Learner::Mappo,
            LearnerConfig::Dqn(_) => Learner::Dqn,
        }
    }
}

/// One training: a learner on a cell with a seed.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainSpec {
    /// The learner and its configuration.
    pub learner: LearnerConfig,
    /// The cell and its rules.
    pub scenario: Scenario,
    /// The training seed (disjoint from evaluation seeds by construction:
    /// training episodes draw from generators tagged differently).
    pub seed: u64,
}

/// What `train.toml` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrainFile {
    algorithm: String,
    spiders: usize,
    flies: usize,
    seed: u64,
    /// The code's semantic versions: a folder trained by code that meant
    /// something else is trained again, never reused.
    versions: Versions,
    rules: RulesFile,
    #[serde(skip_serializing_if = "Option::is_none")]
    mappo: Option<MappoConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    dqn: Option<DqnConfig>,
}

impl TrainSpec {
    /// The description written to `train.toml`.
    pub fn to_toml(&self) -> String {
        let (mappo, dqn) = match &self.learner {
            LearnerConfig::Mappo(config) => (Some(config.get().clone()), None),
            LearnerConfig::Dqn(config) => (None, Some(config.get().clone())),
        };
        let file = TrainFile {
            algorithm: self.learner.learner().name().into(),
            spiders: self.scenario.spiders(),
            flies: self.scenario.flies(),
            seed: self.seed,
            versions: Versions::CURRENT,
            rules: RulesFile::from(*self.scenario.rules()),
            mappo,
            dqn,
        };
        toml::to_string(&file).expect("training descriptions serialise")
    }
}

/// What a series of trainings reports as it goes; nothing by default.
pub trait TrainProgress: Sync {
    /// Training `index` finished an update.
    fn point(&self, _index: usize, _point: &CurvePoint) {}
    /// Training `index` finished, or was found already done.
    fn trained(&self, _index: usize, _trained: &Trained) {}
}

/// A finished training.
#[derive(Clone, Debug)]
pub struct Trained {
    /// The best model by the early-stopping criterion (`model/`), the one
    /// evaluated by default.
    pub model: LearnedModel,
    /// Environment steps at `model`.
    pub best_step: u64,
    /// The model at the end of the training (`last/`).
    pub last: LearnedModel,
    /// Environment steps with each fly count, as `(flies, steps)`
    /// (`pursuit_learn::Training::steps_per_fly_count`).
    pub steps_per_fly_count: Vec<(usize, u64)>,
    /// Its learning curve, one point per update.
    pub curve: Vec<CurvePoint>,
    /// Wall time of the training in seconds (of the original run when reused).
    pub wall_seconds: f64,
    /// CPU time of the training's thread in seconds (of the original run
    /// when reused); `None` for folders written before it was recorded and
    /// where the platform has no thread CPU clock. A training runs on one
    /// thread, so `cpu_seconds / wall_seconds` is the share of a core it had.
    pub cpu_seconds: Option<f64>,
    /// Whether the folder already held this training, which was loaded
    /// instead of trained again.
    pub reused: bool,
    /// The SIMD level of Burn's kernels where it was trained
    /// ([`pursuit_learn::kernels`]); `None` for folders written before
    /// the level was recorded.
    pub kernels: Option<String>,
}

impl Trained {
    /// The kernel level it was trained at, where that is not `here`
    /// ([`pursuit_learn::kernels`]); `None` when it is, and for a folder
    /// that predates the record (unknown is not different).
    pub fn other_kernels(&self, here: &str) -> Option<&str> {
        other_level(self.kernels.as_deref(), here)
    }
}

/// `recorded`, where it is a kernel level other than `here`.
pub(crate) fn other_level<'a>(recorded: Option<&'a str>, here: &str) -> Option<&'a str> {
    recorded.filter(|level| *level != here)
}

/// Why a training folder could not be written or read back.
#[derive(Debug, Error)]
pub enum TrainError {
    /// The learner failed (configuration, environment, model files).
    #[error(transparent)]
    Learn(#[from] LearnError),
    /// A file could not be written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The learning curve could not be written or read.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: csv::Error,
    },
    /// `curve.csv` holds no point (a training always makes at least one).
    #[error("{}: the learning curve has no rows", path.display())]
    EmptyCurve {
        /// The file.
        path: PathBuf,
    },
    /// `timing.json` could not be read.
    #[error("{}: {why}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
}

/// The files of a training folder.
pub const TRAIN_FILE: &str = "train.toml";
/// The model folder inside a training folder: the best model.
pub const MODEL_DIR: &str = "model";
/// The last model's folder inside a training folder.
pub const LAST_DIR: &str = "last";
/// The learning curve inside a training folder.
pub const CURVE_FILE: &str = "curve.csv";
const TIMING_FILE: &str = "timing.json";

/// Trains `spec` into `dir`, or loads it from there if `dir` already holds
/// exactly this training (same description, model and curve present): an
/// interrupted series of trainings resumes where it stopped. A folder that
/// holds a different training is overwritten.
///
/// `progress` sees every curve point of a new training; nothing here prints.
pub fn train_cell(
    dir: &Path,
    spec: &TrainSpec,
    progress: &mut dyn FnMut(&CurvePoint),
) -> Result<Trained, TrainError> {
    let description = spec.to_toml();
    if let Some(trained) = reuse(dir, spec, &description)? {
        return Ok(trained);
    }
    fs::create_dir_all(dir).map_err(|source| io(dir, source))?;
    // The description goes last: a folder without it is never reused.
    let train_path = dir.join(TRAIN_FILE);
    if train_path.exists() {
        fs::remove_file(&train_path).map_err(|source| io(&train_path, source))?;
    }
    // Until the description is written, nothing in the folder is served.
    crate::lock::mark_incomplete(dir, "a training").map_err(|source| io(dir, source))?;
    let (start, cpu_start) = (Instant::now(), crate::thread_cpu_seconds());
    let progress = &mut |point: &CurvePoint| {
        pursuit_fault::point("training-update");
        progress(point);
    };
    let (model, last, best_step, steps_per_fly_count, curve) = match &spec.learner {
        LearnerConfig::Mappo(config) if config.architecture == Architecture::Set => {
            let t = mappo::set::train(config, spec.scenario, spec.seed, progress)?;
            t.best.save(dir.join(MODEL_DIR))?;
            t.last.save(dir.join(LAST_DIR))?;
            let (best, last) = (
                LearnedModel::MappoSet(Box::new(t.best)),
                LearnedModel::MappoSet(Box::new(t.last)),
            );
            (best, last, t.best_step, t.steps_per_fly_count, t.curve)
        }
        LearnerConfig::Mappo(config) => {
            let t = mappo::train(config, spec.scenario, spec.seed, progress)?;
            t.best.save(dir.join(MODEL_DIR))?;
            t.last.save(dir.join(LAST_DIR))?;
            let (best, last) = (LearnedModel::Mappo(t.best), LearnedModel::Mappo(t.last));
            (best, last, t.best_step, t.steps_per_fly_count, t.curve)
        }
        LearnerConfig::Dqn(config) => {
            let t = dqn::train(config, spec.scenario, spec.seed, progress)?;
            t.best.save(dir.join(MODEL_DIR))?;
            t.last.save(dir.join(LAST_DIR))?;
            let (best, last) = (LearnedModel::Dqn(t.best), LearnedModel::Dqn(t.last));
            (best, last, t.best_step, t.steps_per_fly_count, t.curve)
        }
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    let cpu_seconds = cpu_start
        .zip(crate::thread_cpu_seconds())
        .map(|(a, b)| b - a);
    write_curve(&dir.join(CURVE_FILE), &curve)?;
    let kernels = pursuit_learn::kernels();
    let timing = TimingFile {
        wall_seconds,
        best_step,
        steps_per_fly_count: steps_per_fly_count.clone(),
        timing: curve.last().map(|p| p.timing).unwrap_or_default(),
        kernels: Some(kernels.clone()),
        cpu_seconds,
    };
    let timing_path = dir.join(TIMING_FILE);
    let timing = serde_json::to_string_pretty(&timing).expect("timings serialise");
    write_atomic(&timing_path, timing.as_bytes()).map_err(|source| io(&timing_path, source))?;
    pursuit_fault::point("training-written-undescribed");
    write_atomic(&train_path, description.as_bytes()).map_err(|source| io(&train_path, source))?;
    crate::lock::mark_complete(dir).map_err(|source| io(dir, source))?;
    Ok(Trained {
        model,
        best_step,
        last,
        steps_per_fly_count,
        curve,
        wall_seconds,
        cpu_seconds,
        reused: false,
        kernels: Some(kernels),
    })
}

#[derive(Serialize, Deserialize)]
struct TimingFile {
    wall_seconds: f64,
    /// Environment steps at the best model (`model/`).
    best_step: u64,
    /// `(flies, steps)` for each fly count trained on.
    steps_per_fly_count: Vec<(usize, u64)>,
    timing: Timing,
    /// [`pursuit_learn::kernels`] of the training machine; absent in
    /// folders written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kernels: Option<String>,
    /// CPU time of the training's thread; absent in folders written
    /// before it was recorded, or where the platform has no thread clock.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cpu_seconds: Option<f64>,
}

/// The training in `dir`, if it is complete and described exactly as
/// `description`. A described folder whose files do not read back (a model
/// folder of another format, files that fail their checksums) is trained
/// again: that is how a rerun repairs a damaged folder.
/// The training of `spec` in `dir` if the folder holds it, complete: what
/// [`train_cell`] would load instead of training; `None` otherwise.
pub(crate) fn load_cell(dir: &Path, spec: &TrainSpec) -> Result<Option<Trained>, TrainError> {
    reuse(dir, spec, &spec.to_toml())
}

fn reuse(dir: &Path, spec: &TrainSpec, description: &str) -> Result<Option<Trained>, TrainError> {
    let train_path = dir.join(TRAIN_FILE);
    match fs::read_to_string(&train_path) {
        Ok(existing) if existing == description => {}
        _ => return Ok(None),
    }
    if dir.join(crate::INCOMPLETE_FILE).exists() {
        return Ok(None);
    }
    Ok(read_trained(dir, spec).ok())
}

fn read_trained(dir: &Path, spec: &TrainSpec) -> Result<Trained, TrainError> {
    let timing_path = dir.join(TIMING_FILE);
    let timing: TimingFile = fs::read_to_string(&timing_path)
        .map_err(|source| io(&timing_path, source))
        .and_then(|text| {
            serde_json::from_str(&text).map_err(|e| TrainError::Json {
                path: timing_path.clone(),
                why: e.to_string(),
            })
        })?;
    let curve = read_curve(&dir.join(CURVE_FILE))?;
    let model = LearnedModel::load(spec.learner.learner(), &dir.join(MODEL_DIR))?;
    let last = LearnedModel::load(spec.learner.learner(), &dir.join(LAST_DIR))?;
    Ok(Trained {
        model,
        best_step: timing.best_step,
        last,
        steps_per_fly_count: timing.steps_per_fly_count,
        curve,
        wall_seconds: timing.wall_seconds,
        cpu_seconds: timing.cpu_seconds,
        reused: true,
        kernels: timing.kernels,
    })
}

/// One row of `curve.csv`: a [`CurvePoint`] flattened.
#[derive(Serialize, Deserialize)]
struct CurveRow {
    steps: u64,
    updates: u64,
    episodes: u64,
    mean_reward: Option<f32>,
    mean_length: Option<f32>,
    capture_rate: Option<f32>,
    policy_loss: f32,
    value_loss: f32,
    entropy: f32,
    rollout_secs: f64,
    inference_secs: f64,
    update_secs: f64,
    steps_per_second: f64,
}

impl From<&CurvePoint> for CurveRow {
    fn from(p: &CurvePoint) -> CurveRow {
        CurveRow {
            steps: p.steps,
            updates: p.updates,
            episodes: p.episodes,
            mean_reward: p.mean_reward,
            mean_length: p.mean_length,
            capture_rate: p.capture_rate,
            policy_loss: p.policy_loss,
            value_loss: p.value_loss,
            entropy: p.entropy,
            rollout_secs: p.timing.rollout_secs,
            inference_secs: p.timing.inference_secs,
            update_secs: p.timing.update_secs,
            steps_per_second: p.timing.steps_per_second,
        }
    }
}

impl From<CurveRow> for CurvePoint {
    fn from(r: CurveRow) -> CurvePoint {
        CurvePoint {
            steps: r.steps,
            updates: r.updates,
            episodes: r.episodes,
            mean_reward: r.mean_reward,
            mean_length: r.mean_length,
            capture_rate: r.capture_rate,
            policy_loss: r.policy_loss,
            value_loss: r.value_loss,
            entropy: r.entropy,
            timing: Timing {
                rollout_secs: r.rollout_secs,
                inference_secs: r.inference_secs,
                update_secs: r.update_secs,
                steps_per_second: r.steps_per_second,
            },
        }
    }
}

/// Writes a learning curve as CSV, one row per point (empty cells where a
/// mean is not yet defined).
pub fn write_curve(path: &Path, curve: &[CurvePoint]) -> Result<(), TrainError> {
    let csv_error = |source| TrainError::Csv {
        path: path.to_owned(),
        source,
    };
    let mut writer = csv::Writer::from_writer(Vec::new());
    for point in curve {
        writer.serialize(CurveRow::from(point)).map_err(csv_error)?;
    }
    let bytes = writer.into_inner().map_err(|e| io(path, e.into_error()))?;
    write_atomic(path, &bytes).map_err(|source| io(path, source))
}

/// Reads a learning curve written by [`write_curve`]; a curve without
/// points (a header alone, or an empty file) is an error.
pub fn read_curve(path: &Path) -> Result<Vec<CurvePoint>, TrainError> {
    let csv_error = |source| TrainError::Csv {
        path: path.to_owned(),
        source,
    };
    let mut reader = csv::Reader::from_path(path).map_err(csv_error)?;
    let curve = reader
        .deserialize::<CurveRow>()
        .map(|row| row.map(CurvePoint::from).map_err(csv_error))
        .collect::<Result<Vec<_>, _>>()?;
    if curve.is_empty() {
        return Err(TrainError::EmptyCurve {
            path: path.to_owned(),
        });
    }
    Ok(curve)
}

fn io(path: &Path, source: std::io::Error) -> TrainError {
    TrainError::Io {
        path: path.to_owned(),
        source,
    }
}
