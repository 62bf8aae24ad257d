//! Tests against models with known answers.

use cranepy::dynamics::{Dynamics, LoopSettings};
use cranepy::error::SimError;
use cranepy::friction::Mode;
use cranepy::integrate::{fixed_step, StepSettings, System, RK4};
use cranepy::model::{Chain, GRAVITY};
use cranepy::simulate::{simulate, Output, Settings};

mod common;
use common::{col, free_swing_crane, free_swing_spec, paper_crane, tight};

/// Complete elliptic integral of the first kind K(k) by the arithmetic–geometric mean.
fn ellip_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0, (1.0 - k * k).sqrt());
    for _ in 0..30 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        a = an;
        b = bn;
    }
    std::f64::consts::PI / (2.0 * a)
}

/// Times where column `name` crosses zero downwards, linearly interpolated between rows.
fn down_crossings(out: &Output, name: &str) -> Vec<f64> {
    let t = col(out, "t");
    let x = col(out, name);
    (1..t.len())
        .filter(|&i| x[i - 1] > 0.0 && x[i] <= 0.0)
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * x[i - 1] / (x[i - 1] - x[i]))
        .collect()
}

#[test]
fn single_pendulum_period_matches_elliptic_integral() {
    let (m, l, ic) = (2.0, 1.5, 0.1);
    let chain = Chain::pendulum(m, l, ic).unwrap();
    let theta0 = 1.0;
    let out = simulate(&chain, &[theta0], &[0.0], &tight(20.0, 1e-4)).unwrap();
    // Compound pendulum: ω₀² = m g l / (I_c + m l²); T = 4 K(sin(θ₀/2)) / ω₀.
    let omega0 = (m * GRAVITY * l / (ic + m * l * l)).sqrt();
    let period = 4.0 * ellip_k((theta0 / 2.0).sin()) / omega0;
    let zeros = down_crossings(&out, "theta1");
    assert!(zeros.len() >= 4);
    let measured = (zeros[zeros.len() - 1] - zeros[0]) / (zeros.len() - 1) as f64;
    assert!(
        (measured - period).abs() < 1e-7 * period,
        "period {measured} vs exact {period}"
    );
}

#[test]
fn crane_small_oscillation_frequencies() {
    let spec = free_swing_spec(0.0, 0.0);
    let bodies = spec.bodies.clone();
    let (l1, l2, h3) = (bodies[0].length, bodies[1].length, bodies[2].length);
    // At θ = 0, Φ = 0 the modes decouple. About Ω (y axis): the whole chain as one compound
    // pendulum; depth of the centres below Ω:
    let depth1 = [l1 / 2.0, l1 + l2 / 2.0, l1 + l2 + h3 / 2.0];
    let num1: f64 = (0..3).map(|i| bodies[i].mass * GRAVITY * depth1[i]).sum();
    let den1: f64 = (0..3)
        .map(|i| bodies[i].inertia[(1, 1)] + bodies[i].mass * depth1[i].powi(2))
        .sum();
    // About P (x axis): bodies II and III.
    let depth2 = [l2 / 2.0, l2 + h3 / 2.0];
    let num2: f64 = (0..2)
        .map(|i| bodies[i + 1].mass * GRAVITY * depth2[i])
        .sum();
    let den2: f64 = (0..2)
        .map(|i| bodies[i + 1].inertia[(0, 0)] + bodies[i + 1].mass * depth2[i].powi(2))
        .sum();
    let expected = [
        2.0 * std::f64::consts::PI * (den1 / num1).sqrt(),
        2.0 * std::f64::consts::PI * (den2 / num2).sqrt(),
    ];
    let chain = Chain::crane(spec).unwrap();
    for (k, name) in ["theta1", "theta2"].iter().enumerate() {
        let mut q0 = [0.0, 0.0];
        q0[k] = 1e-4;
        let out = simulate(&chain, &q0, &[0.0, 0.0], &tight(12.0, 1e-4)).unwrap();
        let zeros = down_crossings(&out, name);
        let measured = (zeros[zeros.len() - 1] - zeros[0]) / (zeros.len() - 1) as f64;
        assert!(
            (measured - expected[k]).abs() < 1e-6 * expected[k],
            "{name}: period {measured} vs {}",
            expected[k]
        );
        // The other coordinate stays at rest: the modes are decoupled.
        let other = out.table.column(["theta2", "theta1"][k]).unwrap();
        assert!(
            other.iter().all(|x| x.abs() < 1e-12),
            "{name} excites the other mode"
        );
    }
}

#[test]
fn planar_double_rod_mass_matrix_is_exact() {
    let (m, l) = (3.0, 0.8);
    let chain = Chain::planar_rods(2, m, l).unwrap();
    let mut d = Dynamics::new(&chain);
    for &(t1, t2) in &[(0.0, 0.0), (0.3, -0.7), (1.2, 2.0), (-2.5, 0.4)] {
        d.update(&chain, 0.0, 0.0, &[t1, t2], &[0.0, 0.0]);
        let ml2 = m * l * l;
        let exact = [
            ml2 * (5.0 / 3.0 + f64::cos(t2)),
            ml2 * (1.0 / 3.0 + 0.5 * f64::cos(t2)),
            ml2 / 3.0,
        ];
        assert!((d.mass[(0, 0)] - exact[0]).abs() < 1e-12);
        assert!((d.mass[(0, 1)] - exact[1]).abs() < 1e-12);
        assert!((d.mass[(1, 0)] - exact[1]).abs() < 1e-12);
        assert!((d.mass[(1, 1)] - exact[2]).abs() < 1e-12);
        // Gravity: h = ∂E_P/∂q at rest.
        let g = GRAVITY;
        let h1 = m * g * l * (1.5 * t1.sin() + 0.5 * (t1 + t2).sin());
        let h2 = m * g * l * 0.5 * (t1 + t2).sin();
        // Sign convention: rotation about +y moves a point below the pivot towards +x, raising it.
        assert!((d.bias[0] - h1).abs() < 1e-11, "{} vs {h1}", d.bias[0]);
        assert!((d.bias[1] - h2).abs() < 1e-11, "{} vs {h2}", d.bias[1]);
    }
}

#[test]
fn energy_is_conserved_in_free_motion() {
    let chain = Chain::crane(free_swing_spec(0.3, 0.7)).unwrap();
    let s = Settings {
        t_end: 60.0,
        output_step: 0.01,
        step: StepSettings {
            rtol: 1e-10,
            atol: 1e-12,
            ..StepSettings::default()
        },
        ..Settings::default()
    };
    let out = simulate(&chain, &[0.3, -0.2], &[0.1, 0.4], &s).unwrap();
    let e = col(&out, "E");
    let ek = col(&out, "E_kin");
    let scale = ek.iter().cloned().fold(0.0, f64::max);
    let drift = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    assert!(
        drift < 1e-9 * scale,
        "energy drift {drift} J against kinetic scale {scale} J"
    );
    // And in absolute terms, relative to the total energy.
    assert!(drift < 1e-9 * e[0].abs());
}

#[test]
fn drive_work_equals_energy_change() {
    let chain = paper_crane(false);
    let out = simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &Settings::default()).unwrap();
    let e = col(&out, "E");
    let w = col(&out, "W_drive");
    let scale = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    assert!(scale > 1.0, "the drive must do work ({scale} J)");
    for i in 0..e.len() {
        assert!(
            (e[i] - e[0] - w[i]).abs() < 1e-8 * scale,
            "row {i}: ΔE {} vs W {}",
            e[i] - e[0],
            w[i]
        );
    }
    // The inputs end where docs/model.md §10 says.
    let phi = col(&out, "phi");
    let big_phi = col(&out, "Phi");
    assert!((phi[phi.len() - 1] - 0.75).abs() < 1e-14);
    assert!((big_phi[big_phi.len() - 1] - 1.25).abs() < 1e-14);
    // Breakpoints: slew 3, 4, 6, 7 s and rotator 7, 7.5, 9.5, 10 s (7 s shared).
    assert_eq!(out.breakpoints, 7);
}

/// A frictionless chain as a plain ODE, for fixed-step studies.
struct Plain {
    chain: Chain,
    d: Dynamics,
    anchor: f64,
}

impl System for Plain {
    fn dim(&self) -> usize {
        2 * self.chain.dof()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimError> {
        let n = self.chain.dof();
        self.d.update(&self.chain, t, self.anchor, &y[..n], &y[n..]);
        let modes = vec![Mode::slipping(1.0, 0.0); n];
        let sol = self
            .d
            .solve(&self.chain, &modes, &LoopSettings::default())?;
        dy[..n].copy_from_slice(&y[n..]);
        dy[n..].copy_from_slice(&sol.qdd);
        Ok(())
    }
    fn begin_step(&mut self, t0: f64) {
        self.anchor = t0;
    }
}

#[test]
fn rk4_converges_with_fourth_order() {
    let chain = Chain::planar_rods(2, 1.0, 1.0).unwrap();
    let mut sys = Plain {
        d: Dynamics::new(&chain),
        chain,
        anchor: 0.0,
    };
    let y0 = [0.5, -0.3, 0.0, 0.2];
    let t_end = 2.0;
    let reference = fixed_step(&mut sys, RK4, 0.0, &y0, t_end / 16000.0, 16000).unwrap();
    let errs: Vec<f64> = [400usize, 800, 1600]
        .iter()
        .map(|&n| {
            let y = fixed_step(&mut sys, RK4, 0.0, &y0, t_end / n as f64, n).unwrap();
            y.iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (order - 4.0).abs() < 0.1,
            "observed order {order} (errors {errs:?})"
        );
    }
}

/// Output rows between long steps are as accurate as the steps themselves: with step doubling
/// the dense output is the quintic Hermite through the step's midpoint, O(h⁵). A free crane
/// oscillation at rtol 1e-8 takes steps of tens of ms; sampled every 1 ms, the rows stay within
/// a few times the error at the step ends of a tight reference (a cubic interpolant between
/// the same steps, O(h⁴), is off by 2.1e-9 rad, 50 times the 4e-11 rad at the end).
#[test]
fn dense_output_between_long_steps_is_as_accurate_as_the_steps() {
    let chain = free_swing_crane();
    let run = |rtol: f64, max_step: f64| {
        let s = Settings {
            t_end: 5.0,
            output_step: 1e-3,
            step: StepSettings {
                rtol,
                atol: rtol * 1e-3,
                max_step,
                ..StepSettings::default()
            },
            ..Settings::default()
        };
        simulate(&chain, &[0.1, 0.2], &[0.0, 0.0], &s).unwrap()
    };
    let reference = run(1e-13, 1e-3);
    let coarse = run(1e-8, 1.0);
    let steps = coarse.stats.steps;
    assert!(
        steps < 250,
        "{steps} steps: the steps are long (≥ 20 ms on average)"
    );
    let err = |name: &str| {
        let (a, b) = (col(&coarse, name), col(&reference, name));
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let end = |name: &str| {
        let (a, b) = (col(&coarse, name), col(&reference, name));
        (a.last().unwrap() - b.last().unwrap()).abs()
    };
    for name in ["theta1", "theta2"] {
        let (grid, at_end) = (err(name), end(name));
        assert!(
            grid < 1e-8 && grid < 20.0 * at_end.max(1e-10),
            "{name}: max error on the 1 ms grid {grid:e} rad, at the end {at_end:e} rad"
        );
    }
}
