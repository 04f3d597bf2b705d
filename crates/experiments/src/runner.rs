//! Runs a checked [`Experiment`]: every method on every cell, in parallel
//! over cells and episodes, on a thread pool of the configured size.

use pursuit_env::Scenario;
use rayon::prelude::*;

use crate::config::{ConfigError, Experiment};
use crate::eval::{CellResult, EpisodeResult, Summary, evaluate};
use crate::method::MethodError;

/// Progress notifications from a run (the library prints nothing itself).
pub trait Progress: Sync {
    /// One episode finished somewhere.
    fn episode_done(&self) {}
    /// One method × cell finished.
    fn cell_done(&self, _result: &CellResult) {}
}

/// A [`Progress`] that ignores everything.
pub struct Silent;

impl Progress for Silent {}

/// One method on one cell: every episode, and their summary.
#[derive(Clone, Debug)]
pub struct CellOutcome {
    /// Index into the experiment's methods.
    pub method: usize,
    /// The cell.
    pub scenario: Scenario,
    /// Every episode, in episode order.
    pub episodes: Vec<EpisodeResult>,
    /// The flat record of the summary.
    pub result: CellResult,
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct RunResults {
    /// Method names, in configuration order.
    pub methods: Vec<String>,
    /// One outcome per method × cell, methods-major, cells in configuration order.
    pub cells: Vec<CellOutcome>,
}

impl RunResults {
    /// The outcome of `method` (by name) on the cell with `spiders` × `flies`.
    pub fn find(&self, method: &str, spiders: usize, flies: usize) -> Option<&CellOutcome> {
        self.cells.iter().find(|c| {
            c.result.method == method && c.result.spiders == spiders && c.result.flies == flies
        })
    }
}

/// The name the results give the experiment's rules: the preset's when the
/// configuration only names one, else `custom`.
pub fn rules_label(experiment: &Experiment) -> String {
    let file = &experiment.config.rules;
    let overridden = pursuit_env::RulesFile {
        preset: file.preset,
        ..Default::default()
    } != *file;
    match (file.preset, overridden) {
        (_, true) => "custom".into(),
        (Some(preset), false) => preset.name().into(),
        (None, false) => "paper".into(),
    }
}

/// Evaluates every method on every cell.
pub fn run(experiment: &Experiment, progress: &dyn Progress) -> Result<RunResults, ConfigError> {
    let config = &experiment.config;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| ConfigError::Invalid {
            key: "threads",
            why: e.to_string(),
        })?;
    let label = rules_label(experiment);
    let tasks: Vec<(usize, Scenario)> = (0..experiment.methods.len())
        .flat_map(|m| experiment.scenarios.iter().map(move |&s| (m, s)))
        .collect();
    let cells = pool.install(|| {
        tasks
            .par_iter()
            .map(|&(m, scenario)| {
                let method = &experiment.methods[m];
                let policy = |scenario: &Scenario| method.policy(scenario);
                // Fail before spawning workers if the method cannot serve the cell.
                policy(&scenario)?;
                let episodes = evaluate(
                    &scenario,
                    || policy(&scenario).expect("built once above"),
                    &config.reward,
                    config.episodes,
                    config.seed,
                    &|| progress.episode_done(),
                );
                let summary = Summary::of(&episodes, scenario.flies());
                let result =
                    CellResult::new(&method.name(), &label, &scenario, config.seed, &summary);
                progress.cell_done(&result);
                Ok(CellOutcome {
                    method: m,
                    scenario,
                    episodes,
                    result,
                })
            })
            .collect::<Result<Vec<_>, MethodError>>()
    })?;
    Ok(RunResults {
        methods: experiment.methods.iter().map(|m| m.name()).collect(),
        cells,
    })
}
