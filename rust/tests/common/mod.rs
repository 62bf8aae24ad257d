//! Helpers shared by the integration tests: each test file says `mod common;` and imports what
//! it uses. Reading a run's columns, the step settings of the comparisons with closed forms,
//! the paper's crane and its free swing, and the bit-for-bit comparison of two runs' tables.
//!
//! Every test target compiles this module on its own and uses only part of it, so the helpers
//! one target leaves alone would be dead code there: the lint is off for the module as a whole
//! (a per-function allowance would have to follow which targets use what).
//! `tests/test_rust_test_helpers.py` checks instead that each helper is used by some target.
#![allow(dead_code)]

use cranepy::drive::Input;
use cranepy::integrate::StepSettings;
use cranepy::model::{Chain, CraneSpec};
use cranepy::simulate::{Output, Settings};

/// Column `name` of a run's table; panics naming a column the run does not have.
pub fn col<'a>(out: &'a Output, name: &str) -> &'a [f64] {
    out.table
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// Settings for a run to `t_end` [s] with rows every `output_step` [s], tolerances `rtol`,
/// `atol` and steps of at most 10 ms (the rest the defaults).
pub fn settings(t_end: f64, output_step: f64, rtol: f64, atol: f64) -> Settings {
    Settings {
        t_end,
        output_step,
        step: StepSettings {
            rtol,
            atol,
            max_step: 1e-2,
            ..StepSettings::default()
        },
        ..Settings::default()
    }
}

/// [`settings`] at rtol 1e-11, atol 1e-13: comparisons with closed forms at the 1e-9 level.
pub fn tight(t_end: f64, output_step: f64) -> Settings {
    settings(t_end, output_step, 1e-11, 1e-13)
}

/// The paper's crane (docs/model.md §10), with the joint friction of Table II or without.
pub fn paper_crane(friction: bool) -> Chain {
    Chain::crane(CraneSpec::paper(friction)).unwrap()
}

/// The paper's crane without friction and with its drives held: the slew at φ = `slew` and the
/// rotator at Φ = `rotation` [rad], the boom tip fixed. Its motion is a free swing.
pub fn free_swing_spec(slew: f64, rotation: f64) -> CraneSpec {
    let mut spec = CraneSpec::paper(false);
    spec.slew = Input::fixed(slew);
    spec.rotation = Input::fixed(rotation);
    spec
}

/// [`free_swing_spec`] at φ = Φ = 0 as a chain.
pub fn free_swing_crane() -> Chain {
    Chain::crane(free_swing_spec(0.0, 0.0)).unwrap()
}

/// Two runs' tables bit for bit: the same columns, the same rows, every value with the same
/// bits. Where they differ, the first row that does and the events up to it are printed.
pub fn assert_same_table(a: &Output, b: &Output) {
    assert_eq!(a.table.names, b.table.names);
    let first = (0..a.table.rows().min(b.table.rows())).find(|&i| {
        a.table
            .columns()
            .zip(b.table.columns())
            .any(|(x, y)| x[i].to_bits() != y[i].to_bits())
    });
    if let Some(i) = first {
        let t = a.table.column("t").unwrap()[i];
        let ea: Vec<_> = a
            .events
            .iter()
            .filter(|e| e.t <= t + 0.02)
            .map(|e| (e.t, e.kind))
            .collect();
        let eb: Vec<_> = b
            .events
            .iter()
            .filter(|e| e.t <= t + 0.02)
            .map(|e| (e.t, e.kind))
            .collect();
        eprintln!("first difference in row {i}, t = {t} s; events there\n{ea:?}\n{eb:?}");
    }
    assert_eq!(a.table.rows(), b.table.rows());
    for (name, (x, y)) in a
        .table
        .names
        .iter()
        .zip(a.table.columns().zip(b.table.columns()))
    {
        for (i, (u, v)) in x.iter().zip(y).enumerate() {
            assert_eq!(u.to_bits(), v.to_bits(), "{name}[{i}]: {u} vs {v}");
        }
    }
}
