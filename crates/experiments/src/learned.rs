//! Learned methods: policies served by models that `pursuit-learn` trained,
//! loaded from model folders.

use std::path::{Path, PathBuf};

use pursuit_env::{Policy, Scenario};
use pursuit_learn::mappo::{MappoModel, Sampling};

use crate::method::{Method, MethodError};

/// The file that marks a model folder.
const MODEL_MARKER: &str = "model.toml";

/// Every model folder at or below `path`, sorted: `path` itself if it holds a
/// `model.toml`, otherwise every folder beneath it that does (so a whole
/// training run folder can be given).
pub fn model_folders(path: &Path) -> Result<Vec<PathBuf>, MethodError> {
    if !path.exists() {
        return Err(MethodError::Other(format!(
            "model path {} does not exist (train one with `cargo xtask train`)",
            path.display()
        )));
    }
    let mut found = Vec::new();
    collect(path, &mut found)
        .map_err(|e| MethodError::Other(format!("reading {}: {e}", path.display())))?;
    if found.is_empty() {
        return Err(MethodError::Other(format!(
            "no model folder (one holding {MODEL_MARKER}) at or below {}",
            path.display()
        )));
    }
    found.sort();
    Ok(found)
}

fn collect(dir: &Path, found: &mut Vec<PathBuf>) -> std::io::Result<()> {
    if dir.join(MODEL_MARKER).is_file() {
        found.push(dir.to_owned());
        return Ok(());
    }
    if dir.is_dir() {
        for entry in std::fs::read_dir(dir)? {
            let entry = entry?;
            if entry.file_type()?.is_dir() {
                collect(&entry.path(), found)?;
            }
        }
    }
    Ok(())
}

/// MAPPO as a method: a set of trained models, each serving the scenarios
/// its description allows; a scenario goes to the model trained on exactly
/// its shape if there is one, else to the first that can serve it.
pub struct MappoMethod {
    name: String,
    models: Vec<(PathBuf, MappoModel)>,
    sampling: Sampling,
}

impl MappoMethod {
    /// Loads every model folder at or below each of `paths` (see [`model_folders`]).
    pub fn load(
        name: impl Into<String>,
        paths: &[PathBuf],
        sampling: Sampling,
    ) -> Result<MappoMethod, MethodError> {
        let name = name.into();
        let mut models = Vec::new();
        for path in paths {
            for dir in model_folders(path)? {
                let model = MappoModel::load(&dir).map_err(|e| {
                    MethodError::Other(format!("{name}: loading {}: {e}", dir.display()))
                })?;
                models.push((dir, model));
            }
        }
        Ok(MappoMethod::from_models(name, models, sampling))
    }

    /// A method over models already in memory, each with the folder it came
    /// from (used in messages only).
    pub fn from_models(
        name: impl Into<String>,
        models: Vec<(PathBuf, MappoModel)>,
        sampling: Sampling,
    ) -> MappoMethod {
        MappoMethod {
            name: name.into(),
            models,
            sampling,
        }
    }

    /// The model that serves `scenario`: the one trained on its exact shape,
    /// else the first whose description accepts it.
    fn model_for(&self, scenario: &Scenario) -> Result<&MappoModel, MethodError> {
        let exact = self.models.iter().find(|(_, m)| {
            m.spec.spiders == scenario.spiders()
                && m.spec.flies == scenario.flies()
                && m.spec.check(scenario).is_ok()
        });
        if let Some((_, model)) = exact {
            return Ok(model);
        }
        let mut reasons = Vec::new();
        for (dir, model) in &self.models {
            match model.spec.check(scenario) {
                Ok(()) => return Ok(model),
                Err(e) => reasons.push(format!("{}: {e}", dir.display())),
            }
        }
        Err(MethodError::Unsupported {
            method: self.name.clone(),
            spiders: scenario.spiders(),
            flies: scenario.flies(),
            why: if reasons.is_empty() {
                "no model was given".into()
            } else {
                reasons.join("; ")
            },
        })
    }
}

impl Method for MappoMethod {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn policy(&self, scenario: &Scenario) -> Result<Box<dyn Policy + Send>, MethodError> {
        let model = self.model_for(scenario)?;
        model
            .policy(scenario, self.sampling)
            .map(|policy| Box::new(policy) as Box<dyn Policy + Send>)
            .map_err(|e| MethodError::Unsupported {
                method: self.name.clone(),
                spiders: scenario.spiders(),
                flies: scenario.flies(),
                why: e.to_string(),
            })
    }
}
