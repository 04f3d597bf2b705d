//! The replays of a run folder: a few cells' first evaluation episodes, every
//! method side by side, linked from `report.md`.

use std::path::{Path, PathBuf};

use pursuit_experiments::{Experiment, Method, rules_label};

use crate::{EpisodeSpec, ReplayError, html, record, write_atomic};

/// The run folder's subfolder for replays.
pub const REPLAY_DIR: &str = "replays";

/// Which replays a run folder gets.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunReplays {
    /// Cells as `(spiders, flies)`; those not in the experiment's grid are skipped.
    pub cells: Vec<(usize, usize)>,
    /// The first this many evaluation episodes of each (at most the run's).
    pub episodes: u64,
}

impl Default for RunReplays {
    /// 1 × 1 (where the parity trap shows) and 4 × 10 (the paper's Table I
    /// cell), three episodes each.
    fn default() -> Self {
        RunReplays {
            cells: vec![(1, 1), (4, 10)],
            episodes: 3,
        }
    }
}

/// One replay written into a run folder.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayLink {
    /// Spiders.
    pub spiders: usize,
    /// Flies.
    pub flies: usize,
    /// The evaluation episode.
    pub episode: u64,
    /// The page, relative to the run folder.
    pub path: PathBuf,
    /// Each method's episode length, in the experiment's method order.
    pub lengths: Vec<(String, u32)>,
}

/// Writes the replays `which` asks for into `run_dir/replays/`, one page per
/// cell and episode with every method of `experiment` side by side, on the
/// run's evaluation seed and reward: episode `k` is the run's episode `k`.
/// Learned methods must have their models (after training or loading); a
/// learned method with several training seeds is replayed with its first
/// seed's models.
pub fn write_run_replays(
    run_dir: &Path,
    experiment: &Experiment,
    which: &RunReplays,
) -> Result<Vec<ReplayLink>, ReplayError> {
    let config = &experiment.config;
    let mut methods: Vec<&dyn Method> = Vec::new();
    let mut names = Vec::new();
    for run in &experiment.methods {
        if !names.contains(&run.name()) {
            names.push(run.name());
            methods.push(run.method.as_ref());
        }
    }
    let mut links = Vec::new();
    for scenario in &experiment.scenarios {
        let cell = (scenario.spiders(), scenario.flies());
        if !which.cells.contains(&cell) {
            continue;
        }
        for episode in 0..which.episodes.min(config.episodes) {
            let spec = EpisodeSpec {
                rules: rules_label(experiment),
                reward: config.reward,
                seed: config.seed,
                episode,
                episodes: config.episodes,
            };
            let replay = record(scenario, &methods, &spec)?;
            let path =
                Path::new(REPLAY_DIR).join(format!("{}x{}-episode-{episode}.html", cell.0, cell.1));
            write_atomic(&run_dir.join(&path), html(&replay)?.as_bytes())?;
            links.push(ReplayLink {
                spiders: cell.0,
                flies: cell.1,
                episode,
                path,
                lengths: replay
                    .tracks
                    .iter()
                    .map(|t| (t.method.clone(), t.length))
                    .collect(),
            });
        }
    }
    Ok(links)
}

/// A `## Replays` section for `report.md` with relative links to `links`.
pub fn replays_markdown(links: &[ReplayLink]) -> String {
    let mut out = String::from(
        "\n## Replays\n\nSelf-contained pages (open in a browser; no network): every method side \
         by side from the same initial state, the run's evaluation episodes. Keys: space plays, \
         ← → step.\n\n| cell | episode | episode length per method | replay |\n|---|---|---|---|\n",
    );
    for link in links {
        let lengths: Vec<String> = link
            .lengths
            .iter()
            .map(|(method, length)| format!("{method} {length}"))
            .collect();
        let target = link.path.to_string_lossy().replace('\\', "/");
        out.push_str(&format!(
            "| {} × {} | {} | {} | [{target}]({target}) |\n",
            link.spiders,
            link.flies,
            link.episode,
            lengths.join(", ")
        ));
    }
    out
}

/// Appends [`replays_markdown`] of `links` to `run_dir/report.md`
/// atomically (nothing when there are no links).
pub fn link_replays(run_dir: &Path, links: &[ReplayLink]) -> Result<(), ReplayError> {
    if links.is_empty() {
        return Ok(());
    }
    let path = run_dir.join("report.md");
    let mut report = std::fs::read_to_string(&path).map_err(|source| ReplayError::Io {
        path: path.clone(),
        source,
    })?;
    report.push_str(&replays_markdown(links));
    write_atomic(&path, report.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_experiments::ExperimentConfig;

    #[test]
    fn a_run_folder_gets_its_cells_replays() {
        let text = "spiders = [1, 2]\nflies = [1]\nepisodes = 2\nmethods = [\"closest\", \"random\"]\nreference = \"closest\"";
        let experiment = ExperimentConfig::from_toml(text)
            .unwrap()
            .validate()
            .unwrap();
        let dir = std::env::temp_dir().join(format!("pursuit-replay-run-{}", std::process::id()));
        let which = RunReplays {
            cells: vec![(1, 1), (4, 10)],
            episodes: 3,
        };
        let links = write_run_replays(&dir, &experiment, &which).unwrap();
        // 4 × 10 is not in the grid, and the run has two episodes only.
        assert_eq!(links.len(), 2);
        assert_eq!(links[1].path, Path::new("replays/1x1-episode-1.html"));
        assert_eq!(links[0].lengths[1].0, "random");
        assert!(dir.join(&links[0].path).is_file());
        std::fs::write(dir.join("report.md"), "# Report\n").unwrap();
        link_replays(&dir, &links).unwrap();
        let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
        assert!(report.starts_with("# Report\n\n## Replays"));
        assert!(report.contains("[replays/1x1-episode-0.html](replays/1x1-episode-0.html)"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
