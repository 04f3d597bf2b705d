//! The Python binding of the Spiders-and-Flies benchmark: the native module
//! `pursuit._pursuit`, which the pure-Python package `pursuit` (beside this
//! crate, in `python/pursuit/`) wraps as a PettingZoo `ParallelEnv`, a
//! vectorised environment, the evaluation and per-step policies.
//!
//! A key design decision of this crate is that it translates and nothing
//! else: a world is `pursuit-vecenv`'s [`World`](pursuit_vecenv::World) (the
//! `pursuit-env` step, encoders and allocation, the `pursuit-reward`
//! rewards), many worlds its [`VecEnv`](pursuit_vecenv::VecEnv), methods and
//! evaluation `pursuit-experiments`' registry
//! ([`method_by_name`](pursuit_experiments::method_by_name)) and
//! [`evaluate_cells`](pursuit_experiments::evaluate_cells). Configuration crosses the boundary
//! as JSON text that the Rust types deserialise with their own checks
//! (unknown keys are errors), so no option is re-declared here. Bad input
//! raises a Python exception (`ValueError`, `TypeError`, `RuntimeError`
//! after the end of an episode); nothing here panics on it.

mod config;
mod evaluate;
mod vec;
mod world;

use pyo3::prelude::*;

/// The native module; see the crate documentation.
#[pymodule]
fn _pursuit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<world::PyWorld>()?;
    m.add_class::<vec::PyVecEnv>()?;
    m.add_class::<evaluate::PyPolicy>()?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::episode_seed, m)?)?;
    m.add_function(wrap_pyfunction!(config::methods, m)?)?;
    m.add_function(wrap_pyfunction!(config::kernels, m)?)?;
    Ok(())
}
