//! Runs a checked [`Experiment`]: every method on every cell, in parallel
//! over cells and episodes, on a thread pool of the configured size; and
//! [`train_and_run`], which evaluates each training's cells as soon as it is
//! done and the planners on the trainings' workers as they come free.

use std::sync::Mutex;

use pursuit_env::Scenario;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, Experiment, MethodRun};
use crate::eval::{CellResult, EpisodeResult, Summary, evaluate};
use crate::learners::{
    Backfill, CellTraining, LearnersError, TrainingJob, install_trainings, learned_methods,
    learned_run, train_learned, train_models,
};
use crate::method::MethodError;
use crate::training::TrainProgress;

/// Progress notifications from a run (the library prints nothing itself).
pub trait Progress: Sync {
    /// One episode finished somewhere.
    fn episode_done(&self) {}
    /// One method × cell finished.
    fn cell_done(&self, _result: &CellResult) {}
}

/// A [`Progress`] (and [`TrainProgress`]) that ignores everything.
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

/// The name the results give the experiment's rules: the preset's whose
/// rules they are (the named preset first), else `custom`. By content, so
/// that the configuration a run folder saves (its rules written out in
/// full) gives the results the same label as the file it was run from.
pub fn rules_label(experiment: &Experiment) -> String {
    label_of(&experiment.config.rules)
}

/// The label of a rules file: see [`rules_label`].
pub(crate) fn label_of(file: &pursuit_env::RulesFile) -> String {
    let rules = file.resolve();
    file.preset
        .into_iter()
        .chain(pursuit_env::Preset::ALL)
        .find(|preset| preset.rules() == rules)
        .map_or_else(|| "custom".into(), |preset| preset.name().into())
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
    let pool = pool(experiment.config.threads)?;
    let every: Vec<usize> = (0..experiment.methods.len()).collect();
    let cells = evaluate_runs(experiment, &every, &pool, progress)?;
    let optima = pool.install(|| optima(experiment))?;
    Ok(RunResults {
        methods: method_names(experiment),
        cells,
        optima,
    })
}

/// Trains the learned methods and evaluates every method: what
/// [`train_learned`] and then [`run`] do, with the same results, except
/// that no core waits for another's work. Each training's cells are
/// evaluated by the worker that trained it as soon as it is done, with the
/// model that [`run`] would give them (the one the layout says serves the
/// cell); the planners, which need no model, are evaluated cell by cell by
/// the same workers once every training has started, largest cells first,
/// so that they fill the cores that the last trainings, finishing one by
/// one, leave free. No more threads work than the configured number: a
/// planner's planning time is measured on a core of its own, and no
/// training shares its core.
pub fn train_and_run(
    experiment: &mut Experiment,
    training: &dyn TrainProgress,
    progress: &dyn Progress,
) -> Result<RunResults, LearnersError> {
    let learned = learned_methods(&experiment.config);
    if learned.is_empty() || experiment.config.training.models.is_some() {
        train_learned(experiment, training)?;
        return Ok(run(experiment, progress)?);
    }
    let pool = pool(experiment.config.threads)?;
    let planners: Vec<usize> = (0..experiment.methods.len())
        .filter(|&m| experiment.methods[m].seed.is_none())
        .collect();
    let shared: &Experiment = experiment;
    let label = rules_label(shared);
    let early: Mutex<Vec<Result<CellOutcome, MethodError>>> = Mutex::new(Vec::new());
    let record = |outcome| {
        early
            .lock()
            .expect("no worker panics holding it")
            .push(outcome);
    };
    let evaluate_training = |job: &TrainingJob, training: &CellTraining| {
        let config = &shared.config;
        // Runs keep the index `validate` gave them: `install_trainings`
        // replaces each untrained seed's run where it stands.
        let m = shared
            .methods
            .iter()
            .position(|run| run.seed == Some(job.seed) && run.name() == job.method)
            .expect("every training's method and seed are a run");
        let run = learned_run(config, &job.method, job.seed, [training]);
        for scenario in &shared.scenarios {
            if job.serves(config.training.layout, scenario) {
                record(evaluate_run(shared, &run, m, *scenario, &label, progress));
            }
        }
    };
    // The planners' cells, largest first (a cell's cost grows with its
    // spiders and flies), runs-major among equals.
    let mut planner_cells = run_cells(shared, &planners);
    planner_cells.sort_by_key(|(_, s)| std::cmp::Reverse(s.spiders() * s.flies()));
    let evaluate_planner = |k: usize| {
        let (m, scenario) = planner_cells[k];
        record(evaluate_cell(shared, m, scenario, &label, progress));
    };
    let backfill = Backfill {
        jobs: planner_cells.len(),
        run: &evaluate_planner,
    };
    let trainings = train_models(shared, &pool, training, &evaluate_training, backfill)?;
    let mut cells = early
        .into_inner()
        .expect("no worker panics holding it")
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    // The layouts' trainings serve every cell (`training_jobs` makes them so).
    let learned_runs = experiment
        .methods
        .iter()
        .filter(|r| r.seed.is_some())
        .count();
    assert_eq!(
        cells.len(),
        (planners.len() + learned_runs) * experiment.scenarios.len(),
        "a cell no training serves"
    );
    install_trainings(experiment, &learned, trainings);
    let scenarios = &experiment.scenarios;
    cells.sort_by_key(|cell| {
        let at = scenarios.iter().position(|s| *s == cell.scenario);
        (cell.method, at)
    });
    let optima = pool.install(|| optima(experiment))?;
    Ok(RunResults {
        methods: method_names(experiment),
        cells,
        optima,
    })
}

/// Evaluates the method runs `runs` (indices into the experiment's) on
/// every cell: runs-major, cells in configuration order.
fn evaluate_runs(
    experiment: &Experiment,
    runs: &[usize],
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
) -> Result<Vec<CellOutcome>, ConfigError> {
    let label = rules_label(experiment);
    let tasks = run_cells(experiment, runs);
    let cells = pool.install(|| {
        tasks
            .par_iter()
            .map(|&(m, scenario)| evaluate_cell(experiment, m, scenario, &label, progress))
            .collect::<Result<Vec<_>, MethodError>>()
    })?;
    Ok(cells)
}

/// Every cell of the method runs `runs` as `(run, cell)`: runs-major, cells
/// in configuration order.
fn run_cells(experiment: &Experiment, runs: &[usize]) -> Vec<(usize, Scenario)> {
    runs.iter()
        .flat_map(|&m| experiment.scenarios.iter().map(move |&s| (m, s)))
        .collect()
}

/// Evaluates method run `m` on one cell, with the configuration's episodes
/// and seed; `label` names the rules ([`rules_label`]).
pub(crate) fn evaluate_cell(
    experiment: &Experiment,
    m: usize,
    scenario: Scenario,
    label: &str,
    progress: &dyn Progress,
) -> Result<CellOutcome, MethodError> {
    evaluate_run(
        experiment,
        &experiment.methods[m],
        m,
        scenario,
        label,
        progress,
    )
}

/// [`evaluate_cell`] with `run` standing for the experiment's run `m` (the
/// trained run that will replace an untrained one there).
fn evaluate_run(
    experiment: &Experiment,
    run: &MethodRun,
    m: usize,
    scenario: Scenario,
    label: &str,
    progress: &dyn Progress,
) -> Result<CellOutcome, MethodError> {
    let config = &experiment.config;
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
    let mut result = CellResult::new(&method.name(), label, &scenario, config.seed, &summary);
    result.training_seed = run.seed;
    progress.cell_done(&result);
    Ok(CellOutcome {
        method: m,
        seed: run.seed,
        scenario,
        episodes,
        result,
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
    experiment
        .scenarios
        .iter()
        .filter(|s| wants_optimum(experiment, s))
        .map(|scenario| solve_optimum(experiment, scenario))
        .collect()
}

/// Whether the report gives `scenario` an exact optimum: optima are enabled
/// and its state space is within `optimum.max_states`.
pub(crate) fn wants_optimum(experiment: &Experiment, scenario: &Scenario) -> bool {
    let config = &experiment.config;
    config.optimum.enabled
        && pursuit_exact::size(scenario, &config.params.exact)
            .is_ok_and(|size| size.states <= config.optimum.max_states)
}

/// The exact optimum of one cell.
pub(crate) fn solve_optimum(
    experiment: &Experiment,
    scenario: &Scenario,
) -> Result<Optimum, ConfigError> {
    let solution =
        pursuit_exact::solve(scenario, &experiment.config.params.exact).map_err(|e| {
            ConfigError::Invalid {
                key: "optimum",
                why: format!("{} × {}: {e}", scenario.spiders(), scenario.flies()),
            }
        })?;
    Ok(Optimum {
        spiders: scenario.spiders(),
        flies: scenario.flies(),
        mean_length: solution.mean_over_resets,
        states: solution.states,
        seconds: solution.seconds,
    })
}
