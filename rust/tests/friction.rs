//! Friction and stick–slip tests against known answers (docs/model.md §5–7).
//!
//! Every expectation here is computed independently of the engine's code paths: closed forms,
//! a scalar bisection written in this file, or (test 1) a small reference integrator for the
//! one-degree-of-freedom Coulomb pendulum written from first principles below.

use cranepy::drive::{Input, Profile};
use cranepy::friction::{Direction, JointFriction, Mode};
use cranepy::integrate::{EventLocator, StepSettings};
use cranepy::model::{Base, Body, Chain, CraneSpec, Joint, GRAVITY};
use cranepy::simulate::{simulate, EventKind, Output, Settings};
use nalgebra::Vector3;

mod common;
use common::{col, paper_crane};

const G: f64 = GRAVITY;

/// Tight settings for comparisons with references at the 1e-9 level: as [`common::tight`], but
/// with the default largest step.
fn tight_long_steps(t_end: f64, output_step: f64) -> Settings {
    Settings {
        t_end,
        output_step,
        step: StepSettings {
            rtol: 1e-11,
            atol: 1e-13,
            locator: EventLocator {
                time_tol: 1e-12,
                ..EventLocator::default()
            },
            ..StepSettings::default()
        },
        ..Settings::default()
    }
}

/// Plain bisection for a sign change of `f` on [a, b] (f(a) and f(b) of opposite signs).
fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let fa = f(a);
    assert!(fa * f(b) <= 0.0, "no sign change on [{a}, {b}]");
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

// ---------------------------------------------------------------------------------------------
// 1-DOF Coulomb pendulum: parameters and an independent reference solution.
// ---------------------------------------------------------------------------------------------

/// Pendulum with journal friction (no ring term can act: planar motion has no axial force).
struct Coulomb {
    m: f64,
    l: f64,
    ic: f64,
    friction: JointFriction,
}

impl Coulomb {
    fn j(&self) -> f64 {
        self.ic + self.m * self.l * self.l
    }
    /// Journal factor c(μ) = r₁ μ / √(1+μ²): capacity M = c·|R⊥| (docs/model.md §6, eq. 8–9).
    fn c(&self, mu: f64) -> f64 {
        self.friction.journal_radius * mu / (1.0 + mu * mu).sqrt()
    }
    fn chain(&self) -> Chain {
        let mut chain = Chain::pendulum(self.m, self.l, self.ic).unwrap();
        chain.joints[0].friction = Some(self.friction);
        chain
    }
    /// θ̈ and the friction moment τ while slipping in direction `s` with coefficient μ, from
    /// first principles: J θ̈ = −m g l sin θ + τ, τ = −s·c(μ)·|R⊥| and, with e_r along the rod,
    /// F = m(a − g): F·e_r = −m(l θ̇² + g cos θ), F·e_t = m(l θ̈ + g sin θ)
    /// = m(g sin θ · I_c/J + l τ/J). The loop τ ↔ |R⊥| is a contraction (factor ≈ c m l/J ≪ 1).
    fn accel(&self, th: f64, v: f64, s: f64, mu: f64) -> (f64, f64) {
        let (m, l, j) = (self.m, self.l, self.j());
        let c = self.c(mu);
        let radial = G * th.cos() + l * v * v;
        let mut tau = -s * c * m * G;
        for _ in 0..50 {
            let tang = G * th.sin() * self.ic / j + l * tau / j;
            let new = -s * c * m * (radial * radial + tang * tang).sqrt();
            let done = (new - tau).abs() <= 1e-17 * new.abs();
            tau = new;
            if done {
                break;
            }
        }
        ((-m * G * l * th.sin() + tau) / j, tau)
    }
}

/// A reference mode of the pendulum: the same hybrid states as docs/model.md §7 prescribes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum RefMode {
    Stick,
    /// Slipping in direction s (±1), `band`: |θ̇| < ε (μ_S applies).
    Slip {
        s: f64,
        band: bool,
    },
}

/// Result of the reference integration: θ and θ̇ on the output grid and the turning points.
struct Reference {
    theta: Vec<f64>,
    dtheta: Vec<f64>,
    /// (time, θ) of every velocity zero after t = 0, the last one the final stick.
    zeros: Vec<(f64, f64)>,
}

/// Integrate the Coulomb pendulum from rest at θ₀ with classical RK4 at a fixed step `h`,
/// splitting the motion into smooth segments at the band edges and velocity zeros (each
/// located by bisection on the length of the last step), and sampling on the grid i·dt.
fn reference(p: &Coulomb, theta0: f64, t_end: f64, dt: f64, h: f64) -> Reference {
    let fr = p.friction;
    let eps = fr.stick_band;
    let rk4 = |y: [f64; 2], hh: f64, mode: RefMode| -> [f64; 2] {
        let f = |y: [f64; 2]| -> [f64; 2] {
            match mode {
                RefMode::Stick => [0.0, 0.0],
                RefMode::Slip { s, band } => {
                    let mu = if band {
                        fr.static_friction
                    } else {
                        fr.kinetic_friction
                    };
                    [y[1], p.accel(y[0], y[1], s, mu).0]
                }
            }
        };
        let k1 = f(y);
        let k2 = f([y[0] + 0.5 * hh * k1[0], y[1] + 0.5 * hh * k1[1]]);
        let k3 = f([y[0] + 0.5 * hh * k2[0], y[1] + 0.5 * hh * k2[1]]);
        let k4 = f([y[0] + hh * k3[0], y[1] + hh * k3[1]]);
        [
            y[0] + hh / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            y[1] + hh / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        ]
    };
    // Event functions of a mode (fire when they fall from > 0 to ≤ 0).
    let events = |mode: RefMode, v: f64| -> [f64; 2] {
        match mode {
            RefMode::Stick => [1.0, 1.0],
            RefMode::Slip { s, band: false } => [s * v - eps, 1.0],
            RefMode::Slip { s, band: true } => [eps - s * v, s * v],
        }
    };
    // At rest: stick if the gravity moment is within the static capacity (at rest the reaction
    // is exactly m g, so the capacity is c(μ_S)·m g), else slip the way gravity pulls.
    let decide = |th: f64| -> RefMode {
        if (p.m * G * p.l * th.sin()).abs() <= p.c(fr.static_friction) * p.m * G {
            RefMode::Stick
        } else {
            RefMode::Slip {
                s: -th.sin().signum(),
                band: true,
            }
        }
    };
    let n_rows = (t_end / dt * (1.0 + 1e-12)).floor() as usize + 1;
    let mut out = Reference {
        theta: vec![theta0],
        dtheta: vec![0.0],
        zeros: vec![],
    };
    let mut y = [theta0, 0.0];
    let mut t = 0.0;
    let mut mode = decide(theta0);
    let mut next_row = 1;
    while next_row < n_rows {
        let t_row = next_row as f64 * dt;
        let step = h.min(t_row - t);
        let y_new = rk4(y, step, mode);
        let (g0, g1) = (events(mode, y[1]), events(mode, y_new[1]));
        let fired: Vec<usize> = (0..2).filter(|&i| g0[i] > 0.0 && g1[i] <= 0.0).collect();
        if fired.is_empty() {
            y = y_new;
            t = if step == t_row - t { t_row } else { t + step };
            if t == t_row {
                out.theta.push(y[0]);
                out.dtheta.push(y[1]);
                next_row += 1;
            }
            continue;
        }
        // Locate the earliest firing event by bisection on the step length.
        let mut best = (f64::INFINITY, 0usize);
        for &i in &fired {
            let hh = bisect(0.0, step, |x| {
                if x == 0.0 {
                    g0[i]
                } else {
                    events(mode, rk4(y, x, mode)[1])[i]
                }
            });
            // Take the end of the bracket where the function is ≤ 0 (as an event locator does).
            if hh < best.0 {
                best = (hh, i);
            }
        }
        let (hh, i) = best;
        y = rk4(y, hh, mode);
        t += hh;
        mode = match (mode, i) {
            (RefMode::Slip { s, band: false }, _) => RefMode::Slip { s, band: true },
            (RefMode::Slip { s, band: true }, 0) => RefMode::Slip { s, band: false },
            _ => {
                y[1] = 0.0;
                out.zeros.push((t, y[0]));
                decide(y[0])
            }
        };
    }
    out
}

/// θ at the velocity zero near row i, from the row's state and the local parabola
/// θ(t) ≈ θ_k + ½ θ̈ (t − t_k)², θ̇ = θ̈ (t − t_k)  ⇒  θ_k = θ − θ̇²/(2 θ̈). The row is within
/// 0.5 ms of the zero; the neglected cubic term is ~ |θ⃛| Δt³/6 ≈ ω³ A Δt³/6 < 1e-11 rad.
fn turning_point(th: &[f64], dth: &[f64], ddth: &[f64], i: usize) -> f64 {
    th[i] - dth[i] * dth[i] / (2.0 * ddth[i])
}

#[test]
fn coulomb_pendulum() {
    let p = Coulomb {
        m: 2.0,
        l: 1.0,
        ic: 0.05,
        friction: JointFriction {
            static_friction: 0.2,
            kinetic_friction: 0.1,
            journal_radius: 0.01,
            ring_outer_radius: 0.02,
            stick_band: 1e-6,
            ring: true,
            friction_circle: true,
            brake_static: 0.0,
            brake_kinetic: 0.0,
        },
    };
    let (m, l, j) = (p.m, p.l, p.j());
    let mgl = m * G * l;
    // Kinetic and static capacities at the small-amplitude reaction |R⊥| = m g.
    let m_k = p.c(p.friction.kinetic_friction) * m * G;
    let m_s = p.c(p.friction.static_friction) * m * G;
    // θ₀ is chosen so that the last turning point falls well inside the static band
    // |θ| ≤ asin(M_S/mgl) ≈ 1.96e-3 (closed form below: it lands at ≈ 1.59e-3), and the one
    // before well outside (≈ 3.58e-3): no threshold is marginal.
    let theta0 = 0.0195;
    let (t_end, dt) = (14.0, 1e-3);
    let out = simulate(&p.chain(), &[theta0], &[0.0], &tight_long_steps(t_end, dt)).unwrap();
    let t = col(&out, "t");
    let th = col(&out, "theta1");
    let dth = col(&out, "dtheta1");
    let ddth = col(&out, "ddtheta1");
    let mode = col(&out, "mode1");
    let e = col(&out, "E");
    let axial = col(&out, "F_Pivot_axial");

    // Planar motion: the axial force is exactly zero, so the ring term cannot act.
    assert!(
        axial.iter().all(|&x| x == 0.0),
        "axial force in planar motion"
    );

    // --- Closed form (constant friction moment M_K): the turning points θ_a → −θ_b satisfy
    // m g l (cos θ_b − cos θ_a) = M (θ_a + θ_b); with cos b − cos a = 2 sin((a+b)/2) sin((a−b)/2)
    // the trivial root b = −a divides out and the other is bracketed in (−a, a).
    let next_turn = |a: f64| -> f64 {
        bisect(-a, a, |b| {
            let s = a + b;
            let ratio = if s == 0.0 { 0.5 } else { (0.5 * s).sin() / s };
            mgl * 2.0 * ratio * (0.5 * (a - b)).sin() - m_k
        })
    };
    let stuck_limit = (m_s / mgl).asin();
    let mut closed = vec![theta0];
    while closed.last().unwrap().abs() > stuck_limit {
        let a = *closed.last().unwrap();
        closed.push(-a.signum() * next_turn(a.abs()));
    }

    // --- The engine's velocity zeros: Initial at t = 0, then a Reversal per half swing and a
    // final Stick. EnterBand/LeaveBand bracket each zero (μ_S inside the band).
    let zeros: Vec<(f64, EventKind)> = out
        .events
        .iter()
        .filter(|e| {
            matches!(
                e.kind,
                EventKind::Initial | EventKind::Reversal | EventKind::Stick
            )
        })
        .map(|e| (e.t, e.kind))
        .collect();
    assert_eq!(zeros[0], (0.0, EventKind::Initial));
    assert_eq!(
        out.events[0].to,
        Mode::Slip {
            dir: Direction::Backward,
            in_band: true
        }
    );
    assert!(zeros[1..zeros.len() - 1]
        .iter()
        .all(|z| z.1 == EventKind::Reversal));
    assert_eq!(zeros.last().unwrap().1, EventKind::Stick);
    assert_eq!(
        out.events.last().unwrap().kind,
        EventKind::Stick,
        "nothing happens after the final stick"
    );
    assert_eq!(
        zeros.len(),
        closed.len(),
        "number of half swings: engine {} vs closed form {}",
        zeros.len() - 1,
        closed.len() - 1
    );

    // Turning points from the rows nearest each zero.
    let measured: Vec<f64> = zeros
        .iter()
        .map(|&(tz, _)| {
            let i = ((tz / dt).round() as usize).min(t.len() - 1);
            if tz == 0.0 || mode[i] == 0.0 {
                th[i]
            } else {
                turning_point(th, dth, ddth, i)
            }
        })
        .collect();

    // (a) Decrement. The constant-M closed form neglects the variation of |R⊥|/(m g) =
    // √((cos θ + l θ̇²/g)² + (sin θ I_c/J + l τ/(g J))²) over a swing: −θ²/2 + lθ̇²/g + …,
    // each at most A² (lθ̇²/g ≤ (m l²/J) A²). So the friction work per half swing is off by
    // at most ≈ 1.5 A² relative, and the predicted turning point by 1.5 A² · ΔA with
    // ΔA ≈ 2 M/(m g l). Tolerance: 1.5 A² ΔA + 1e-10 (turning-point reconstruction).
    let delta_a = 2.0 * m_k / mgl;
    let mut worst_decrement: f64 = 0.0;
    let mut worst_small_angle: f64 = 0.0;
    for k in 1..measured.len() {
        let a = measured[k - 1].abs();
        let predicted = -measured[k - 1].signum() * next_turn(a);
        let tol = 1.5 * a * a * delta_a + 1e-10;
        let dev = measured[k] - predicted;
        worst_decrement = worst_decrement.max(dev.abs() / (a * a * delta_a));
        assert!(
            dev.abs() <= tol,
            "half swing {k}: turning point {} vs closed form {predicted} (tol {tol:e})",
            measured[k]
        );
        // The small-angle decrement 2M/(mgl) per half swing: the exact relation gives
        // a − b = ΔA · ((a+b)/2)/sin((a+b)/2) ≈ ΔA (1 + a²/6), so add a²/6 to the tolerance.
        let dec = a - measured[k].abs();
        worst_small_angle = worst_small_angle.max((dec - delta_a).abs() / (a * a * delta_a));
        assert!(
            (dec - delta_a).abs() <= (1.5 + 1.0 / 6.0) * a * a * delta_a + 1e-10,
            "decrement {dec} vs {delta_a}"
        );
        // Every zero before the last was outside the static band (otherwise it would have stuck).
        if k < measured.len() - 1 {
            assert!(mgl * measured[k].sin().abs() > m_s);
        }
    }

    // (b) Velocity zeros are half a period apart. Keeping the g cos θ part of |R⊥|, a half
    // swing in direction s obeys J θ̈ = −m g l sin θ − s c m g cos θ = −m g √(l² + c²) sin(θ + δ),
    // tan δ = s c/l: exactly a pendulum about θ_e = −δ (≈ ∓M/(mgl)) with the stiffness
    // m g √(l² + c²). Its half period is π √(J/(mgl)) · (1 + A'²/16 − θ_e²/4 + …), A' =
    // (|θ_a| + |θ_b|)/2 the amplitude about θ_e. The remaining l θ̇² part of |R⊥| is even
    // about mid-swing and does not move the velocity zero at first order; the next terms
    // (11A'⁴/3072, θ_e² A'², the tangential reaction) are below 1e-8 relative.
    // On top of that comes the stick band (docs/model.md §7):
    // within |θ̇| < ε the static moment M_S acts instead of M_K, so crossing the band near a
    // zero at θ_z (where the gravity moment is G = m g l |sin θ_z|, the acceleration nearly
    // constant) takes ε J/(G ± M_S) instead of ε J/(G ± M_K): the approach (+, decelerating)
    // is shortened and the departure (−, accelerating again) lengthened. Near the end,
    // where G approaches M_S, this reaches 1e-5 s, so it is accounted for explicitly:
    // swing k is longer by ε J [1/(G₋ − M_S) − 1/(G₋ − M_K)] − ε J [1/(G₊ + M_K) − 1/(G₊ + M_S)]
    // (G₋ at its starting zero, G₊ at its ending one; first order in ε, the rest ~ε²).
    // Tolerance 1e-7 relative, ten times the largest neglected term; with the plain
    // π √(J/(mgl)) alone the spacings deviate by up to 2.1e-5 relative (the A'²/16 term).
    let eps = p.friction.stick_band;
    let half = std::f64::consts::PI * (j / mgl).sqrt();
    let gravity_moment = |x: f64| mgl * x.sin().abs();
    let mut worst_period: f64 = 0.0;
    let mut worst_plain: f64 = 0.0;
    let mut band_shifts = vec![];
    for k in 1..zeros.len() {
        let (g0, g1) = (gravity_moment(measured[k - 1]), gravity_moment(measured[k]));
        let band = eps * j * (1.0 / (g0 - m_s) - 1.0 / (g0 - m_k))
            - eps * j * (1.0 / (g1 + m_k) - 1.0 / (g1 + m_s));
        band_shifts.push(band);
        let amp = 0.5 * (measured[k - 1].abs() + measured[k].abs());
        let theta_e = m_k / mgl;
        let expected = half * (1.0 + amp * amp / 16.0 - theta_e * theta_e / 4.0) + band;
        let spacing = zeros[k].0 - zeros[k - 1].0;
        let dev = (spacing - expected) / half;
        worst_period = worst_period.max(dev.abs());
        worst_plain = worst_plain.max((spacing / half - 1.0).abs());
        assert!(
            dev.abs() <= 1e-7,
            "half swing {k}: {spacing} s vs {expected} s (band shift {band:e} s)"
        );
    }

    // (c) The motion ends stuck inside the static band, and stays exactly stuck.
    let t_stick = zeros.last().unwrap().0;
    let i_stick = t.iter().position(|&x| x > t_stick).unwrap();
    let theta_final = th[i_stick];
    assert!(
        mgl * theta_final.sin().abs() <= m_s,
        "final θ {theta_final} outside the static band"
    );
    assert!(theta_final.abs() <= stuck_limit);
    assert!(
        t_stick < t_end - 2.0,
        "the run must show the stuck state for a while"
    );
    for i in i_stick..t.len() {
        assert_eq!(th[i], theta_final, "row {i}: θ moved after the final stick");
        assert_eq!(dth[i], 0.0, "row {i}: θ̇ ≠ 0 after the final stick");
        assert_eq!(mode[i], 0.0);
    }

    // (d) Energy never increases: while slipping E falls by ≳ 1e-9 J a row (M θ̇ Δt, and still
    // ≈ M θ̈ Δt²/2 ≈ 2e-9 J across a turning point), while its integration error is ~m g l θ δθ
    // ≲ 1e-13 J; the 1e-11 J allowance is far below the one and far above the other.
    let mut worst_rise = f64::NEG_INFINITY;
    for i in 1..e.len() {
        worst_rise = worst_rise.max(e[i] - e[i - 1]);
        assert!(
            e[i] <= e[i - 1] + 1e-11,
            "row {i}: E rose by {}",
            e[i] - e[i - 1]
        );
    }
    for i in i_stick..e.len() {
        assert_eq!(e[i], e[i_stick]);
    }

    // (e) The full trajectory against the independent reference integrator (RK4, h = 0.2 ms,
    // |R⊥| with all its terms, stick band with μ_S, zeros located by bisection).
    let r = reference(&p, theta0, t_end, dt, 2e-4);
    assert_eq!(r.theta.len(), th.len());
    let err_theta = th
        .iter()
        .zip(&r.theta)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let err_dtheta = dth
        .iter()
        .zip(&r.dtheta)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        err_theta < 1e-10,
        "θ differs from the reference by {err_theta:e} rad"
    );
    assert!(
        err_dtheta < 1e-9,
        "θ̇ differs from the reference by {err_dtheta:e} rad/s"
    );
    assert_eq!(r.zeros.len(), zeros.len() - 1);
    let err_zero_t = r
        .zeros
        .iter()
        .zip(&zeros[1..])
        .map(|(a, b)| (a.0 - b.0).abs())
        .fold(0.0, f64::max);
    let err_zero_th = r
        .zeros
        .iter()
        .zip(&measured[1..])
        .map(|(a, b)| (a.1 - b).abs())
        .fold(0.0, f64::max);
    assert!(
        err_zero_t < 1e-8,
        "velocity zeros differ from the reference by {err_zero_t:e} s"
    );
    assert!(
        err_zero_th < 1e-9,
        "turning points differ from the reference by {err_zero_th:e} rad"
    );

    eprintln!(
        "coulomb_pendulum: {} half swings; turning points {:?}; closed form {:?}; ΔA = {delta_a:.6e}; \
         worst deviation from the cos relation {worst_decrement:.3} A²ΔA, from 2M/(mgl) {worst_small_angle:.3} A²ΔA; half-period deviation from π√(J/mgl) up to {worst_plain:.3e}, after corrections {worst_period:.3e}; band shifts {band_shifts:?} s; \
         final θ {theta_final:.6e} (limit {stuck_limit:.6e}); max E rise {worst_rise:e} J; \
         reference: |Δθ| ≤ {err_theta:.1e}, |Δθ̇| ≤ {err_dtheta:.1e}, zeros |Δt| ≤ {err_zero_t:.1e} s, |Δθ| ≤ {err_zero_th:.1e}",
        zeros.len() - 1,
        measured,
        closed,
    );
}

#[test]
fn stuck_pendulum_stays_exactly_stuck() {
    let (m, l, ic) = (3.0, 0.8, 0.02);
    let friction = JointFriction {
        journal_radius: 0.02,
        ..JointFriction::PAPER_OMEGA
    };
    let mut chain = Chain::pendulum(m, l, ic).unwrap();
    chain.joints[0].friction = Some(friction);
    let mu = friction.static_friction;
    // At rest the reaction is m g exactly (no acceleration), so the static capacity is
    // r₁ μ_S m g/√(1+μ_S²) and the limit angle is where m g l sin θ reaches it.
    let capacity = friction.journal_radius * mu / (1.0 + mu * mu).sqrt() * m * G;
    let limit = (capacity / (m * G * l)).asin();
    let s = Settings {
        t_end: 5.0,
        ..Settings::default()
    };
    for theta0 in [0.99 * limit, -0.5 * limit, 0.0] {
        let out = simulate(&chain, &[theta0], &[0.0], &s).unwrap();
        assert_eq!(out.events.len(), 1);
        assert_eq!(out.events[0].kind, EventKind::Initial);
        assert_eq!(out.events[0].to, Mode::Stick);
        let (th, dth, mode, mf) = (
            col(&out, "theta1"),
            col(&out, "dtheta1"),
            col(&out, "mode1"),
            col(&out, "M_f1"),
        );
        assert_eq!(th.len(), 501);
        for i in 0..th.len() {
            assert_eq!(th[i], theta0);
            assert_eq!(dth[i], 0.0);
            assert_eq!(mode[i], 0.0);
            // The joint carries the gravity moment m g l sin θ₀.
            assert!((mf[i] - m * G * l * theta0.sin()).abs() <= 1e-12 * capacity);
        }
    }
    // Just above the capacity: it breaks away at t = 0, backwards for θ₀ > 0 (gravity pulls
    // θ down; τ* = m g l sin θ₀ > 0 and the slip direction is −sgn τ*), forwards for θ₀ < 0.
    for (theta0, dir) in [
        (1.001 * limit, Direction::Backward),
        (-1.001 * limit, Direction::Forward),
    ] {
        let out = simulate(
            &chain,
            &[theta0],
            &[0.0],
            &Settings {
                t_end: 0.5,
                ..Settings::default()
            },
        )
        .unwrap();
        let first = &out.events[0];
        assert_eq!((first.t, first.kind), (0.0, EventKind::Initial));
        assert_eq!(first.to, Mode::Slip { dir, in_band: true });
        let (th, mode) = (col(&out, "theta1"), col(&out, "mode1"));
        assert_eq!(mode[0], dir.sign());
        assert!(
            (th[10] - theta0) * dir.sign() > 0.0,
            "it must move the way it slips"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Breakaway at the right instant: one body under a slewing boom tip.
// ---------------------------------------------------------------------------------------------

#[test]
fn breakaway_at_the_right_instant() {
    let (rho, height) = (2.9, 5.0);
    let (start, peak, ramp) = (0.5, 0.5, 1.0);
    let k = peak / ramp; // φ̈ on the first ramp [rad/s²]
    let body = Body::cuboid("body", [0.1, 0.15, 1.0], 7700.0).unwrap();
    let (m, lc) = (body.mass, -body.com.z);
    let fr = JointFriction::PAPER_OMEGA;
    let mut joint = Joint::free("omega", "theta1", Vector3::y(), Vector3::zeros());
    joint.friction = Some(fr);
    let chain = Chain::new(
        Base::BoomTip {
            slew: Input::Rate {
                initial: 0.0,
                rate: Profile::Trapezoid {
                    start,
                    end: 4.0,
                    peak,
                    ramp,
                },
            },
            radius: Input::fixed(rho),
            height: Input::fixed(height),
        },
        vec![joint],
        vec![body],
    )
    .unwrap();

    // While stuck at θ = 0 the body turns rigidly with the lifting plane: ω = φ̇ e_z, α = φ̈ e_z,
    // its centre at radius ρ, depth l_c: a_C = (−ρ φ̇², ρ φ̈, 0) in the lifting-plane frame
    // (x radial, y normal to the plane, z up). The joint transmits F = m(a − g) =
    // m(−ρ φ̇², ρ φ̈, g) and, about Ω, N = I α + ω × I ω + (C − Ω) × F with C − Ω = (0, 0, −l_c).
    // The cuboid's principal axes are the frame's, so I α ∥ e_z and ω × I ω = 0; the y part is
    // ((0,0,−l_c) × F)_y = (−l_c)(−m ρ φ̇²) = m l_c ρ φ̇². So τ* = +m l_c ρ φ̇² (the joint holds
    // back the centrifugal swing outwards, which is θ < 0: Ry(θ) moves −z towards −x for θ > 0).
    // Axial force F·e_y = m ρ φ̈, radial |R⊥| = m √((ρ φ̇²)² + g²).
    let dphi = |t: f64| if t <= start { 0.0 } else { k * (t - start) };
    let ddphi = |t: f64| if t < start { 0.0 } else { k };
    let tau_star = |t: f64| m * lc * rho * dphi(t).powi(2);
    let (r1, r2, mu) = (fr.journal_radius, fr.ring_outer_radius, fr.static_friction);
    let capacity = |t: f64| {
        let radial = m * ((rho * dphi(t).powi(2)).powi(2) + G * G).sqrt();
        let axial = m * rho * ddphi(t);
        r1 * mu * radial / (1.0 + mu * mu).sqrt()
            + 2.0 / 3.0 * mu * axial.abs() * (r1 * r1 + r1 * r2 + r2 * r2) / (r1 + r2)
    };
    let t_star = bisect(start, start + ramp, |t| tau_star(t) - capacity(t));
    assert!(
        t_star > start + 0.1 && t_star < start + ramp - 0.1,
        "t* = {t_star} must fall inside the first ramp"
    );

    let s = Settings {
        t_end: 2.0,
        ..Settings::default()
    };
    assert_eq!(s.step.locator.time_tol, 1e-12);
    let out = simulate(&chain, &[0.0], &[0.0], &s).unwrap();
    let ev = &out.events;
    assert_eq!(
        (ev[0].t, ev[0].kind, ev[0].to),
        (0.0, EventKind::Initial, Mode::Stick)
    );
    assert_eq!(ev[1].kind, EventKind::Breakaway, "events: {ev:?}");
    assert_eq!(
        (ev[1].from, ev[1].to),
        (
            Mode::Stick,
            Mode::Slip {
                dir: Direction::Backward,
                in_band: true
            }
        )
    );
    let dt_breakaway = ev[1].t - t_star;
    // The stuck state is exact (θ, θ̇ constant) and the event function depends on t only
    // through the closed-form drive, so the located time is within the locator's 1e-12 s
    // (its bracket cannot shrink below a few ulps of t, 4.4e-16 s here).
    // The locator returns the first time known to be past the root, within its tolerance.
    assert!(
        dt_breakaway.abs() < 1e-11,
        "breakaway at {} s, expected {t_star} s",
        ev[1].t
    );
    assert!(
        dt_breakaway >= -1e-12 && dt_breakaway <= s.step.locator.time_tol + 1e-12,
        "breakaway {dt_breakaway:e} s off"
    );

    let (t, th, dth, mode, mf) = (
        col(&out, "t"),
        col(&out, "theta1"),
        col(&out, "dtheta1"),
        col(&out, "mode1"),
        col(&out, "M_f1"),
    );
    let (f_rad, f_ax) = (col(&out, "F_Omega_radial"), col(&out, "F_Omega_axial"));
    let mut worst_tau: f64 = 0.0;
    let mut worst_forces: f64 = 0.0;
    for i in 0..t.len() {
        if t[i] < t_star {
            assert_eq!(
                (th[i], dth[i], mode[i]),
                (0.0, 0.0, 0.0),
                "row {i} (t = {}) must be exactly stuck",
                t[i]
            );
            // M_f1 is τ* while stuck: compare to the closed form. Rounding in the rotated
            // frame leaves ~1e-16 of the gravity moment m g l_c in e_y·N.
            let rel = (mf[i] - tau_star(t[i])).abs() / tau_star(t[i]).max(1e-3 * m * G * lc);
            worst_tau = worst_tau.max(rel);
            assert!(
                rel < 1e-9,
                "row {i} (t = {}): M_f1 = {} vs τ* = {}",
                t[i],
                mf[i],
                tau_star(t[i])
            );
            let radial = m * ((rho * dphi(t[i]).powi(2)).powi(2) + G * G).sqrt();
            // φ̈ jumps at the breakpoint t = start; the row sampled exactly there belongs to the
            // step that ends there and shows the limit from the left (φ̈ = 0), so the axial
            // force is compared on the smooth pieces only (τ* and |R⊥| are continuous).
            let axial = if t[i] == start {
                f_ax[i]
            } else {
                m * rho * ddphi(t[i])
            };
            let dev = ((f_rad[i] - radial) / radial)
                .abs()
                .max((f_ax[i] - axial).abs() / radial);
            worst_forces = worst_forces.max(dev);
            assert!(
                dev < 1e-12,
                "row {i}: reactions ({}, {}) vs ({radial}, {axial})",
                f_rad[i],
                f_ax[i]
            );
        } else if t[i] < t_star + 0.2 {
            assert_eq!(mode[i], -1.0, "row {i} (t = {}) must slip backwards", t[i]);
            assert!(dth[i] < 0.0 && th[i] < 0.0);
        }
    }
    eprintln!(
        "breakaway: t* = {t_star:.12} s, engine {:.12} s, difference {dt_breakaway:.2e} s; τ* vs M_f1 worst {worst_tau:.1e} relative; reactions worst {worst_forces:.1e}; events {:?}",
        ev[1].t,
        ev.iter().map(|e| (e.t, e.kind)).collect::<Vec<_>>()
    );
}

// ---------------------------------------------------------------------------------------------
// 4. The paper scenario with friction: regression pins and invariants.
// ---------------------------------------------------------------------------------------------

/// The paper's run at the paper's own step control (`Settings::paper()`: max step 1 ms).
fn paper_run() -> Output {
    let chain = paper_crane(true);
    simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &Settings::paper()).unwrap()
}

/// The engine's defaults (rtol 1e-10, atol 1e-12, max step 0.2 s) against the paper's own
/// setting: the same events in the same order, at times within 1e-8 s, angles within 1e-9 rad
/// on the whole grid (the paper setting is within 4e-13 rad of the converged solution), at a
/// fraction of the steps. The step count is pinned, so that a change shows up and is looked at.
#[test]
fn defaults_reproduce_the_paper_setting() {
    let chain = paper_crane(true);
    let fine = paper_run();
    let out = simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &Settings::default()).unwrap();
    assert_eq!(out.events.len(), fine.events.len());
    for (a, b) in out.events.iter().zip(&fine.events) {
        assert_eq!(
            (&a.joint, a.kind, a.from, a.to),
            (&b.joint, b.kind, b.from, b.to)
        );
        assert!((a.t - b.t).abs() < 1e-8, "{a:?} vs {b:?}");
    }
    for name in ["theta1", "theta2"] {
        let err = col(&out, name)
            .iter()
            .zip(col(&fine, name))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "{name}: {err:e}");
    }
    assert_eq!(col(&out, "t").len(), col(&fine, "t").len());
    // Observed 2 116 steps (30 096 at the paper's setting).
    assert!(
        (2_000..=2_250).contains(&out.stats.steps),
        "steps {}",
        out.stats.steps
    );
}

#[test]
fn paper_scenario_with_friction() {
    let out = paper_run();
    let ev = &out.events;
    let count = |kind: EventKind| ev.iter().filter(|e| e.kind == kind).count();
    let counts: Vec<(EventKind, usize)> = [
        EventKind::Initial,
        EventKind::Stick,
        EventKind::Breakaway,
        EventKind::Reversal,
        EventKind::EnterBand,
        EventKind::LeaveBand,
    ]
    .into_iter()
    .map(|k| (k, count(k)))
    .collect();

    // --- Regression pins (observed with the paper's setting, then Settings::default(): RK4 with step doubling, rtol
    // 1e-9, atol 1e-12, max step 1 ms, event tolerance 1e-9 s; they held unchanged when the
    // tolerance became 1e-12 s and the dense output quintic). They are not derived from
    // theory: they record what the engine did when this test was written, so that a change
    // of the integrator, the event logic or the friction model shows up here and is looked at.
    // Reading of the pinned sequence: both joints stick at t = 0; P breaks away exactly at the
    // slew's start (3 s, a drive breakpoint: the tangential acceleration ρφ̈ = 0.72 m/s² jumps
    // on, its moment about P (~6e2 N·m) far above P's static capacity (~1e2 N·m)); Ω breaks
    // away at 3.89 s when the centrifugal moment (∝ φ̇²) reaches its capacity; each joint then
    // swings with EnterBand → Reversal → LeaveBand at every velocity zero; Ω sticks for good
    // at 19.47 s, P at 22.56 s.
    let pinned: [(&str, EventKind, f64); 6] = [
        ("omega", EventKind::Initial, 0.0),
        ("P", EventKind::Initial, 0.0),
        ("P", EventKind::Breakaway, 3.0),
        ("P", EventKind::LeaveBand, 3.000001931),
        ("omega", EventKind::Breakaway, 3.890525060),
        ("omega", EventKind::LeaveBand, 3.893774305),
    ];
    for (k, (joint, kind, t)) in pinned.iter().enumerate() {
        assert_eq!(
            (ev[k].joint.as_str(), ev[k].kind),
            (*joint, *kind),
            "event {k}: {:?}",
            ev[k]
        );
        assert!(
            (ev[k].t - t).abs() < 1e-6,
            "event {k} at {} s, pinned {t} s",
            ev[k].t
        );
    }
    assert_eq!(
        ev[2].t, 3.0,
        "P's breakaway is decided at the breakpoint itself"
    );
    assert_eq!(ev.len(), 88, "event count; by kind {counts:?}");
    assert_eq!(
        counts,
        vec![
            (EventKind::Initial, 2),
            (EventKind::Stick, 2),
            (EventKind::Breakaway, 2),
            (EventKind::Reversal, 26),
            (EventKind::EnterBand, 28),
            (EventKind::LeaveBand, 28),
        ]
    );
    let last_sticks: Vec<(&str, f64)> = ev
        .iter()
        .filter(|e| e.kind == EventKind::Stick)
        .map(|e| (e.joint.as_str(), e.t))
        .collect();
    assert_eq!((last_sticks[0].0, last_sticks[1].0), ("omega", "P"));
    assert!(
        (last_sticks[0].1 - 19.474580451).abs() < 1e-6
            && (last_sticks[1].1 - 22.559997618).abs() < 1e-6,
        "{last_sticks:?}"
    );
    // Located events: all but the two initial decisions and the breakaway at the breakpoint
    // (85), and the 27 kinks, where a slipping joint's axial force passes zero.
    assert_eq!(out.stats.event_stops, 85 + 27);
    // Steps: 30 000 steps of the 1 ms maximum plus the extra steps that end at events and
    // breakpoints (observed 30 076, none rejected: the maximum step, not the error, limits).
    assert!(
        (29_926..=30_226).contains(&out.stats.steps),
        "steps {}",
        out.stats.steps
    );
    assert!(out.stats.rejected <= 10, "rejected {}", out.stats.rejected);
    assert_eq!(out.breakpoints, 7);

    // --- Invariants.
    let t = col(&out, "t");
    let (mode1, mode2) = (col(&out, "mode1"), col(&out, "mode2"));
    let (dth1, dth2) = (col(&out, "dtheta1"), col(&out, "dtheta2"));
    // Both joints stick at t = 0 (an Initial event from and to the mode it decides: the
    // joint had no mode before), and the first row shows it.
    assert_eq!(
        (ev[0].kind, ev[0].from, ev[0].to),
        (EventKind::Initial, Mode::Stick, Mode::Stick)
    );
    assert_eq!(ev[1].to, Mode::Stick);
    assert_eq!((mode1[0], mode2[0]), (0.0, 0.0));
    // Both slip at some instant between 3 s and 10 s.
    let both_slip = (0..t.len())
        .filter(|&i| t[i] > 3.0 && t[i] < 10.0 && mode1[i] != 0.0 && mode2[i] != 0.0)
        .count();
    assert!(
        both_slip > 0,
        "no row with both joints slipping in (3, 10) s"
    );
    // Both stuck at the end, at rest.
    let n = t.len() - 1;
    assert_eq!(t[n], 30.0);
    assert_eq!((mode1[n], mode2[n], dth1[n], dth2[n]), (0.0, 0.0, 0.0, 0.0));

    // Power balance on every row: E − E(0) = W_drive + W_friction (docs/model.md §8), both works
    // integrated with the motion; 1e-8 of the largest energy change.
    let e = col(&out, "E");
    let (wd, wf) = (col(&out, "W_drive"), col(&out, "W_friction"));
    let scale = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    assert!(scale > 100.0, "the drive must do work ({scale} J)");
    let mut worst_balance: f64 = 0.0;
    for i in 0..t.len() {
        let r = (e[i] - e[0] - wd[i] - wf[i]).abs();
        worst_balance = worst_balance.max(r / scale);
        assert!(
            r <= 1e-8 * scale,
            "row {i} (t = {}): E − E(0) − W_drive − W_friction = {r:e} J",
            t[i]
        );
    }
    // Friction only dissipates: W_friction ≤ 0 and non-increasing (the dense output reproduces
    // a constant component exactly, see `stuck_rows_are_bitwise_constant_in_paper_scenario`).
    assert_eq!(wf[0], 0.0);
    let mut worst_rise = f64::NEG_INFINITY;
    for i in 1..t.len() {
        assert!(wf[i] <= 0.0);
        worst_rise = worst_rise.max(wf[i] - wf[i - 1]);
        assert!(
            wf[i] <= wf[i - 1],
            "row {i}: W_friction rose {} J",
            wf[i] - wf[i - 1]
        );
    }
    assert!(wf[n] < -100.0, "friction dissipates ({} J)", wf[n]);
    eprintln!(
        "paper: {} events {counts:?}; stats {:?}; power balance worst {worst_balance:.2e} of {scale:.1} J; W_friction(30 s) = {:.6} J, largest row-to-row rise {worst_rise:e} J",
        ev.len(),
        out.stats,
        wf[n]
    );
}

#[test]
fn stuck_rows_are_bitwise_constant_in_paper_scenario() {
    // docs/model.md §7: while stuck, θ̇ = 0 exactly and θ is constant. The integrator keeps the
    // state exact (the stuck derivative is 0.0), but output rows falling inside a step are
    // interpolated, and the cubic Hermite weights h00 + h01 = 1 only up to rounding: after Ω
    // sticks at 19.47 s, theta1 alternates by ±4.3e-19 rad (1 ulp) from row to row, and
    // W_friction by ±2.8e-14 J while both joints are stuck. (Rows that fall on a step end, as
    // in the fixed-base tests above, are exact.) Writing the interpolant as
    // y0 + h01 (y1 − y0) + h10 f0 + h11 f1 would make it exact.
    let out = paper_run();
    let t = col(&out, "t");
    for (mode_name, theta_name, rate_name) in [
        ("mode1", "theta1", "dtheta1"),
        ("mode2", "theta2", "dtheta2"),
    ] {
        let (mode, theta, rate) = (
            col(&out, mode_name),
            col(&out, theta_name),
            col(&out, rate_name),
        );
        for i in 1..t.len() {
            if mode[i] == 0.0 && mode[i - 1] == 0.0 {
                assert_eq!(rate[i], 0.0);
                assert_eq!(
                    theta[i],
                    theta[i - 1],
                    "row {i} (t = {}): stuck {theta_name} moved by {:e}",
                    t[i],
                    theta[i] - theta[i - 1]
                );
            }
        }
    }
    let (m1, m2, wf) = (
        col(&out, "mode1"),
        col(&out, "mode2"),
        col(&out, "W_friction"),
    );
    for i in 1..t.len() {
        if m1[i] == 0.0 && m2[i] == 0.0 && m1[i - 1] == 0.0 && m2[i - 1] == 0.0 {
            assert_eq!(
                wf[i],
                wf[i - 1],
                "row {i}: W_friction changed with both joints stuck"
            );
        }
    }
}

/// Two runs of the paper's chain with the same events (joint, kind, modes, in order): how far
/// apart their event times [s] and their angles on the grid [rad] are.
fn apart(a: &Output, b: &Output) -> (f64, f64) {
    assert_eq!(a.events.len(), b.events.len());
    let mut worst_t: f64 = 0.0;
    for (x, y) in a.events.iter().zip(&b.events) {
        assert_eq!(
            (&x.joint, x.kind, x.from, x.to),
            (&y.joint, y.kind, y.from, y.to)
        );
        worst_t = worst_t.max((x.t - y.t).abs());
    }
    let mut worst: f64 = 0.0;
    for name in ["theta1", "theta2"] {
        for (x, y) in col(a, name).iter().zip(col(b, name)) {
            worst = worst.max((x - y).abs());
        }
    }
    (worst_t, worst)
}

/// Short steps ([`StepSettings::short_steps`], on by default) on the paper's run at the
/// defaults and at rtol 1e-6: against the same run without them, the same events in the same
/// order, at times and with angles no farther apart than the two runs' errors against the
/// converged solution add up to (bounds set from those errors before the kinks were events:
/// defaults 5e-10 and 2.6e-10 s, 3.2e-11 and 5.7e-11 rad; rtol 1e-6: 1.0e-6 and 1.8e-6 s, 8e-8
/// and 2.3e-7 rad; observed since: 2.2e-12 s and 9.5e-13 rad, 9.8e-9 s and 3.9e-9 rad), and
/// fewer evaluations: each of the 28 reversals through a
/// stick band is three events a few microseconds apart, and two of them now cost a short step
/// and a short retake instead of a full step and a full retake.
#[test]
fn short_steps_keep_the_paper_run_for_fewer_evaluations() {
    let chain = paper_crane(true);
    for (rtol, atol, max_step, dt, dtheta, saved) in [
        (1e-10, 1e-12, 0.2, 8e-10, 1e-10, 600),
        (1e-6, 1e-9, 1.0, 3e-6, 3.5e-7, 700),
    ] {
        let run = |short_steps: bool| {
            let mut s = Settings::default();
            s.step.rtol = rtol;
            s.step.atol = atol;
            s.step.max_step = max_step;
            s.step.short_steps = short_steps;
            simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &s).unwrap()
        };
        let (short, long) = (run(true), run(false));
        let (worst_t, worst) = apart(&short, &long);
        eprintln!(
            "rtol {rtol:e}: events within {worst_t:.1e} s, angles within {worst:.1e} rad, {} vs {} evaluations",
            short.stats.rhs_evals, long.stats.rhs_evals
        );
        assert!(
            worst_t < dt,
            "rtol {rtol:e}: event times differ by {worst_t:e} s"
        );
        assert!(
            worst < dtheta,
            "rtol {rtol:e}: angles differ by {worst:e} rad"
        );
        assert!(
            short.stats.rhs_evals + saved <= long.stats.rhs_evals,
            "rtol {rtol:e}: {:?} vs {:?}",
            short.stats,
            long.stats
        );
    }
}

/// The still chain (`Settings::still_chain`, on by default: after 10 s the paper's drives have
/// stopped, and the RHS sees the base fixed and the rotator merged into the gripper)
/// against the whole chain in every RHS, at the defaults: bit for bit until 10 s, then the same
/// events, apart by what rounding grows to through the free swing's stick–slip events
/// (observed 8.9e-13 s and 4.7e-14 rad; 7e-11 s and 3.5e-12 rad before the kinks were events), far inside either run's own error against the
/// converged solution (5e-10 s, 6e-11 rad). The steps differ by what that rounding does to
/// the kinks' event functions, the axial forces near zero, each run's from its own chain
/// (observed 2 116 and 2 116; at rtol 3e-11 before the kinks' retry, 2 442 and 2 443).
#[test]
fn still_chain_moves_as_the_whole_chain() {
    let chain = paper_crane(true);
    let run = |still_chain: bool| {
        let s = Settings {
            still_chain,
            ..Settings::default()
        };
        simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &s).unwrap()
    };
    let (still, whole) = (run(true), run(false));
    let (worst_t, worst) = apart(&still, &whole);
    for name in ["theta1", "theta2"] {
        let (a, b) = (col(&still, name), col(&whole, name));
        // Bit for bit until the drives stop (row 1000 is t = 10 s).
        assert!(a[..=1000]
            .iter()
            .zip(&b[..=1000])
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    eprintln!(
        "still chain: events within {worst_t:.1e} s, angles within {worst:.1e} rad; steps {} and {}",
        still.stats.steps, whole.stats.steps
    );
    assert!(
        worst_t < 2e-10 && worst < 1e-11,
        "{worst_t:e} s, {worst:e} rad"
    );
    assert!(still.stats.steps.abs_diff(whole.stats.steps) <= still.stats.steps / 200);
}

/// Kinks located ([`Settings::kinks`], on by default). A slipping joint's friction moment has a
/// kink where its axial force passes zero (the ring's term grows with |F·e|): a step across it
/// loses its order, and its error estimate no longer measures its error. On the paper's run
/// (27 kinks), against the converged solution (rtol 1e-13, kinks located), every free angle on
/// the whole grid, with every event; atol = rtol/1000, max_step 1 s:
///
/// | | kinks located | left to the error control |
/// |---|---|---|
/// | RK4, rtol 1e-8 | 9.6e-10 rad | 7.2e-9 rad |
/// | Dormand–Prince, rtol 1e-7 | 8.0e-9 rad | 8.8e-8 rad |
/// | DOP853, rtol 1e-9 | 1.8e-11 rad | 2.9e-9 rad |
///
/// (observed). Located, each is well within what its tolerance gives a smooth run; left alone,
/// each is seven times farther off or more. The errors left alone are erratic: they follow
/// where the steps happen to straddle the kinks (DOP853's was 8.4e-9 rad before the breakaway
/// moved by 10⁻¹² of the capacity: `holds` in rust/src/hybrid.rs).
#[test]
fn located_kinks_keep_the_runs_to_their_tolerance() {
    use cranepy::integrate::Method;
    let chain = paper_crane(true);
    let mut tight = Settings::default();
    (tight.step.rtol, tight.step.atol, tight.step.max_step) = (1e-13, 1e-15, 0.01);
    let reference = simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &tight).unwrap();
    for (method, rtol, located, alone) in [
        (Method::Rk4, 1e-8, 1.5e-9, 5e-9),
        (Method::Dp54, 1e-7, 1.5e-8, 5e-8),
        (Method::Dop853, 1e-9, 1e-10, 2e-9),
    ] {
        let run = |kinks: bool| {
            let mut s = Settings {
                kinks,
                ..Settings::default()
            };
            s.step.method = method;
            (s.step.rtol, s.step.atol, s.step.max_step) = (rtol, rtol * 1e-3, 1.0);
            simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &s).unwrap()
        };
        let (with, without) = (run(true), run(false));
        let (_, err_with) = apart(&with, &reference);
        let (_, err_without) = apart(&without, &reference);
        eprintln!(
            "{method:?} rtol {rtol:e}: {err_with:.1e} rad located, {err_without:.1e} rad alone"
        );
        assert!(
            err_with < located,
            "{method:?}: {err_with:e} rad with the kinks located"
        );
        assert!(
            err_without > alone,
            "{method:?}: {err_without:e} rad without"
        );
        // `apart` checked that both have the reference's events; only the located run stopped
        // at the kinks as well.
        assert_eq!(with.stats.event_stops, reference.stats.event_stops);
    }
}

/// With μ_K = 0 a joint's moment outside the stick band is its brake's alone, with no kink at
/// F·e = 0: no kink is located there. The paper's run with μ_K = 0 on both joints is the run
/// with the kinks left alone, bit for bit (it stopped 40 times more, at kinks of a moment that
/// has none, when the kink slot followed the joint's friction rather than the level in use).
/// That equality is this scenario's: its slips inside the band, where the static level's
/// moment has its kink and the slot is watched, are short and cross no F·e = 0.
#[test]
fn no_kink_where_the_moment_has_none() {
    let mut spec = CraneSpec::paper(true);
    for f in spec.friction.iter_mut().flatten() {
        f.kinetic_friction = 0.0;
    }
    let chain = Chain::crane(spec).unwrap();
    let run = |kinks: bool| {
        let s = Settings {
            kinks,
            ..Settings::default()
        };
        simulate(&chain, &[0.0, 0.0], &[0.0, 0.0], &s).unwrap()
    };
    let (with, without) = (run(true), run(false));
    // (The event functions are evaluated more often with kink slots: their signs are taken
    // anew at each mode change.)
    let work = |o: &Output| {
        (
            o.stats.steps,
            o.stats.rejected,
            o.stats.rhs_evals,
            o.stats.event_stops,
        )
    };
    assert_eq!(work(&with), work(&without));
    assert_eq!(with.events, without.events);
    assert!(with.table == without.table);
    // It slips inside the band (40 times), where the kink slot is watched: its functions are
    // evaluated there, and taken anew at each mode change.
    let in_band = with
        .events
        .iter()
        .filter(|e| e.kind == EventKind::EnterBand)
        .count();
    assert!(in_band >= 20, "{in_band} slips inside the band");
    assert!(with.stats.event_evals > without.stats.event_evals);
}
