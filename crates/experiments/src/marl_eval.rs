//! `results.marl-eval.json`: every run's evaluation episodes in the layout
//! of InstaDeep's `marl-eval` tools, so a run can be fed to them (or to
//! rliable) without this workspace:
//!
//! ```json
//! {"spiders-and-flies": {"paper_4x10": {"mappo": {"seed_1": {"absolute_metrics":
//!     {"episode_length": [16, 12, …], "return": [471.3, …], "success": [1, 1, …]}}}}}}
//! ```
//!
//! The environment is `spiders-and-flies`; a task is a cell under its rules
//! (`<rules>_<N>x<M>`); a run is keyed `seed_<s>` by its training seed, or
//! `planner` for a method that does not learn. Metrics hold one value per
//! evaluation episode, in episode order (episode `k` starts from the same
//! state for every run): `episode_length`, `return` (the team reward) and
//! `success` (1 when every fly was captured).

use std::collections::BTreeMap;

use serde_json::{Value, json};

use crate::config::Experiment;
use crate::runner::{RunResults, rules_label};

/// The environment name of every task.
pub const ENV: &str = "spiders-and-flies";

/// The export of `results`.
pub fn export(experiment: &Experiment, results: &RunResults) -> Value {
    let label = rules_label(experiment);
    let mut tasks: BTreeMap<String, BTreeMap<String, BTreeMap<String, Value>>> = BTreeMap::new();
    for cell in &results.cells {
        let r = &cell.result;
        let task = format!("{label}_{}x{}", r.spiders, r.flies);
        let run = cell.seed.map_or("planner".into(), |s| format!("seed_{s}"));
        let lengths: Vec<u32> = cell.episodes.iter().map(|e| e.length).collect();
        let returns: Vec<f64> = cell.episodes.iter().map(|e| e.team_reward).collect();
        let success: Vec<u8> = cell
            .episodes
            .iter()
            .map(|e| u8::from(e.terminated))
            .collect();
        tasks
            .entry(task)
            .or_default()
            .entry(r.method.clone())
            .or_default()
            .insert(
                run,
                json!({"absolute_metrics": {
                    "episode_length": lengths,
                    "return": returns,
                    "success": success,
                }}),
            );
    }
    json!({ ENV: tasks })
}
