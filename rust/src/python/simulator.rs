//! The stepping simulator for Python (`cranepy.Simulator`): advance to a time, read the state
//! as one row of the table's columns (a NumPy array, no dict or frame per call), command the
//! servos. Signals are checked as in `simulate` (Ctrl-C stops an `advance`).

use std::borrow::Cow;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::{column_kinds, errors, prepare, result_dict};
use crate::error::{ModelError, SimError};
use crate::simulate::{servo_drives, servo_of, Control, DriveRef, Stepper};

/// A run of a scenario advanced step by step; see `cranepy.Simulator`.
#[pyclass(unsendable, module = "cranepy._engine")]
pub struct Simulator {
    run: Stepper<'static>,
    drives: Vec<(String, DriveRef)>,
    /// Why the run cannot go on (an integration error ended it).
    failed: Option<String>,
}

#[pymethods]
impl Simulator {
    /// Start the scenario given as JSON at t = 0 (raises `ScenarioError` for bad input).
    #[new]
    fn new(py: Python<'_>, scenario_json: &str) -> PyResult<Self> {
        let p = prepare(py, scenario_json)?;
        let drives = servo_drives(&p.chain);
        let run = Stepper::new(Cow::Owned(p.chain), &p.q0, &p.qd0, &p.settings)
            .map_err(|f| errors::sim_error(py, &f.error, None, None))?;
        Ok(Simulator {
            run,
            drives,
            failed: None,
        })
    }

    /// The column names of the table and of `state()`, in order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.run.columns().names()
    }

    /// How Python builds each column (as `simulate`'s `kinds`).
    #[getter]
    fn kinds(&self) -> Vec<&'static str> {
        column_kinds(self.run.chain())
    }

    /// The commanded drives by name (`slew`, driven joints' names), in command-index order.
    #[getter]
    fn drives(&self) -> Vec<String> {
        self.drives.iter().map(|(n, _)| n.clone()).collect()
    }

    /// The time advanced to [s].
    #[getter]
    fn t(&self) -> f64 {
        self.run.now()
    }

    /// Run to time `t` [s] (now ≤ t ≤ t_end). Raises `Interrupted` on Ctrl-C (the run stays
    /// usable, at its last step), `IntegrationError` when the run fails (it then ends).
    fn advance(&mut self, py: Python<'_>, t: f64) -> PyResult<()> {
        if let Some(why) = &self.failed {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                "the run has failed and cannot go on: {why}"
            )));
        }
        let (now, t_end) = (self.run.now(), self.t_end());
        if !(t.is_finite() && t >= now && t <= t_end) {
            return Err(errors::model_error(
                py,
                &ModelError::invalid(
                    "t",
                    t,
                    format!("a time in [now = {now} s, t_end = {t_end} s]"),
                ),
            ));
        }
        let mut check = |_: f64| match py.check_signals() {
            Ok(()) => Control::Continue,
            Err(_) => Control::Stop,
        };
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.run.advance(t, &mut check)
        }))
        .map_err(|payload| {
            errors::internal_error(py, &crate::error::panic_text(payload.as_ref()))
        })?;
        match result {
            Ok(()) => Ok(()),
            Err(e @ SimError::Interrupted { .. }) => Err(errors::sim_error(py, &e, None, None)),
            Err(e) => {
                self.failed = Some(e.to_string());
                Err(errors::sim_error(py, &e, None, None))
            }
        }
    }

    /// Command drive number `drive` (an index into `drives`) to velocity `value` from now on.
    /// Returns whether the motion changed.
    fn command(&mut self, py: Python<'_>, drive: usize, value: f64) -> PyResult<bool> {
        let Some((name, d)) = self.drives.get(drive).cloned() else {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "drive {drive}: the commanded drives are {:?}",
                self.drives()
            )));
        };
        self.run
            .command(d, &name, value)
            .map_err(|e| errors::sim_error(py, &e, None, None))
    }

    /// The command instants [s] and commands (clipped) of drive number `drive` so far.
    fn history(&self, drive: usize) -> PyResult<(Vec<f64>, Vec<f64>)> {
        let servo = self
            .drives
            .get(drive)
            .and_then(|(_, d)| servo_of(self.run.chain(), *d))
            .ok_or_else(|| {
                pyo3::exceptions::PyIndexError::new_err(format!("drive {drive}: no such servo"))
            })?;
        let (t, u) = servo.history();
        Ok((t.to_vec(), u.to_vec()))
    }

    /// The state at the time advanced to: one value per column of `names` (a row of the table).
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.run.state())
    }

    /// The results so far, as `simulate` returns them (rows of the output grid up to now).
    fn result<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        result_dict(py, self.run.chain(), self.run.output())
    }
}

impl Simulator {
    fn t_end(&self) -> f64 {
        self.run.settings().t_end
    }
}
