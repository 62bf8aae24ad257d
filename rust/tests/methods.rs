//! The higher-order method (DOP853) against RK4 on the paper's run with friction and on the
//! free oscillation: the same motion, the same events, the same energy balance, with the
//! breakpoints, event location and stick/slip handling shared by every method.

use cranepy::integrate::{Method, StepSettings};
use cranepy::simulate::{simulate, Settings};

mod common;
use common::{col, free_swing_crane, paper_crane};

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn method_settings(method: Method, rtol: f64, atol: f64, max_step: f64) -> Settings {
    Settings {
        step: StepSettings {
            rtol,
            atol,
            max_step,
            method,
            ..StepSettings::default()
        },
        ..Settings::default()
    }
}

/// The paper run with friction (docs/model.md §10) at tight tolerances: DOP853 and RK4 agree on the
/// 0.01 s grid and find the same 88 events (joint, kind, time within 1e-7 s), and the power
/// balance E − E(0) = W_drive + W_friction holds on every row of DOP853's run as on RK4's.
#[test]
fn paper_run_dop853_agrees_with_rk4() {
    let chain = paper_crane(true);
    let run = |s: &Settings| simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], s).unwrap();
    let rk4 = run(&method_settings(Method::Rk4, 1e-11, 1e-13, 1e-3));
    let dop = run(&method_settings(Method::Dop853, 1e-12, 1e-15, 0.05));
    assert_eq!(rk4.events.len(), 88);
    assert_eq!(dop.events.len(), rk4.events.len());
    let mut worst_dt: f64 = 0.0;
    for (a, b) in dop.events.iter().zip(&rk4.events) {
        assert_eq!((&a.joint, a.kind), (&b.joint, b.kind), "{a:?} vs {b:?}");
        worst_dt = worst_dt.max((a.t - b.t).abs());
        assert!((a.t - b.t).abs() < 1e-7, "{a:?} vs {b:?}");
    }
    assert_eq!(dop.breakpoints, 7);
    let mut worst: f64 = 0.0;
    for name in ["theta1", "theta2", "dtheta1", "dtheta2"] {
        let d = max_diff(col(&dop, name), col(&rk4, name));
        worst = worst.max(d);
        assert!(d < 1e-8, "{name}: max difference {d:e}");
    }
    // The stick/slip modes agree row by row.
    for name in ["mode1", "mode2"] {
        assert_eq!(col(&dop, name), col(&rk4, name), "{name}");
    }
    // Power balance (the works are state components, integrated by the method like the motion).
    let (e, wd, wf) = (
        col(&dop, "E"),
        col(&dop, "W_drive"),
        col(&dop, "W_friction"),
    );
    let scale = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    let mut worst_balance: f64 = 0.0;
    for i in 0..e.len() {
        let r = (e[i] - e[0] - wd[i] - wf[i]).abs();
        worst_balance = worst_balance.max(r / scale);
        assert!(r <= 1e-8 * scale, "row {i}: balance off by {r:e} J");
    }
    // Friction only dissipates, and a stuck joint's rows are exactly constant (the interpolant
    // reproduces a component that does not change).
    let t = col(&dop, "t");
    for i in 1..wf.len() {
        assert!(wf[i] <= wf[i - 1], "row {i}: W_friction rose");
    }
    let th1 = col(&dop, "theta1");
    let last_stick = dop
        .events
        .iter()
        .rfind(|ev| ev.joint == "omega")
        .map(|ev| ev.t)
        .unwrap();
    let stuck: Vec<f64> = (0..t.len())
        .filter(|&i| t[i] > last_stick + 0.01)
        .map(|i| th1[i])
        .collect();
    assert!(stuck.len() > 100 && stuck.iter().all(|&x| x == stuck[0]));
    eprintln!(
        "paper, DOP853 rtol 1e-12 vs RK4 rtol 1e-11: max |Δ| on the grid {worst:.2e}, events \
         within {worst_dt:.2e} s, balance {worst_balance:.2e}; DOP853 {:?}; RK4 {:?}",
        dop.stats, rk4.stats
    );
}

/// The free oscillation (boom tip fixed, no friction, θ = (0.1, 0.2) rad, 30 s): DOP853 at
/// rtol 1e-8 is within 1e-8 rad of a tight RK4 reference at the end in ~200 steps (RK4 with
/// step doubling needs ~1300 at the same tolerance). Pinned statistics, observed when written.
#[test]
fn free_oscillation_dop853_takes_few_steps() {
    let chain = free_swing_crane();
    let run = |s: Settings| {
        let s = Settings {
            output_step: 30.0,
            ..s
        };
        simulate(&chain, &[0.1, 0.2], &[0.0, 0.0], &s).unwrap()
    };
    let reference = run(method_settings(Method::Rk4, 1e-13, 1e-16, 5e-4));
    let dop = run(method_settings(Method::Dop853, 1e-8, 1e-11, 1.0));
    let err = ["theta1", "theta2"]
        .iter()
        .map(|n| (col(&dop, n)[1] - col(&reference, n)[1]).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "free oscillation, DOP853 rtol 1e-8: error {err:.2e}, {:?}",
        dop.stats
    );
    assert!(err < 1e-8, "error at 30 s {err:e}");
    assert!(
        (190..=210).contains(&dop.stats.steps),
        "steps {}",
        dop.stats.steps
    );
    assert!(dop.stats.rejected <= 5, "rejected {}", dop.stats.rejected);
    // 12 evaluations a step; the continuous extension's 3 only for the last step, the one
    // step with a row inside it (plus f at the start and at the landing on t_end).
    let tries = dop.stats.steps + dop.stats.rejected;
    assert_eq!(dop.stats.rhs_evals, 12 * tries + 3 + 2, "{:?}", dop.stats);
    // With a row every 0.01 s every step is interpolated: the same steps and the same end,
    // bit for bit (the extension is output only), 3 evaluations more for each accepted step.
    let gridded = simulate(
        &chain,
        &[0.1, 0.2],
        &[0.0, 0.0],
        &method_settings(Method::Dop853, 1e-8, 1e-11, 1.0),
    )
    .unwrap();
    assert_eq!(gridded.stats.steps, dop.stats.steps);
    let extended = 3 * gridded.stats.steps;
    assert_eq!(
        gridded.stats.rhs_evals,
        12 * tries + extended + 2,
        "{:?}",
        gridded.stats
    );
    for name in ["theta1", "theta2", "dtheta1", "dtheta2"] {
        assert_eq!(
            col(&gridded, name).last().unwrap().to_bits(),
            col(&dop, name)[1].to_bits(),
            "{name}"
        );
    }
}

/// At loose tolerances every method finds the paper run's 88 events, no more: a band edge that
/// the step's interpolant puts past ε but the retaken step does not (at rtol 1e-6 DOP853's
/// interpolant and its retaken step differ by 2e-7 rad/s in the velocity, a fifth of the
/// band's 1e-6 rad/s) is located again from there, instead of entering the band and leaving it
/// at the same instant (90 events with DOP853 and 106 with Dormand–Prince before).
#[test]
fn loose_tolerances_find_every_event_once() {
    let chain = paper_crane(true);
    let run = |s: &Settings| simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], s).unwrap();
    let reference = run(&method_settings(Method::Rk4, 1e-11, 1e-13, 1e-3));
    assert_eq!(reference.events.len(), 88);
    for method in Method::ALL {
        for rtol in [1e-4, 1e-6, 1e-7] {
            let out = run(&method_settings(method, rtol, rtol * 1e-3, 0.2));
            let label = format!("{} rtol {rtol:e}", method.name());
            assert_eq!(out.events.len(), 88, "{label}");
            for (a, b) in out.events.iter().zip(&reference.events) {
                assert_eq!(
                    (&a.joint, a.kind),
                    (&b.joint, b.kind),
                    "{label}: {a:?} vs {b:?}"
                );
                // The times move with the tolerance (measured: at most 21·rtol, Dormand–Prince
                // at rtol 1e-7; a time at a band edge is a velocity error over an acceleration).
                assert!((a.t - b.t).abs() < 30.0 * rtol, "{label}: {a:?} vs {b:?}");
            }
        }
    }
}
