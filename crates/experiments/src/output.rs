//! Writes a run folder (SPEC section 7): the resolved configuration, the
//! machine-readable results, the figures and the Markdown report.

use std::fs;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::config::Experiment;
use crate::markdown::markdown;
use crate::report::{ResultsFile, analyse, csv};
use crate::runner::RunResults;

/// Why a run folder could not be written.
#[derive(Debug, Error)]
pub enum OutputError {
    /// A file or folder could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The CSV writer failed.
    #[error("writing results.csv: {0}")]
    Csv(#[from] csv::Error),
    /// A figure could not be drawn.
    #[error("drawing {path}: {why}")]
    Figure {
        /// The figure's path (without extension).
        path: PathBuf,
        /// What went wrong.
        why: String,
    },
}

/// Writes `contents` to `path` atomically: into a temporary file beside it
/// (`<name>.tmp`), then renamed over it, so a reader never sees half a file.
pub(crate) fn write(path: PathBuf, contents: &str) -> Result<(), OutputError> {
    write_atomic(&path, contents.as_bytes()).map_err(|source| OutputError::Io { path, source })
}

/// [`write`](fn@write) for any bytes, with the I/O error alone.
pub(crate) fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    fs::write(&tmp, contents)?;
    pursuit_fault::point("file-written-unrenamed");
    fs::rename(&tmp, path)
}

/// The run's episodes in the layout of InstaDeep's marl-eval tools.
pub const MARL_EVAL_FILE: &str = "results.marl-eval.json";

/// The files a run folder holds, relative to it.
#[derive(Clone, Debug)]
pub struct RunFiles {
    /// Every file written, relative to the folder.
    pub written: Vec<PathBuf>,
}

/// Writes everything about `results` into `dir` (created if needed).
pub fn write_run(
    dir: &Path,
    experiment: &Experiment,
    results: &RunResults,
    wall_seconds: f64,
) -> Result<RunFiles, OutputError> {
    fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.to_owned(),
        source,
    })?;
    let mut written = Vec::new();
    let mut put = |name: &str, contents: &str| {
        written.push(PathBuf::from(name));
        write(dir.join(name), contents)
    };
    put("config.toml", &experiment.config.to_toml())?;
    let cells: Vec<_> = results.cells.iter().map(|c| c.result.clone()).collect();
    let analysis = analyse(experiment, results);
    put("results.csv", &csv(&cells)?)?;
    let json = ResultsFile {
        cells,
        summaries: analysis.summaries.clone(),
        paired: analysis.paired.clone(),
        optima: results.optima.clone(),
        gaps: analysis.gaps.clone(),
        aggregates: analysis.aggregates.clone(),
        trainings: crate::report::training_records(experiment),
    };
    put(
        "results.json",
        &serde_json::to_string_pretty(&json).expect("results always serialise"),
    )?;
    put(
        MARL_EVAL_FILE,
        &serde_json::to_string(&crate::marl_eval::export(experiment, results))
            .expect("results always serialise"),
    )?;
    let mut figures = crate::figures::write_fig2(dir, experiment, results, &analysis.summaries)?;
    if let Some(aggregates) = analysis
        .aggregates
        .as_ref()
        .filter(|a| !a.profiles.is_empty())
    {
        figures.push(crate::figures::write_profile(dir, experiment, aggregates)?);
    }
    let md = markdown(experiment, results, &analysis, wall_seconds, &figures);
    put("report.md", &md)?;
    for (_, png) in &figures {
        let png = PathBuf::from(png);
        written.push(png.with_extension("svg"));
        written.push(png);
    }
    Ok(RunFiles { written })
}
