//! PyO3 bindings (feature `python`, turned on by maturin): the crane scenario in as JSON,
//! columns out as NumPy arrays. The polars frame is built on the Python side.

mod errors;

use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::dynamics::{Dynamics, LoopSettings};
use crate::friction::Mode;
use crate::scenario::CraneScenario;
use crate::simulate::{simulate_with_progress, Output};

fn prepare(py: Python<'_>, scenario_json: &str) -> PyResult<crate::scenario::Prepared> {
    let sc = CraneScenario::from_json(scenario_json).map_err(|e| errors::model_error(py, &e))?;
    sc.prepare().map_err(|e| errors::model_error(py, &e))
}

fn output_dict<'py>(py: Python<'py>, out: Output) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let names = PyList::new(py, &out.table.names)?;
    let cols = PyList::empty(py);
    for c in out.table.columns {
        cols.append(c.into_pyarray(py))?;
    }
    d.set_item("names", names)?;
    d.set_item("columns", cols)?;
    let ev = PyDict::new(py);
    ev.set_item("t", out.events.iter().map(|e| e.t).collect::<Vec<_>>().into_pyarray(py))?;
    ev.set_item("joint", out.events.iter().map(|e| e.joint.clone()).collect::<Vec<_>>())?;
    ev.set_item("kind", out.events.iter().map(|e| e.kind.label()).collect::<Vec<_>>())?;
    ev.set_item("from", out.events.iter().map(|e| e.from.label()).collect::<Vec<_>>())?;
    ev.set_item("to", out.events.iter().map(|e| e.to.label()).collect::<Vec<_>>())?;
    d.set_item("events", ev)?;
    let st = PyDict::new(py);
    st.set_item("steps", out.stats.steps)?;
    st.set_item("rejected", out.stats.rejected)?;
    st.set_item("rhs_evals", out.stats.rhs_evals)?;
    st.set_item("events", out.stats.events)?;
    st.set_item("event_evals", out.stats.event_evals)?;
    st.set_item("breakpoints", out.breakpoints)?;
    d.set_item("stats", st)?;
    Ok(d)
}

/// Simulate a crane scenario given as JSON; returns a dict of NumPy columns, events, stats.
/// Raises `cranepy.exceptions.ScenarioError` for bad input, `IntegrationError` (with the
/// partial results as `partial_data`) for a run that fails. `progress`, if given, is called
/// with the simulated time about every 0.1 s of wall time (errors in it are ignored).
#[pyfunction]
#[pyo3(signature = (scenario_json, progress=None))]
fn simulate_crane<'py>(py: Python<'py>, scenario_json: &str, progress: Option<Py<PyAny>>) -> PyResult<Bound<'py, PyDict>> {
    let p = prepare(py, scenario_json)?;
    let result = py.detach(|| {
        let mut report = |t: f64| {
            if let Some(cb) = &progress {
                Python::attach(|py| {
                    let _ = cb.call1(py, (t,));
                });
            }
        };
        simulate_with_progress(&p.chain, &p.q0, &p.qd0, &p.settings, &mut report)
    });
    match result {
        Ok(out) => output_dict(py, out),
        Err(fail) => {
            let partial = output_dict(py, fail.partial)?;
            Err(errors::sim_error(py, &fail.error, Some(partial.into_any())))
        }
    }
}

/// Check a scenario without running it (raises `ScenarioError`).
#[pyfunction]
fn validate_crane(py: Python<'_>, scenario_json: &str) -> PyResult<()> {
    prepare(py, scenario_json).map(|_| ())
}

/// M(q, t) and h(q, q̇, t) of the crane's chain (frictionless), for checks against an
/// independent derivation.
#[pyfunction]
fn crane_dynamics<'py>(
    py: Python<'py>,
    scenario_json: &str,
    t: f64,
    q: [f64; 2],
    qd: [f64; 2],
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>)> {
    let p = prepare(py, scenario_json)?;
    let mut d = Dynamics::new(&p.chain);
    d.update(&p.chain, t, t, &q, &qd);
    let m = vec![vec![d.mass[(0, 0)], d.mass[(0, 1)]], vec![d.mass[(1, 0)], d.mass[(1, 1)]]];
    let h = vec![d.bias[0], d.bias[1]];
    let _ = d.solve(&p.chain, &[Mode::slipping(1.0, 0.0); 2], &LoopSettings::default());
    Ok((PyArray2::from_vec2(py, &m).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?, h.into_pyarray(py)))
}

/// Masses [kg], centres [m] and inertia tensors [kg·m²] of the scenario's bodies (body frame).
#[pyfunction]
fn crane_bodies<'py>(py: Python<'py>, scenario_json: &str) -> PyResult<Bound<'py, PyList>> {
    let p = prepare(py, scenario_json)?;
    let out = PyList::empty(py);
    for b in &p.chain.bodies {
        let d = PyDict::new(py);
        d.set_item("mass", b.mass)?;
        d.set_item("centre", b.com.iter().copied().collect::<Vec<_>>())?;
        let rows: Vec<Vec<f64>> = (0..3).map(|r| (0..3).map(|c| b.inertia[(r, c)]).collect()).collect();
        d.set_item("inertia", rows)?;
        d.set_item("length", b.length)?;
        out.append(d)?;
    }
    Ok(out)
}

/// The compiled engine of cranepy.
#[pymodule]
fn _engine(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_crane, m)?)?;
    m.add_function(wrap_pyfunction!(validate_crane, m)?)?;
    m.add_function(wrap_pyfunction!(crane_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(crane_bodies, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
