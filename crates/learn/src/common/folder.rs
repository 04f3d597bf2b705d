//! Model folders, shared by the learners: `model.bpk` (Burn's burnpack
//! weights) beside `model.toml` (a learner's own description type), and the
//! rule that decides whether a model can serve a scenario.

use std::path::{Path, PathBuf};

use burn::module::Module;
use pursuit_env::{Rules, Scenario};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::LearnError;

/// The weights file inside a model folder.
pub const WEIGHTS_FILE: &str = "model.bpk";
/// The description file inside a model folder.
pub const SPEC_FILE: &str = "model.toml";

/// Writes `spec` as `model.toml` and `net` as `model.bpk` into `dir`,
/// creating it if needed.
pub(crate) fn save<M: Module>(
    dir: &Path,
    spec: &impl Serialize,
    net: &M,
) -> Result<(), LearnError> {
    std::fs::create_dir_all(dir).map_err(|source| io(dir, source))?;
    let spec_path = dir.join(SPEC_FILE);
    let text = toml::to_string(spec).map_err(|e| LearnError::ModelToml {
        path: spec_path.clone(),
        message: e.to_string(),
    })?;
    std::fs::write(&spec_path, text).map_err(|source| io(&spec_path, source))?;
    let weights = dir.join(WEIGHTS_FILE);
    net.clone()
        .save_file(&weights)
        .map_err(|e| LearnError::Weights {
            path: weights,
            message: e.to_string(),
        })
}

/// Reads `dir/model.toml` and checks its layout version against `format`
/// (read through `version`).
pub(crate) fn read_spec<S: DeserializeOwned>(
    dir: &Path,
    format: u32,
    version: impl Fn(&S) -> u32,
) -> Result<S, LearnError> {
    let path = dir.join(SPEC_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| missing_or_io(&path, source))?;
    let spec: S = toml::from_str(&text).map_err(|e| LearnError::ModelToml {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let found = version(&spec);
    if found != format {
        return Err(LearnError::ModelToml {
            path,
            message: format!("format {found} is not {format}, the one this crate reads"),
        });
    }
    Ok(spec)
}

/// Loads `dir/model.bpk` into `zeros` (a module of the saved shape).
pub(crate) fn load_weights<M: Module>(dir: &Path, zeros: M) -> Result<M, LearnError> {
    let weights = dir.join(WEIGHTS_FILE);
    if !weights.is_file() {
        return Err(LearnError::MissingModel { path: weights });
    }
    zeros
        .try_load_file(&weights)
        .map_err(|e| LearnError::Weights {
            path: weights,
            message: e.to_string(),
        })
}

/// What a model was trained on, as far as serving other scenarios goes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Trained<'a> {
    /// Spiders of the training scenario.
    pub spiders: usize,
    /// Flies of the training scenario.
    pub flies: usize,
    /// Fly slots of the observation.
    pub max_flies: usize,
    /// The training rules.
    pub rules: &'a Rules,
    /// What the model holds per spider, in words ("actor input").
    pub per_spider: &'static str,
}

/// Whether a model trained on `trained` can serve `scenario`: the same
/// spider count, grid and action set, and no more flies than its fly slots.
/// Other rules (collisions, capture, time limit) may differ: the
/// observations mean the same under them.
pub(crate) fn check_serves(trained: Trained<'_>, scenario: &Scenario) -> Result<(), LearnError> {
    let (a, b) = (trained.rules, scenario.rules());
    let why = if scenario.spiders() != trained.spiders {
        Some(format!(
            "it has one {} per spider for {} spiders, not {}",
            trained.per_spider,
            trained.spiders,
            scenario.spiders()
        ))
    } else if scenario.flies() > trained.max_flies {
        Some(format!(
            "{} flies exceed its {} fly slots (max_flies)",
            scenario.flies(),
            trained.max_flies
        ))
    } else if (a.width, a.height) != (b.width, b.height) {
        Some(format!(
            "it learned a {}×{} grid, not {}×{}",
            a.width, a.height, b.width, b.height
        ))
    } else if a.action_count() != b.action_count() {
        Some(format!(
            "it chooses among {} actions, these rules have {}",
            a.action_count(),
            b.action_count()
        ))
    } else {
        None
    };
    match why {
        None => Ok(()),
        Some(why) => Err(LearnError::Incompatible {
            trained: describe(trained.spiders, trained.flies, a),
            requested: describe(scenario.spiders(), scenario.flies(), b),
            why,
        }),
    }
}

fn describe(spiders: usize, flies: usize, rules: &Rules) -> String {
    format!(
        "{spiders} spiders × {flies} flies on {}×{}",
        rules.width, rules.height
    )
}

fn io(path: &Path, source: std::io::Error) -> LearnError {
    LearnError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn missing_or_io(path: &Path, source: std::io::Error) -> LearnError {
    if source.kind() == std::io::ErrorKind::NotFound {
        LearnError::MissingModel {
            path: PathBuf::from(path),
        }
    } else {
        io(path, source)
    }
}
