"""Passive elements (docs/model.md §11): viscous joint damping, link brakes, wind and air drag.

Each test checks the engine against an answer computed here, independently of it:

- damping: the logarithmic decrement and the damped period of a small free swing against the
  linear damped oscillator J·θ̈ + c·θ̇ + m·g·l·θ = 0; E − E₀ = W_damping row by row;
- link brake (μ = 0, the capacity is the brake alone): held exactly below M_bS, breaking away
  above it, and coming to rest where the kinetic brake stops the swing (the energy equation
  solved here by bisection), including the Karnopp band where the static level still holds;
- steady wind: the chain settles at the root of the static generalized forces (gravity and
  drag at rest, projected box areas), computed here from the kinematics of docs/model.md §2;
- the energy balance with every source on, the signs and orders of the works, and the
  metrics against the table;
- E never increases with the drive at rest (hypothesis);
- errors name their field; TOML, CLI and sweeps carry the new fields.

Run with ``pytest -s`` to see the numbers reached.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cranepy
import cranepy.cli
from cranepy import Body, Constant, Joint, Scenario, ScenarioError, Tabulated, Trapezoid, Wind

G = 9.81

# The link of Table I as a pendulum: a 0.1 × 0.15 × 1.0 m steel box hanging from its top end.
LINK_DIMS = (0.1, 0.15, 1.0)
LINK_DENSITY = 7700.0
LINK_MASS = LINK_DENSITY * LINK_DIMS[0] * LINK_DIMS[1] * LINK_DIMS[2]
LINK_L = LINK_DIMS[2] / 2.0                                             # pivot → centre [m]
# about the pivot axis (y): I_c,yy = m/12·(a² + c²), plus m·l² (parallel axes)
LINK_J = LINK_MASS / 12.0 * (LINK_DIMS[0] ** 2 + LINK_DIMS[2] ** 2) + LINK_MASS * LINK_L ** 2
MGL = LINK_MASS * G * LINK_L
BOOM = (2.898, 5.298)                                                   # ρ, h: the pivot [m]


def pendulum(theta0: float = 0.0, dtheta0: float = 0.0, t_end: float = 5.0, **joint: float) -> Scenario:
    """The link alone on a free joint about y of the (fixed) lifting plane: a pendulum from the
    pivot (ρ, 0, h); no slew."""
    return Scenario(bodies=(Body(dims=LINK_DIMS, density=LINK_DENSITY),),
                    joints={"omega": Joint(axis="y", coordinate="theta1", **joint)},
                    boom_radius=BOOM[0], boom_height=BOOM[1],
                    initial={"theta1": theta0, "dtheta1": dtheta0}, t_end=t_end)


def col(r: cranepy.Result, name: str) -> np.ndarray:
    return r.table[name].to_numpy()


def bisect(f, lo: float, hi: float) -> float:
    """The root of f in [lo, hi] (f(lo), f(hi) of opposite signs), to the last bit."""
    flo = f(lo)
    assert flo * f(hi) < 0.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        fm = f(mid)
        if (fm < 0.0) == (flo < 0.0):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def first_turning_point(theta0: float, moment: float) -> float:
    """Where a swing that starts at rest at θ₀ > 0 against a constant opposing moment M first
    stops: the root θ₁ < θ₀ of m·g·l·(cos θ₁ − cos θ₀) = M·(θ₀ − θ₁), written for d = θ₀ − θ₁ > 0
    without cancellation: m·g·l·sin(θ₀ − d/2)·sin(d/2)/(d/2) = M."""
    def g(d: float) -> float:
        return MGL * math.sin(theta0 - d / 2.0) * (math.sin(d / 2.0) / (d / 2.0)) - moment

    d_max = 2.0 * theta0           # g(0) = m g l sin θ₀ − M > 0; g(2θ₀) = −M < 0
    return theta0 - bisect(g, 1e-300, d_max)


# --------------------------------------------------------------------------------------------
# 1. viscous damping: the damped oscillator


@pytest.mark.parametrize("c", [5.0, 40.0])
def test_damping_log_decrement_and_energy(c: float) -> None:
    """A frictionless pendulum with joint damping c [N·m·s/rad], released at rest from 1e-3 rad:
    the decay between successive peaks is the damped oscillator's, δ = 2πζ/√(1 − ζ²),
    ζ = c/(2√(J·m·g·l)); the peaks are T_d = 2π/(ω_n√(1 − ζ²)) apart; and the energy lost is
    exactly the damping's work, E − E₀ = W_damping, row by row."""
    theta0 = 1e-3
    r = cranepy.simulate(pendulum(theta0, t_end=10.0, damping=c).replace(output_step=0.005))
    t, th = col(r, "t"), col(r, "theta1")
    zeta = c / (2.0 * math.sqrt(LINK_J * MGL))
    delta = 2.0 * math.pi * zeta / math.sqrt(1.0 - zeta ** 2)
    t_d = 2.0 * math.pi / (math.sqrt(MGL / LINK_J) * math.sqrt(1.0 - zeta ** 2))

    # Peaks: the released start (θ̇ = 0 at a maximum), then the vertex of the parabola through
    # the three rows around each interior maximum.
    peaks, times = [theta0], [0.0]
    for i in range(1, len(t) - 1):
        if th[i] > th[i - 1] and th[i] >= th[i + 1]:
            y0, y1, y2 = th[i - 1], th[i], th[i + 1]
            den = y0 - 2.0 * y1 + y2
            s = 0.5 * (y0 - y2) / den                    # vertex offset in steps
            peaks.append(y1 - 0.25 * (y0 - y2) * s)
            times.append(t[i] + s * (t[1] - t[0]))
    peaks_a, times_a = np.array(peaks), np.array(times)
    assert len(peaks_a) >= 5
    decrements = np.log(peaks_a[:-1] / peaks_a[1:])
    periods = np.diff(times_a)
    err_delta = np.max(np.abs(decrements / delta - 1.0))
    err_period = np.max(np.abs(periods / t_d - 1.0))

    e = col(r, "E")
    w = col(r, "W_damping")
    balance = np.max(np.abs(e - e[0] - w))
    print(f"\nc = {c}: zeta = {zeta:.6f}, delta = {delta:.6f}; rel. error of the decrement {err_delta:.2e}, "
          f"of the period {err_period:.2e}; max|E - E0 - W_damping| = {balance:.2e} J "
          f"(W_damping(end) = {w[-1]:.3e} J)")
    assert err_delta < 1e-4
    assert err_period < 1e-4
    assert w[-1] < 0.0
    assert balance <= 1e-5 * abs(w[-1])
    # the damping moment and its power, row by row
    np.testing.assert_allclose(col(r, "M_d1"), -c * col(r, "dtheta1"), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(col(r, "P_damping"), -c * col(r, "dtheta1") ** 2, rtol=1e-12, atol=1e-18)
    assert np.all(np.diff(w) <= 0.0)
    assert r.summary()["energy_damping"] == pytest.approx(-w[-1], rel=1e-12)


def test_still_air_damps_the_swing() -> None:
    """Air drag in still air (Wind() with all components 0) only takes energy out:
    E − E₀ = W_aero ≤ 0, non-increasing, and the drag opposes the centre's motion."""
    r = cranepy.simulate(pendulum(0.3, t_end=4.0, damping=0.0).replace(wind=Wind()))
    e, w = col(r, "E"), col(r, "W_aero")
    assert np.max(np.abs(e - e[0] - w)) <= 1e-10 * np.max(np.abs(e))
    assert w[-1] < -1e-3
    assert np.all(np.diff(w) <= 1e-12 * abs(w[-1]))
    # drag along −v_C: P_aero = F·v_C = −½ρ_a·C_d·A·|v_C|³ ≤ 0 on every row
    assert np.all(col(r, "P_aero") <= 0.0)
    assert r.summary()["work_aero"] == pytest.approx(w[-1], rel=1e-12)


# --------------------------------------------------------------------------------------------
# 2. the link brake with μ = 0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_brake_holds_below_its_static_moment(sign: float) -> None:
    """m·g·l·sin θ₀ slightly below M_bS: the pendulum is held at θ₀ exactly, stuck throughout,
    and the brake carries the whole gravity moment."""
    theta0 = sign * 0.1
    hold = MGL * math.sin(abs(theta0))
    r = cranepy.simulate(pendulum(theta0, t_end=3.0, brake_static=hold * (1.0 + 1e-6), brake_kinetic=0.5 * hold))
    assert np.all(col(r, "theta1") == theta0)
    assert np.all(col(r, "dtheta1") == 0.0)
    assert set(r.table["mode1"].cast(pl.String).to_list()) == {"stick"}
    assert r.events["kind"].to_list() == ["initial"]
    # the moment friction (= the brake) holds: +m g l sin θ₀ (it carries gravity's −m g l sin θ₀)
    np.testing.assert_allclose(col(r, "M_f1"), sign * hold, rtol=1e-12)
    np.testing.assert_allclose(col(r, "M_b1"), hold, rtol=1e-12)   # reported as a magnitude
    assert np.all(col(r, "W_brake") == 0.0)
    # sign convention: a positive θ₁ moves the centre towards −X
    np.testing.assert_allclose(col(r, "C1_x"), BOOM[0] - LINK_L * math.sin(theta0), rtol=0, atol=1e-14)


def test_brake_breaks_away_above_its_static_moment() -> None:
    """m·g·l·sin θ₀ slightly above M_bS (0.1 %): the joint breaks away at once towards the
    vertical, leaves the stick band and swings on the kinetic brake."""
    theta0 = 0.1
    hold = MGL * math.sin(theta0)
    r = cranepy.simulate(pendulum(theta0, t_end=2.0, brake_static=hold * (1.0 - 1e-3), brake_kinetic=0.5 * hold))
    ev = r.events
    assert ev["kind"][0] == "initial" and ev["to"][0] == "slip-"
    assert "leave_band" in ev["kind"].to_list()
    th = col(r, "theta1")
    # The swing against M_bK = m g l sin θ₀ / 2 turns at θ₁ of the energy equation (≈ −8.3e-5
    # rad, where |m g l sin θ₁| ≪ M_bS: it sticks there). The first 0.7 ms, until |θ̇| leaves
    # the band, run on M_bS instead (about 3e-10 rad of travel): hence 1e-8.
    theta1 = first_turning_point(theta0, 0.5 * hold)
    assert r.table["mode1"][-1] == "stick"
    assert th.min() == th[-1]
    assert abs(th[-1] - theta1) < 1e-8


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_kinetic_brake_stops_the_swing_where_energy_says(sign: float) -> None:
    """From rest at θ₀ = 0.3 rad (m·g·l·sin θ₀ = 167 N·m > M_bS = 150 N·m) against M_bK = 100
    N·m: the first turning point θ₁ solves m·g·l(cos θ₁ − cos θ₀) = M_bK(θ₀ − θ₁), and there
    m·g·l·|sin θ₁| ≈ 31.6 N·m ≤ M_bS, so the joint sticks at θ₁ for good. All the energy lost
    is the brake's work."""
    theta0, m_bs, m_bk = 0.3, 150.0, 100.0
    theta1 = first_turning_point(theta0, m_bk)
    assert MGL * math.sin(theta0) > m_bs and MGL * abs(math.sin(theta1)) <= m_bs
    r = cranepy.simulate(pendulum(sign * theta0, t_end=3.0, brake_static=m_bs, brake_kinetic=m_bk))
    th = col(r, "theta1")
    err = abs(th[-1] - sign * theta1)
    stick = r.events.filter(pl.col("kind") == "stick")
    print(f"\nsign {sign:+.0f}: theta1 = {sign * theta1:.15f} (bisection), engine {th[-1]:.15f}, "
          f"|error| = {err:.2e} rad; stuck at t = {stick['t'][0]:.6f} s")
    assert err < 1e-8
    assert stick.height == 1 and r.table["mode1"][-1] == "stick"
    assert r.events["to"][0] == ("slip-" if sign > 0 else "slip+")
    # never past θ₁: the first turning point is the last
    assert np.all(sign * th >= theta1 - 1e-12)
    # slipping rows carry the kinetic brake; the stuck rows hold m g l sin θ₁
    slipping = np.abs(col(r, "dtheta1")) > 1e-6
    np.testing.assert_allclose(col(r, "M_b1")[slipping], m_bk, rtol=1e-12)
    np.testing.assert_allclose(col(r, "M_f1")[slipping], sign * m_bk, rtol=1e-12)
    np.testing.assert_allclose(col(r, "M_f1")[-1], MGL * math.sin(th[-1]), rtol=1e-12)
    # energy: all of it goes into the brake, which is all of friction here (μ = 0)
    e, wb, wf = col(r, "E"), col(r, "W_brake"), col(r, "W_friction")
    np.testing.assert_allclose(wb, wf, rtol=0, atol=1e-12)
    assert np.max(np.abs(e - e[0] - wb)) <= 1e-9
    np.testing.assert_allclose(-wb[-1], m_bk * (theta0 - theta1), rtol=1e-8)
    s = r.summary()
    assert s["energy_brake"] == pytest.approx(-wb[-1], rel=1e-12)
    assert s["max_M_b1"] == pytest.approx(m_bs, rel=1e-12)    # the static level at breakaway
    np.testing.assert_allclose(col(r, "C1_x"), BOOM[0] - LINK_L * np.sin(th), rtol=0, atol=1e-13)


def test_static_brake_level_holds_in_the_stick_band() -> None:
    """M_bS only 1e-6 below m·g·l·sin θ₀: the joint breaks away, but within Karnopp's band the
    static level M_bS still applies (docs/model.md §7, §11), and the tiny swing stops before the
    velocity ever leaves the band: at the turning point of the energy equation with M_bS."""
    theta0 = 0.1
    m_bs = MGL * math.sin(theta0) * (1.0 - 1e-6)
    r = cranepy.simulate(pendulum(theta0, t_end=2.0, brake_static=m_bs, brake_kinetic=0.5 * m_bs))
    kinds = r.events["kind"].to_list()
    assert kinds[0] == "initial" and "leave_band" not in kinds and "stick" in kinds
    assert np.max(np.abs(col(r, "dtheta1"))) < 1e-6
    theta1 = first_turning_point(theta0, m_bs)
    final = col(r, "theta1")[-1]
    print(f"\nband: moved {theta0 - final:.6e} rad, expected {theta0 - theta1:.6e} rad, "
          f"error {abs(final - theta1):.1e}")
    assert abs(final - theta1) < 1e-11


# --------------------------------------------------------------------------------------------
# 3. steady wind: the static equilibrium of the chain


def _ry(a: complex) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rx_c(a: complex) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


CRANE_DIMS = ((0.1, 0.15, 1.0), (0.15, 0.1, 0.9), (3.0, 0.4, 0.6))
CRANE_DENSITY = (7700.0, 7700.0, 900.0)
CRANE_MASS = tuple(a * b * c * d for (a, b, c), d in zip(CRANE_DIMS, CRANE_DENSITY))
CRANE_AREAS = tuple((b * c, a * c, a * b) for a, b, c in CRANE_DIMS)


def crane_kinematics(q) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """R₁, R₂, R₃ and C₁, C₂, C₃ of the crane at φ = 0, Φ = 0 (docs/model.md §2): R₁ = Ry(θ₁),
    R₂ = R₁·Rx(θ₂), R₃ = R₂; joints at the box ends, centres in the middle. q may be complex
    (complex-step derivatives)."""
    ez = np.array([0.0, 0.0, 1.0])
    omega = np.array([BOOM[0], 0.0, BOOM[1]])
    r1 = _ry(q[0])
    r2 = r1 @ _rx_c(q[1])
    r3 = r2
    l1, l2, h3 = CRANE_DIMS[0][2], CRANE_DIMS[1][2], CRANE_DIMS[2][2]
    p = omega - l1 * (r1 @ ez)
    qq = p - l2 * (r2 @ ez)
    centres = [omega - 0.5 * l1 * (r1 @ ez), p - 0.5 * l2 * (r2 @ ez), qq - 0.5 * h3 * (r3 @ ez)]
    return [r1, r2, r3], centres


def drag_forces(q, wind, rho_a: float = 1.225, cd: float = 1.0) -> list[np.ndarray]:
    """F_i = ½·ρ_a·C_d·A_i(u)·|w|·w on bodies at rest, A_i(u) = Σ_j A_ij·|e_ij·u|."""
    w = np.asarray(wind, dtype=float)
    speed = float(np.linalg.norm(w))
    u = w / speed
    rot, _ = crane_kinematics(np.asarray(q, dtype=float))
    out = []
    for i in range(3):
        area = sum(CRANE_AREAS[i][j] * abs(float(rot[i][:, j] @ u)) for j in range(3))
        out.append(0.5 * rho_a * cd * area * speed * w)
    return out


def static_generalized_forces(q, wind) -> np.ndarray:
    """Q_k = Σ_i (m_i·g + F_i)·∂C_i/∂q_k, the derivatives by complex step (exact to rounding)."""
    forces = [m * np.array([0.0, 0.0, -G]) + f for m, f in zip(CRANE_MASS, drag_forces(q, wind))]
    h = 1e-30
    out = np.zeros(2)
    for k in range(2):
        qc = np.array(q, dtype=complex)
        qc[k] += 1j * h
        _, centres = crane_kinematics(qc)
        out[k] = sum(float(f @ (c.imag / h)) for f, c in zip(forces, centres))
    return out


def static_equilibrium(wind) -> np.ndarray:
    """Newton on Q(q) = 0 from the vertical (Jacobian by central differences)."""
    q = np.zeros(2)
    for _ in range(50):
        res = static_generalized_forces(q, wind)
        jac = np.column_stack([(static_generalized_forces(q + 1e-6 * e, wind)
                                - static_generalized_forces(q - 1e-6 * e, wind)) / 2e-6 for e in np.eye(2)])
        step = np.linalg.solve(jac, -res)
        q = q + step
        if np.max(np.abs(step)) < 1e-15:
            break
    assert np.max(np.abs(static_generalized_forces(q, wind))) < 1e-8    # N·m
    return q


def windy_crane(wind: Wind, c1: float = 15000.0, c2: float = 5000.0) -> Scenario:
    joints = dict(Scenario().joints)
    joints["omega"] = Joint(axis="y", coordinate="theta1", damping=c1)
    joints["P"] = Joint(axis="x", coordinate="theta2", damping=c2)
    return Scenario(joints=joints, wind=wind, friction=False, t_end=25.0, output_step=0.05,
                    max_step=0.02, rtol=1e-10)


@pytest.mark.parametrize("w", [(15.0, 0.0, 0.0), (0.0, 15.0, 0.0), (12.0, -9.0, 2.0)],
                         ids=["along X", "along Y", "oblique"])
def test_steady_wind_equilibrium(w: tuple[float, float, float]) -> None:
    """The crane's chain (no drive, friction off, joint damping so that it settles) in a steady
    wind settles at the root of gravity plus drag at rest; a wind along +X deflects θ₁ (towards
    −θ₁: the chain moves towards +X), along +Y deflects θ₂ (towards +θ₂)."""
    q_eq = static_equilibrium(w)
    r = cranepy.simulate(windy_crane(Wind(*w)))
    final = np.array([r.table["theta1"][-1], r.table["theta2"][-1]])
    err = np.max(np.abs(final - q_eq))
    print(f"\nwind {w}: equilibrium {q_eq} (here), engine {final}, |error| {err:.2e} rad")
    assert err < 1e-8
    if w[1] == 0.0:
        assert q_eq[0] < -1e-3 and q_eq[1] == 0.0
    if w[0] == 0.0:
        assert q_eq[1] > 1e-2 and q_eq[0] == 0.0
    # at rest in the end: the drag columns are the forces of the formula, and do no work
    assert np.max(np.abs(col(r, "dtheta1")[-20:])) < 1e-9
    forces = drag_forces(final, w)
    for i, f in enumerate(forces, start=1):
        got = np.array([r.table[f"F_aero{i}_{ax}"][-1] for ax in "xyz"])
        np.testing.assert_allclose(got, f, rtol=1e-7, atol=1e-9)
    assert abs(r.table["P_aero"][-1]) < 1e-6


# --------------------------------------------------------------------------------------------
# 4. the energy balance with every source on


def everything_on(**changes) -> Scenario:
    """The paper's working cycle with friction, a link brake on P, damping on Ω and P, and a
    wind with a gust (a trapezoid in y) over a steady x component."""
    base = Scenario.paper()
    joints = dict(base.joints)
    joints["omega"] = dataclasses.replace(joints["omega"], damping=300.0)
    joints["P"] = dataclasses.replace(joints["P"], damping=150.0, brake_static=60.0, brake_kinetic=40.0)
    wind = Wind(x=3.0, y=Trapezoid(start=5.0, end=12.0, peak=12.0, ramp=2.0), z=0.0)
    return base.replace(joints=joints, wind=wind, **changes)


def test_energy_balance_with_every_source() -> None:
    """E − E(0) = W_drive + W_friction + W_damping + W_aero row by row; W_brake ≤ 0 and
    W_brake ≥ W_friction (the brake is part of friction); W_damping non-increasing; the powers
    from the moment columns; the metrics from the table."""
    sc = everything_on()
    r = cranepy.simulate(sc)
    e = col(r, "E")
    works = {k: col(r, k) for k in ("W_drive", "W_friction", "W_brake", "W_damping", "W_aero")}
    bal = e - e[0] - (works["W_drive"] + works["W_friction"] + works["W_damping"] + works["W_aero"])
    rel = np.max(np.abs(bal)) / np.max(np.abs(e))
    print(f"\nbalance: max|E - E0 - sum W| = {np.max(np.abs(bal)):.2e} J = {rel:.2e} of max|E|; "
          + ", ".join(f"{k}(end) = {v[-1]:.4f} J" for k, v in works.items()))
    assert rel < 1e-8
    # every source did something
    assert works["W_drive"][-1] > 1.0 and works["W_brake"][-1] < -1.0 and works["W_damping"][-1] < -1.0
    assert abs(works["W_aero"][-1]) > 1e-2
    assert np.all(works["W_brake"] <= 0.0)
    assert np.all(works["W_brake"] >= works["W_friction"])
    assert np.all(np.diff(works["W_damping"]) <= 0.0)
    assert np.all(np.diff(works["W_brake"]) <= 0.0)
    # powers from the moments: damping −c·θ̇, signed; the brake's M_b is a magnitude
    for k, c in ((1, 300.0), (2, 150.0)):
        np.testing.assert_allclose(col(r, f"M_d{k}"), -c * col(r, f"dtheta{k}"), rtol=1e-12, atol=1e-15)
    th1, th2 = col(r, "dtheta1"), col(r, "dtheta2")
    np.testing.assert_allclose(col(r, "P_damping"), col(r, "M_d1") * th1 + col(r, "M_d2") * th2,
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(col(r, "P_brake"), -(col(r, "M_b1") * np.abs(th1) + col(r, "M_b2") * np.abs(th2)),
                               rtol=1e-12, atol=1e-12)
    assert np.all(col(r, "M_b1") == 0.0)                       # no brake on Ω
    assert np.all((col(r, "M_b2") >= 0.0) & (col(r, "M_b2") <= 60.0 * (1 + 1e-12)))
    # the metrics are the table's
    s = r.summary()
    assert s["energy_brake"] == pytest.approx(-works["W_brake"][-1], rel=1e-12)
    assert s["energy_damping"] == pytest.approx(-works["W_damping"][-1], rel=1e-12)
    assert s["work_aero"] == pytest.approx(works["W_aero"][-1], rel=1e-12)
    assert s["energy_dissipated"] == pytest.approx(-works["W_friction"][-1], rel=1e-12)
    assert s["energy_dissipated"] >= s["energy_brake"] > 0.0
    assert s["max_M_b2"] == np.max(np.abs(col(r, "M_b2")))
    assert s["max_M_b2"] <= 60.0
    assert s["max_M_b1"] == 0.0
    names = set(cranepy.metrics(sc)["name"].to_list())
    assert {"energy_brake", "max_M_b1", "max_M_b2", "energy_damping", "work_aero"} <= names


# --------------------------------------------------------------------------------------------
# 5. with the drive at rest, E never increases


@st.composite
def passive_joint(draw, base: Joint) -> Joint:
    mu_s = draw(st.floats(0.0, 0.5))
    mu_k = mu_s * draw(st.floats(0.0, 1.0))
    b_s = draw(st.one_of(st.just(0.0), st.floats(0.0, 100.0)))
    b_k = b_s * draw(st.floats(0.0, 1.0))
    return dataclasses.replace(base, static=mu_s, kinetic=mu_k, damping=draw(st.floats(0.0, 200.0)),
                               brake_static=b_s, brake_kinetic=b_k)


@st.composite
def resting_drive_scenarios(draw) -> Scenario:
    base = Scenario()          # the crane: no slew, rotator Constant(0)
    joints = dict(base.joints)
    for name in ("omega", "P"):
        joints[name] = draw(passive_joint(joints[name]))
    angle, rate = st.floats(-0.4, 0.4), st.floats(-0.6, 0.6)
    initial = {"theta1": draw(angle), "theta2": draw(angle), "dtheta1": draw(rate), "dtheta2": draw(rate)}
    return base.replace(joints=joints, initial=initial, Phi0=draw(st.floats(-math.pi, math.pi)),
                        friction=draw(st.booleans()), slew=Constant(0.0), rotation=Constant(0.0),
                        t_end=2.0, output_step=0.01, max_step=0.01, rtol=1e-8, atol=1e-10)


@given(sc=resting_drive_scenarios())
def test_energy_never_increases_with_the_drive_at_rest(sc: Scenario) -> None:
    r = cranepy.simulate(sc)
    e = col(r, "E")
    rise = np.max(np.diff(e))
    assert rise <= 1e-9 * np.max(np.abs(e)), f"E rose by {rise:.3e} J"
    assert np.all(col(r, "W_drive") == 0.0)
    # The works are integrated as separate state components: where the brake is all of
    # friction (μ = 0) W_brake and W_friction agree only to rounding (seen: 4e-23 J apart at
    # 1.4e-12 J), hence the tolerance.
    if "W_damping" in r.table.columns:
        wd = col(r, "W_damping")
        assert np.all(np.diff(wd) <= 1e-12 * np.max(np.abs(wd)))
    if "W_brake" in r.table.columns:
        wb, wf = col(r, "W_brake"), col(r, "W_friction")
        assert np.all(wb <= 0.0)
        assert np.all(wb >= wf - (1e-9 * np.max(np.abs(wf)) + 1e-15))


# --------------------------------------------------------------------------------------------
# 6. errors name the field


def _with_joint(name: str, **changes) -> Scenario:
    base = Scenario()
    joints = dict(base.joints)
    joints[name] = dataclasses.replace(joints[name], **changes)
    return base.replace(joints=joints)


MASS_BODY = dict(mass=648.0, centre=(0.0, 0.0, -0.3), inertia=((28.08, 0.0, 0.0), (0.0, 505.4, 0.0), (0.0, 0.0, 494.6)),
                 length=0.6)


@pytest.mark.parametrize(("make", "field"), [
    (lambda: _with_joint("P", damping=-1.0), "joints.P.damping"),
    (lambda: _with_joint("omega", damping=float("inf")), "joints.omega.damping"),
    (lambda: _with_joint("P", brake_static=10.0, brake_kinetic=20.0), "joints.P.brake_kinetic"),
    (lambda: _with_joint("P", brake_static=-5.0), "joints.P.brake_static"),
    (lambda: _with_joint("Q", damping=5.0), "joints.Q.damping"),
    (lambda: Scenario(wind=Wind(air_density=-1.0)), "wind.air_density"),
    (lambda: Scenario(wind=Wind(drag_coefficient=-0.5)), "wind.drag_coefficient"),
    (lambda: Scenario(wind=Wind(x=float("nan"))), "wind.x"),
    (lambda: Scenario(wind=Wind(y=Trapezoid(start=1.0, end=3.0, peak=float("inf"), ramp=0.5))), "wind.y.peak"),
    (lambda: Scenario(bodies=(*Scenario().bodies[:2], Body(**MASS_BODY, areas=(0.24, -1.8, 1.2)))),
     "bodies[2].areas[1]"),
], ids=["damping<0", "damping inf", "brake_kinetic>static", "brake_static<0", "damping on Q", "air_density<0",
        "drag_coefficient<0", "wind.x nan", "gust peak inf", "areas<0"])
def test_errors_name_the_field(make, field: str) -> None:
    with pytest.raises(ScenarioError) as info:
        make().validate()
    assert info.value.field == field, str(info.value)
    assert field in str(info.value)
    with pytest.raises(ScenarioError) as info:        # simulate checks the same way
        cranepy.simulate(make())
    assert info.value.field == field


def test_brake_on_the_driven_joint_is_refused() -> None:
    """A brake on Q (driven) is refused, naming the joint (the engine names ``joints.Q``, not
    ``joints.Q.brake_static``: see the report)."""
    with pytest.raises(ScenarioError) as info:
        _with_joint("Q", brake_static=5.0).validate()
    assert info.value.field is not None and info.value.field.startswith("joints.Q")


def test_toml_error_names_field_and_line(tmp_path: Path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text("t_end = 5.0\n\n[joints.P]\ndamping = -2.0\n", encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        Scenario.from_toml(p)
    assert info.value.field == "joints.P.damping"
    assert f"{p}:4:" in str(info.value)


# --------------------------------------------------------------------------------------------
# 7. TOML, CLI, sweeps


def windy_paper() -> Scenario:
    """The paper's cycle, shortened and with 10 ms steps, with damping on both joints, a brake
    on P, a body given by mass properties with its face areas, and a wind of every kind of
    component."""
    base = Scenario.paper(t_end=12.0, max_step=0.01)
    joints = dict(base.joints)
    joints["omega"] = dataclasses.replace(joints["omega"], damping=200.0)
    joints["P"] = dataclasses.replace(joints["P"], damping=100.0, brake_static=50.0, brake_kinetic=30.0)
    bodies = (*base.bodies[:2], Body(**MASS_BODY, areas=(0.24, 1.8, 1.2)))
    wind = Wind(x=2.0, y=Trapezoid(start=2.0, end=8.0, peak=10.0, ramp=1.5),
                z=Tabulated((0.0, 5.0, 10.0), (0.0, 1.0, 0.0)), air_density=1.2, drag_coefficient=1.1)
    return base.replace(joints=joints, bodies=bodies, wind=wind)


def test_toml_round_trip(tmp_path: Path) -> None:
    sc = windy_paper()
    p = tmp_path / "windy.toml"
    sc.to_toml(p)
    back = Scenario.from_toml(p)
    assert back == sc
    assert back.to_engine() == sc.to_engine()
    q = tmp_path / "again.toml"
    back.to_toml(q)
    assert q.read_text() == p.read_text()
    a, b = cranepy.simulate(sc), cranepy.simulate(back)
    assert a.table.equals(b.table)
    assert {"W_damping", "W_brake", "W_aero", "F_aero3_y"} <= set(a.table.columns)


def test_toml_written_by_hand(tmp_path: Path) -> None:
    """[wind] with numbers, [wind.y] a profile table, passive fields of the crane's joints."""
    p = tmp_path / "hand.toml"
    p.write_text('t_end = 4.0\n\n[wind]\nx = 4.5\nair_density = 1.1\n\n'
                 '[wind.y]\nkind = "trapezoid"\nstart = 1.0\nend = 3.0\npeak = 8.0\nramp = 0.5\n\n'
                 '[joints.omega]\ndamping = 75.0\n\n[joints.P]\nbrake_static = 40.0\nbrake_kinetic = 25.0\n',
                 encoding="utf-8")
    sc = Scenario.from_toml(p)
    assert sc.wind == Wind(x=4.5, y=Trapezoid(start=1.0, end=3.0, peak=8.0, ramp=0.5), air_density=1.1)
    joints = dict(Scenario().joints)
    joints["omega"] = dataclasses.replace(joints["omega"], damping=75.0)
    joints["P"] = dataclasses.replace(joints["P"], brake_static=40.0, brake_kinetic=25.0)
    assert sc == Scenario(t_end=4.0, joints=joints, wind=sc.wind)


def test_cli_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sc = windy_paper()
    p = tmp_path / "windy.toml"
    sc.to_toml(p)
    out = tmp_path / "out"
    assert cranepy.cli.main(["run", str(p), "--out", str(out), "--no-plots"]) == 0
    table = pl.read_parquet(out / "table.parquet")
    assert table.equals(cranepy.simulate(sc).table)
    assert Scenario.from_toml(out / "scenario.toml") == sc


def test_sweep_over_passive_parameters() -> None:
    # 3 s after the drives stop: longer than the chain's longest period, so that every metric
    # but time_to_rest is determined (the residual swing is null below it).
    base = windy_paper().replace(t_end=13.0)
    names = cranepy.metrics(base)["name"].to_list()
    assert {"energy_brake", "energy_damping", "work_aero"} <= set(names)
    frame = cranepy.sweep(base, grid={"joints.P.damping": [0.0, 50.0], "wind.x": [0.0, 5.0]})
    assert frame.height == 4
    assert frame["error"].null_count() == 4
    assert frame["joints.P.damping"].to_list() == [0.0, 0.0, 50.0, 50.0]
    assert frame["wind.x"].to_list() == [0.0, 5.0, 0.0, 5.0]
    for m in names:
        if m != "time_to_rest":       # null while the chain still moves at t_end
            assert frame[m].null_count() == 0, m
    # a row is the run of the scenario it names
    joints = dict(base.joints)
    joints["P"] = dataclasses.replace(joints["P"], damping=50.0)
    direct = cranepy.simulate(base.replace(joints=joints, wind=dataclasses.replace(base.wind, x=5.0))).summary()
    row = frame.row(3, named=True)
    for m in names:
        assert row[m] == direct[m], m
    # the parameters matter
    assert len(set(frame["work_aero"].to_list())) == 4
    assert len(set(frame["energy_damping"].to_list())) == 4


def test_sweep_paths_into_the_wind() -> None:
    base = windy_paper()
    frame = cranepy.sweep(base, grid={"wind.y.peak": [0.0, 15.0], "wind.drag_coefficient": [0.5, 1.5],
                                      "joints.P.brake_static": [30.0, 80.0]})
    assert frame.height == 8 and frame["error"].null_count() == 8
    gust = frame.filter((pl.col("wind.drag_coefficient") == 1.5) & (pl.col("joints.P.brake_static") == 30.0))
    calm, strong = gust["work_aero"].to_list()
    assert strong > calm + 10.0              # a 15 m/s gust feeds energy in
    # the largest brake moment is the table's (≤ M_bS; M_bS itself where a row is in the band)
    brakes, results = cranepy.sweep(base, grid={"joints.P.brake_static": [30.0, 80.0]}, tables=True)
    for m_bs, metric, res in zip((30.0, 80.0), brakes["max_M_b2"], results):
        assert metric == np.max(np.abs(col(res, "M_b2")))
        assert metric <= m_bs
    assert frame["max_M_b2"].max() > 30.0
    # a path into a number is refused (wind.x is 2.0 here, not a profile)
    with pytest.raises(ScenarioError):
        cranepy.sweep(base, grid={"wind.x.peak": [1.0]})
    # invalid values give error rows, naming the field
    bad = cranepy.sweep(base, grid={"joints.P.damping": [-1.0], "wind.air_density": [1.2]})
    assert bad["error"][0] is not None and "joints.P.damping" in bad["error"][0]


def test_sweep_tables_results_carry_their_summary() -> None:
    """(Found by this file: the Results of sweep(..., tables=True) had an empty summary().)"""
    base = windy_paper().replace(t_end=4.0)
    frame, results = cranepy.sweep(base, grid={"joints.P.damping": [50.0]}, tables=True)
    assert results[0].summary() == cranepy.simulate(base.replace(joints={
        **base.joints, "P": dataclasses.replace(base.joints["P"], damping=50.0)})).summary()
