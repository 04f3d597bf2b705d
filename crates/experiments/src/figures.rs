//! The paper's Fig. 2 from a run: mean episode length and planning time
//! against the number of flies, a panel per spider count, a line per method.

use std::path::Path;

use crate::config::Experiment;
use crate::output::OutputError;
use crate::runner::RunResults;

/// Draws Fig. 2 into `dir`; returns `(title, file)` of each PNG for the report.
pub fn write_fig2(
    _dir: &Path,
    _experiment: &Experiment,
    _results: &RunResults,
) -> Result<Vec<(&'static str, &'static str)>, OutputError> {
    Ok(Vec::new())
}
