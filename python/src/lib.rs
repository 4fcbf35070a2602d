//! `impact_map` for Python: the refined post-impact velocity predictor of Rey Arias et al. (RA-L),
//! eqs (9)–(16), the flexible-joint simulator (eqs 1–6), the rigid model (8), the Rapier world and the
//! Section IV analysis and campaign, with numpy arrays in and out.
//!
//! The Rust core (`impact-map`) does the work; this crate only converts arguments and results and
//! maps the core's errors onto `ValueError` / `FileNotFoundError` with the CLI's messages. Long
//! computations release the GIL. Built by maturin (`python/pyproject.toml`) as `impact_map._native`.

mod analysis;
mod convert;
mod robot;
mod sim;

use pyo3::prelude::*;

/// The native module; `impact_map/__init__.py` re-exports it.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<robot::PyPrediction>()?;
    m.add_class::<robot::PyBatchPrediction>()?;
    m.add_class::<sim::PyScenario>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::rapier, m)?)?;
    m.add_function(wrap_pyfunction!(sim::scenario_names, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::analyze, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::analyze_csv, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::campaign, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::identify, m)?)?;
    m.add_function(wrap_pyfunction!(robot::robot_init, m)?)?;
    m.add_function(wrap_pyfunction!(robot::_internal_panic_for_tests, m)?)?;
    m.add_function(wrap_pyfunction!(
        robot::_internal_panic_in_thread_for_tests,
        m
    )?)?;
    Ok(())
}
