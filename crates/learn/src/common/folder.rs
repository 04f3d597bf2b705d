//! Model folders, shared by the learners: `model.bpk` (Burn's burnpack
//! weights) beside `model.toml` (a [`ModelSpec`]: the training
//! configuration and the scenario shape), so a model can be loaded without
//! knowing how it was trained, and the rule that decides whether a model
//! can serve a scenario. A folder is written under a temporary name and
//! published with one rename, with the checksums of both files beside them
//! (`checksums.toml`): it is complete or absent, and a description that no
//! longer matches its weights is refused.

use std::path::{Path, PathBuf};

use burn::module::Module;
use pursuit_env::{Observer, Rules, Scenario};
use serde::{Deserialize, Serialize};

use super::params::LearnerParams;
use super::vec_env::VecEnv;
use crate::error::LearnError;

/// Version of the model-folder layout written by this crate (2: the
/// `[versions]` table; 3: `checksums.toml`, parameter ids 0, 1, 2, …).
pub const FORMAT: u32 = 3;

/// Version of this crate's training semantics: observation switches and
/// their defaults, network shapes, losses, advantage estimation, what ends
/// an episode for the critic, how a fly mix is stepped. Bump it with any
/// change that makes training with the same configuration and seed mean
/// something else (2: flex default, balanced fly mix, best checkpoint, time
/// limit terminal for MAPPO's critic; 3: DQN's patience counts from the end
/// of its ε decay).
pub const LEARN_VERSION: u32 = 3;

/// The semantic versions a model was made under: the environment's, the
/// reward's and the learners'. A model of other versions is refused when
/// loaded ([`LearnError::Version`]), and training folders are keyed on them, so that
/// changed code never serves or reuses a stale model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Versions {
    /// `pursuit_env::SEMANTICS_VERSION`.
    pub env: u32,
    /// `pursuit_reward::SEMANTICS_VERSION`.
    pub reward: u32,
    /// [`LEARN_VERSION`].
    pub learn: u32,
}

impl Versions {
    /// The versions of the code running now.
    pub const CURRENT: Versions = Versions {
        env: pursuit_env::SEMANTICS_VERSION,
        reward: pursuit_reward::SEMANTICS_VERSION,
        learn: LEARN_VERSION,
    };
}

impl std::fmt::Display for Versions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "env {}, reward {}, learn {}",
            self.env, self.reward, self.learn
        )
    }
}

/// Whether a model may serve a scenario whose rules differ from its
/// training rules in what it cannot observe (collisions, captures, fly
/// moves, the step limit; see [`ModelSpec::check_with`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OtherRules {
    /// Such a scenario is an [`LearnError::OtherRules`] error (the default).
    #[default]
    Refuse,
    /// Serve it anyway, as the caller asked explicitly.
    Allow,
}

/// The weights file inside a model folder.
pub const WEIGHTS_FILE: &str = "model.bpk";
/// The description file inside a model folder.
pub const SPEC_FILE: &str = "model.toml";
/// The checksums of the other two files, written with them: a description
/// edited after training (another `activation` has the same shapes and
/// would load into the same weights) or files of two different saves side
/// by side are refused.
pub const CHECKSUM_FILE: &str = "checksums.toml";
/// The suffix of a model folder being written; such a folder is never
/// loaded, and is removed by the next save of the same folder.
pub const PARTIAL_SUFFIX: &str = ".tmp";

/// What `checksums.toml` holds: the SHA-256 of each file, in hex.
#[derive(Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Checksums {
    #[serde(rename = "model.toml")]
    description: String,
    #[serde(rename = "model.bpk")]
    weights: String,
}

fn sha256(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Gives a module's parameters the ids `0, 1, 2, …` in visiting order.
/// Burn draws a random id for every new parameter and saves it with the
/// weights, so two identical trainings would otherwise write different
/// files; the ids matter only to an optimiser, and none outlives a save.
struct SequentialIds(u64);

impl burn::module::ModuleMapper for SequentialIds {
    fn map_float<const D: usize>(
        &mut self,
        mut param: burn::module::Param<burn::tensor::Tensor<D>>,
    ) -> burn::module::Param<burn::tensor::Tensor<D>> {
        param.id = burn::module::ParamId::from(self.0);
        self.0 += 1;
        param
    }
}

/// Finds the first parameter holding a NaN or an infinity.
#[derive(Default)]
struct NonFinite {
    path: Vec<String>,
    found: Option<String>,
}

impl burn::module::ModuleVisitor for NonFinite {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_owned());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn visit_float<const D: usize>(
        &mut self,
        param: &burn::module::Param<burn::tensor::Tensor<D>>,
    ) {
        if self.found.is_none() {
            let data = param.val().into_data();
            let finite = data.iter::<f32>().all(f32::is_finite);
            if !finite {
                self.found = Some(self.path.join("."));
            }
        }
    }
}

/// The sibling of `dir` named `dir` + `suffix`.
fn sibling(dir: &Path, suffix: &str) -> PathBuf {
    let mut name = dir.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    dir.with_file_name(name)
}

/// Writes `spec` as `model.toml`, `net` as `model.bpk` and their checksums
/// into `dir`, replacing what it held. The files are written into
/// `dir.tmp` and published by renaming it to `dir`, so a process killed
/// at any moment leaves either the previous model folder, no folder (only
/// between the two renames of a replacement), or the new one, never a mix.
pub(crate) fn save<M: Module>(
    dir: &Path,
    spec: &impl Serialize,
    net: &M,
) -> Result<(), LearnError> {
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| io(parent, source))?;
    }
    let tmp = sibling(dir, PARTIAL_SUFFIX);
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|source| io(&tmp, source))?;
    }
    std::fs::create_dir(&tmp).map_err(|source| io(&tmp, source))?;
    let text = toml::to_string(spec).map_err(|e| LearnError::ModelToml {
        path: dir.join(SPEC_FILE),
        message: e.to_string(),
    })?;
    let spec_path = tmp.join(SPEC_FILE);
    std::fs::write(&spec_path, &text).map_err(|source| io(&spec_path, source))?;
    pursuit_fault::point("model-description-written");
    let weights = tmp.join(WEIGHTS_FILE);
    net.clone()
        .map(&mut SequentialIds(0))
        .save_file(&weights)
        .map_err(|e| LearnError::Weights {
            path: weights.clone(),
            message: e.to_string(),
        })?;
    let bytes = std::fs::read(&weights).map_err(|source| io(&weights, source))?;
    let checksums = Checksums {
        description: sha256(text.as_bytes()),
        weights: sha256(&bytes),
    };
    let sums_path = tmp.join(CHECKSUM_FILE);
    let sums = toml::to_string(&checksums).expect("checksums serialise");
    std::fs::write(&sums_path, sums).map_err(|source| io(&sums_path, source))?;
    pursuit_fault::point("model-written-unpublished");
    if dir.exists() {
        let old = sibling(dir, ".old");
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|source| io(&old, source))?;
        }
        std::fs::rename(dir, &old).map_err(|source| io(dir, source))?;
        std::fs::rename(&tmp, dir).map_err(|source| io(dir, source))?;
        std::fs::remove_dir_all(&old).map_err(|source| io(&old, source))
    } else {
        std::fs::rename(&tmp, dir).map_err(|source| io(dir, source))
    }
}

/// Loads `dir/model.bpk` into `zeros` (a module of the saved shape), after
/// checking both files against `checksums.toml`; weights holding a NaN or
/// an infinity are refused.
pub(crate) fn load_weights<M: Module>(dir: &Path, zeros: M) -> Result<M, LearnError> {
    let weights = dir.join(WEIGHTS_FILE);
    if !weights.is_file() {
        return Err(LearnError::MissingModel { path: weights });
    }
    verify_checksums(dir)?;
    let net = zeros
        .try_load_file(&weights)
        .map_err(|e| LearnError::Weights {
            path: weights.clone(),
            message: e.to_string(),
        })?;
    let mut check = NonFinite::default();
    net.visit(&mut check);
    if let Some(param) = check.found {
        return Err(LearnError::Weights {
            path: weights,
            message: format!("parameter {param} holds a NaN or an infinity"),
        });
    }
    Ok(net)
}

fn verify_checksums(dir: &Path) -> Result<(), LearnError> {
    let path = dir.join(CHECKSUM_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| missing_or_io(&path, source))?;
    let recorded: Checksums = toml::from_str(&text).map_err(|e| LearnError::Checksum {
        path: path.clone(),
        why: e.to_string(),
    })?;
    for (file, sum) in [
        (SPEC_FILE, &recorded.description),
        (WEIGHTS_FILE, &recorded.weights),
    ] {
        let file_path = dir.join(file);
        let bytes =
            std::fs::read(&file_path).map_err(|source| missing_or_io(&file_path, source))?;
        if sha256(&bytes) != *sum {
            return Err(LearnError::Checksum {
                path: file_path,
                why: format!(
                    "it is not the file saved with this model ({CHECKSUM_FILE} records another \
                     SHA-256): edited by hand, or left from another save; a description that \
                     does not match the weights would play another network, so train it again"
                ),
            });
        }
    }
    Ok(())
}

/// What a model folder's `model.toml` holds: enough to rebuild a learner's
/// networks (`C` is its configuration) and to decide which scenarios the
/// model can serve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec<C> {
    /// Layout version ([`FORMAT`]).
    pub format: u32,
    /// Spiders of the training scenario (a model serves only this count).
    pub spiders: usize,
    /// Flies of the training scenario.
    pub flies: usize,
    /// Fly slots of the observation: the model serves up to this many flies.
    pub max_flies: usize,
    /// Seed of the training run.
    pub seed: u64,
    /// The semantic versions of the code that trained the model.
    pub versions: Versions,
    /// The training rules; a served scenario needs the same grid and actions.
    pub rules: Rules,
    /// The training configuration (its `obs.max_flies` resolved).
    pub config: C,
}

impl<C: LearnerParams> ModelSpec<C> {
    /// The description of a model trained with `config` on `scenario`.
    pub fn new(config: &C, scenario: &Scenario, seed: u64) -> ModelSpec<C> {
        let max_flies = config.obs().slots_for(scenario.flies(), config.fly_mix());
        let mut config = config.clone();
        config.obs_mut().max_flies = Some(max_flies);
        ModelSpec {
            format: FORMAT,
            spiders: scenario.spiders(),
            flies: scenario.flies(),
            max_flies,
            seed,
            versions: Versions::CURRENT,
            rules: *scenario.rules(),
            config,
        }
    }

    /// The training scenario.
    pub fn scenario(&self) -> Result<Scenario, LearnError> {
        Ok(Scenario::new(self.rules, self.spiders, self.flies)?)
    }

    /// An observer of `scenario` with the model's observation layout.
    pub fn observer(&self, scenario: Scenario) -> Result<Observer, LearnError> {
        Ok(Observer::new(scenario, self.config.obs().to_obs_config())?)
    }

    /// The training environments of this model's run: `envs` copies of its
    /// scenario, with its fly mix, observation layout and reward.
    pub(crate) fn vec_env(&self, seed: u64) -> Result<VecEnv, LearnError> {
        let shared = self.config.shared();
        Ok(VecEnv::with_fly_counts(
            self.scenario()?,
            shared.fly_mix,
            shared.obs.to_obs_config(),
            *shared.reward,
            shared.envs,
            seed,
        )?)
    }

    /// Whether the model can serve `scenario` under its training rules:
    /// [`ModelSpec::check_with`] refusing other rules.
    pub fn check(&self, scenario: &Scenario) -> Result<(), LearnError> {
        self.check_with(scenario, OtherRules::Refuse)
    }

    /// Whether the model can serve `scenario`: always the same spider
    /// count, grid and action set, and no more flies than its fly slots
    /// (else [`LearnError::Incompatible`]; a model that serves any size,
    /// `LearnerParams::any_size`, needs only the same action set); and unless `other_rules` allows
    /// it, the same dynamics: spider collisions, both capture rules, fly
    /// moves and the step limit (else [`LearnError::OtherRules`]). Those
    /// leave the observations' meaning intact but not what the policy
    /// learned to do with them. The reset margin may differ: it changes
    /// only where episodes start.
    pub fn check_with(
        &self,
        scenario: &Scenario,
        other_rules: OtherRules,
    ) -> Result<(), LearnError> {
        self.check_shape(scenario)?;
        let (a, b) = (&self.rules, scenario.rules());
        let mut differences = Vec::new();
        let mut differ = |name: &str, trained: String, requested: String| {
            if trained != requested {
                differences.push(format!("{name} {trained} (trained) ≠ {requested}"));
            }
        };
        differ(
            "spider_collisions",
            a.spider_collisions.to_string(),
            b.spider_collisions.to_string(),
        );
        differ(
            "capture_on_spider_move",
            a.capture_on_spider_move.to_string(),
            b.capture_on_spider_move.to_string(),
        );
        differ(
            "capture_on_fly_landing",
            a.capture_on_fly_landing.to_string(),
            b.capture_on_fly_landing.to_string(),
        );
        differ(
            "fly_moves",
            format!("{:?}", a.fly_moves),
            format!("{:?}", b.fly_moves),
        );
        differ(
            "max_steps",
            a.max_steps.to_string(),
            b.max_steps.to_string(),
        );
        if differences.is_empty() || other_rules == OtherRules::Allow {
            return Ok(());
        }
        Err(LearnError::OtherRules {
            trained: describe(self.spiders, self.flies, a),
            differences: differences.join(", "),
        })
    }

    fn check_shape(&self, scenario: &Scenario) -> Result<(), LearnError> {
        let (a, b) = (&self.rules, scenario.rules());
        let any_size = self.config.any_size();
        let why = if any_size && a.action_count() != b.action_count() {
            Some(format!(
                "it chooses among {} actions, these rules have {}",
                a.action_count(),
                b.action_count()
            ))
        } else if any_size {
            None
        } else if scenario.spiders() != self.spiders {
            Some(format!(
                "it has one {} per spider for {} spiders, not {}",
                C::PER_SPIDER,
                self.spiders,
                scenario.spiders()
            ))
        } else if scenario.flies() > self.max_flies {
            Some(format!(
                "{} flies exceed its {} fly slots (max_flies)",
                scenario.flies(),
                self.max_flies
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
                trained: describe(self.spiders, self.flies, a),
                requested: describe(scenario.spiders(), scenario.flies(), b),
                why,
            }),
        }
    }

    /// Reads `dir/model.toml`, checking its layout version and, since it may
    /// have been edited by hand, its configuration.
    pub(crate) fn read(dir: &Path) -> Result<ModelSpec<C>, LearnError> {
        let path = dir.join(SPEC_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| missing_or_io(&path, source))?;
        let spec: ModelSpec<C> = toml::from_str(&text).map_err(|e| LearnError::ModelToml {
            path: path.clone(),
            message: match made_by(&text) {
                Some(other) if other != C::LEARNER => format!(
                    "this is a {other} model, not a {} one: load it as {other} (`--method {}`)",
                    C::LEARNER,
                    other.to_lowercase()
                ),
                _ => e.to_string(),
            },
        })?;
        if spec.format != FORMAT {
            return Err(LearnError::ModelToml {
                path,
                message: format!(
                    "format {} is not {FORMAT}, the one this crate reads",
                    spec.format
                ),
            });
        }
        if spec.versions != Versions::CURRENT {
            return Err(LearnError::Version {
                path,
                found: spec.versions,
                current: Versions::CURRENT,
            });
        }
        let slots = spec.config.obs().max_flies;
        if slots != Some(spec.max_flies) {
            return Err(LearnError::ModelToml {
                path,
                message: format!(
                    "max_flies = {} disagrees with [config.obs] max_flies = {}",
                    spec.max_flies,
                    slots.map_or("(unset)".into(), |m| m.to_string())
                ),
            });
        }
        spec.config.validate()?;
        Ok(spec)
    }
}

/// The learner whose keys a description's `[config]` has, if it parses
/// as TOML at all: the one key each learner has and the other lacks.
fn made_by(text: &str) -> Option<&'static str> {
    let table: toml::Table = toml::from_str(text).ok()?;
    let config = table.get("config")?.as_table()?;
    if config.contains_key("actor_hidden") {
        Some("MAPPO")
    } else if config.contains_key("buffer_size") {
        Some("DQN")
    } else {
        None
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
