//! Runs a checked [`Experiment`]: every method on every cell, in parallel
//! over cells and episodes, on a thread pool of the configured size.

use pursuit_env::Scenario;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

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

/// A [`Progress`] (and [`TrainProgress`](crate::TrainProgress)) that ignores everything.
pub struct Silent;

impl Progress for Silent {}

impl crate::training::TrainProgress for Silent {}

/// One method run (a planner, or one training seed of a learned method) on
/// one cell: every episode, and their summary.
#[derive(Clone, Debug)]
pub struct CellOutcome {
    /// Index into the experiment's method runs.
    pub method: usize,
    /// The training seed of a learned method's models (`None`: a planner).
    pub seed: Option<u64>,
    /// The cell.
    pub scenario: Scenario,
    /// Every episode, in episode order.
    pub episodes: Vec<EpisodeResult>,
    /// The flat record of the summary.
    pub result: CellResult,
}

/// The exact optimal mean episode length of one cell.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Optimum {
    /// Spiders.
    pub spiders: usize,
    /// Flies.
    pub flies: usize,
    /// Optimal expected episode length from a reset.
    pub mean_length: f64,
    /// Joint states solved.
    pub states: u64,
    /// Seconds the solve took.
    pub seconds: f64,
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct RunResults {
    /// Method names, in configuration order, each once.
    pub methods: Vec<String>,
    /// One outcome per method run × cell, runs-major (a learned method's
    /// seeds in configuration order), cells in configuration order.
    pub cells: Vec<CellOutcome>,
    /// Exact optima of the cells small enough to solve.
    pub optima: Vec<Optimum>,
}

impl RunResults {
    /// The outcome of `method` (by name) on the cell with `spiders` × `flies`:
    /// its first run (a planner's only one).
    pub fn find<'a>(
        &'a self,
        method: &'a str,
        spiders: usize,
        flies: usize,
    ) -> Option<&'a CellOutcome> {
        self.runs(method, spiders, flies).next()
    }

    /// Every run of `method` on the cell, one per training seed.
    pub fn runs<'a>(
        &'a self,
        method: &'a str,
        spiders: usize,
        flies: usize,
    ) -> impl Iterator<Item = &'a CellOutcome> + 'a {
        self.cells.iter().filter(move |c| {
            c.result.method == method && c.result.spiders == spiders && c.result.flies == flies
        })
    }

    /// The exact optimum of the cell, if it was solved.
    pub fn optimum(&self, spiders: usize, flies: usize) -> Option<&Optimum> {
        self.optima
            .iter()
            .find(|o| o.spiders == spiders && o.flies == flies)
    }
}

/// The name the results give the experiment's rules: the preset's when the
/// configuration only names one, else `custom`.
pub fn rules_label(experiment: &Experiment) -> String {
    label_of(&experiment.config.rules)
}

/// The label of a rules file: see [`rules_label`].
pub(crate) fn label_of(file: &pursuit_env::RulesFile) -> String {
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

/// A pool of `threads` workers (0: one per core), or why it cannot be made.
pub(crate) fn pool(threads: usize) -> Result<rayon::ThreadPool, ConfigError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| ConfigError::Invalid {
            key: "threads",
            why: e.to_string(),
        })
}

/// Evaluates every method on every cell.
pub fn run(experiment: &Experiment, progress: &dyn Progress) -> Result<RunResults, ConfigError> {
    let config = &experiment.config;
    let pool = pool(config.threads)?;
    let label = rules_label(experiment);
    let tasks: Vec<(usize, Scenario)> = (0..experiment.methods.len())
        .flat_map(|m| experiment.scenarios.iter().map(move |&s| (m, s)))
        .collect();
    let cells = pool.install(|| {
        tasks
            .par_iter()
            .map(|&(m, scenario)| {
                let run = &experiment.methods[m];
                let method = &run.method;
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
                let mut result =
                    CellResult::new(&method.name(), &label, &scenario, config.seed, &summary);
                result.training_seed = run.seed;
                progress.cell_done(&result);
                Ok(CellOutcome {
                    method: m,
                    seed: run.seed,
                    scenario,
                    episodes,
                    result,
                })
            })
            .collect::<Result<Vec<_>, MethodError>>()
    })?;
    let optima = pool.install(|| optima(experiment))?;
    Ok(RunResults {
        methods: method_names(experiment),
        cells,
        optima,
    })
}

/// The experiment's method names in configuration order, each once.
pub fn method_names(experiment: &Experiment) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for run in &experiment.methods {
        let name = run.name();
        if !names.contains(&name) {
            names.push(name);
        }
    }
    names
}

/// Solves every cell within the configured size exactly.
fn optima(experiment: &Experiment) -> Result<Vec<Optimum>, ConfigError> {
    let config = &experiment.config;
    if !config.optimum.enabled {
        return Ok(Vec::new());
    }
    let exact = &config.params.exact;
    let small = |s: &Scenario| {
        pursuit_exact::size(s, exact).is_ok_and(|size| size.states <= config.optimum.max_states)
    };
    experiment
        .scenarios
        .iter()
        .filter(|s| small(s))
        .map(|scenario| {
            let solution =
                pursuit_exact::solve(scenario, exact).map_err(|e| ConfigError::Invalid {
                    key: "optimum",
                    why: format!("{} × {}: {e}", scenario.spiders(), scenario.flies()),
                })?;
            Ok(Optimum {
                spiders: scenario.spiders(),
                flies: scenario.flies(),
                mean_length: solution.mean_over_resets,
                states: solution.states,
                seconds: solution.seconds,
            })
        })
        .collect()
}
