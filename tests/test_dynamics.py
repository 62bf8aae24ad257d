"""The engine's equations of motion against an independent derivation (docs/model.md §2–4).

``cranepy._engine.crane_dynamics`` returns M(q, t) and h(q, q̇, t) of ``M q̈ + h = τ``. Here the
same equations are derived from scratch with sympy: the kinematics of docs/model.md §2 (boom tip
r_Ω = (ρ cos φ, ρ sin φ, h), R₁ = Rz(φ)Ry(θ₁), R₂ = R₁Rx(θ₂), R₃ = R₂Rz(Φ), points P, Q, C₁..C₃),
homogeneous cuboids, L = E_K − E_P and Lagrange's equations of the second kind

    d/dt(∂L/∂θ̇ₖ) − ∂L/∂θₖ = Σⱼ Mₖⱼ θ̈ⱼ + hₖ,

with φ(t), Φ(t), ρ(t), h(t) prescribed (rheonomic). The total time derivative is taken by the
chain rule over the state (θ, θ̇) and the drive's (value, rate) pairs, so that nothing of the
engine (its kinematics, its Newton–Euler sums) is reused. The drive's values are evaluated here
from the profiles' definitions, independently of the engine.
"""

from __future__ import annotations

import functools
import math
from typing import Any, Callable

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

import cranepy
from cranepy import Body, Constant, Scenario, Tabulated, Trapezoid
from cranepy._engine import dynamics_at as crane_dynamics

G = 9.81
PAPER_DIMS = ((0.1, 0.15, 1.0), (0.15, 0.1, 0.9), (3.0, 0.4, 0.6))
PAPER_DENSITIES = (7700.0, 7700.0, 900.0)
RTOL = 1e-9

# --------------------------------------------------------------------------------------------
# The independent derivation
# --------------------------------------------------------------------------------------------

_DRIVE_NAMES = ("phi", "dphi", "ddphi", "Phi", "dPhi", "ddPhi",
                "rho", "drho", "ddrho", "hb", "dhb", "ddhb")


def _rx(a: sp.Expr) -> sp.Matrix:
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: sp.Expr) -> sp.Matrix:
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a: sp.Expr) -> sp.Matrix:
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@functools.lru_cache(maxsize=None)
def _lagrange() -> Callable[..., Any]:
    """M and h by Lagrange's equations, lambdified:
    ``f(q1, q2, u1, u2, *drive(12), *dims(9), *densities(3)) -> [M (2×2), h (2×1)]``."""
    q1, q2, u1, u2, qdd1, qdd2 = sp.symbols("q1 q2 u1 u2 qdd1 qdd2", real=True)
    (phi, dphi, ddphi, Phi, dPhi, ddPhi,
     rho, drho, ddrho, hb, dhb, ddhb) = sp.symbols(_DRIVE_NAMES, real=True)
    dims = sp.symbols("a1 b1 c1 a2 b2 c2 a3 b3 c3", positive=True)
    dens = sp.symbols("d1 d2 d3", positive=True)
    # (coordinate, its time derivative): the chain rule d/dt = Σ ∂/∂x · ẋ.
    chain = [(q1, u1), (q2, u2), (u1, qdd1), (u2, qdd2),
             (phi, dphi), (dphi, ddphi), (Phi, dPhi), (dPhi, ddPhi),
             (rho, drho), (drho, ddrho), (hb, dhb), (dhb, ddhb)]

    def ddt(e: sp.Expr) -> sp.Expr:
        return sp.Add(*[sp.diff(e, x) * xd for x, xd in chain])

    g = sp.Float(G)
    ez = sp.Matrix([0, 0, 1])
    r1 = _rz(phi) * _ry(q1)
    r2 = r1 * _rx(q2)
    r3 = r2 * _rz(Phi)
    omega = sp.Matrix([rho * sp.cos(phi), rho * sp.sin(phi), hb])
    l1, l2, h3 = dims[2], dims[5], dims[8]
    p = omega - l1 * r1 * ez
    q = p - l2 * r2 * ez
    centres = [omega - l1 / 2 * r1 * ez, p - l2 / 2 * r2 * ez, q - h3 / 2 * r3 * ez]
    kinetic = sp.S.Zero
    potential = sp.S.Zero
    for i, (rot, c) in enumerate(zip((r1, r2, r3), centres)):
        a, b, cz = dims[3 * i: 3 * i + 3]
        m = dens[i] * a * b * cz
        inertia = sp.diag(b**2 + cz**2, a**2 + cz**2, a**2 + b**2) * m / 12
        v = c.applyfunc(ddt)
        w_skew = rot.T * rot.applyfunc(ddt)  # body angular velocity, skew form
        w = sp.Matrix([w_skew[2, 1], w_skew[0, 2], w_skew[1, 0]])
        kinetic += (m * (v.T * v)[0] + (w.T * inertia * w)[0]) / 2
        potential += m * g * c[2]
    lag = kinetic - potential
    # d/dt ∂L/∂θ̇ₖ − ∂L/∂θₖ: the θ̈ⱼ terms of d/dt come from the chain entries (uⱼ, θ̈ⱼ).
    p_u = [sp.diff(lag, u) for u in (u1, u2)]
    mass = sp.Matrix([[sp.diff(pk, u) for u in (u1, u2)] for pk in p_u])
    rest = [(x, xd) for x, xd in chain if x not in (u1, u2)]
    bias = sp.Matrix([sp.Add(*[sp.diff(pk, x) * xd for x, xd in rest]) - sp.diff(lag, qk)
                      for pk, qk in zip(p_u, (q1, q2))])
    args = [q1, q2, u1, u2, phi, dphi, ddphi, Phi, dPhi, ddPhi,
            rho, drho, ddrho, hb, dhb, ddhb, *dims, *dens]
    return sp.lambdify(args, [mass, bias], "numpy", cse=True)


@pytest.fixture(scope="module")
def lagrange() -> Callable[..., Any]:
    return _lagrange()


def reference(lagrange: Callable[..., Any], q, qd, drive: dict[str, float],
              dims=PAPER_DIMS, densities=PAPER_DENSITIES) -> tuple[np.ndarray, np.ndarray]:
    flat = [x for d in dims for x in d]
    m, h = lagrange(*q, *qd, *(drive[k] for k in _DRIVE_NAMES), *flat, *densities)
    return np.asarray(m, dtype=float), np.asarray(h, dtype=float).reshape(2)


# --------------------------------------------------------------------------------------------
# The drive's values at t, from the profiles' definitions
# --------------------------------------------------------------------------------------------


def trapezoid_at(p: Trapezoid, t: float) -> tuple[float, float, float]:
    """(∫₀ᵗ f, f, f') of a velocity trapezoid that starts at ``p.start ≥ 0``."""
    k = p.peak / p.ramp
    area = p.peak * (p.end - p.start - p.ramp)
    if t <= p.start:
        return 0.0, 0.0, 0.0
    if t <= p.start + p.ramp:
        s = t - p.start
        return 0.5 * k * s * s, k * s, k
    if t <= p.end - p.ramp:
        return 0.5 * p.peak * p.ramp + p.peak * (t - p.start - p.ramp), p.peak, 0.0
    if t <= p.end:
        s = p.end - t
        return area - 0.5 * k * s * s, k * s, -k
    return area, 0.0, 0.0


def angle_at(rate: Trapezoid | Constant, angle0: float, t: float) -> tuple[float, float, float]:
    """(angle, rate, acceleration) of a coordinate whose rate is ``rate``."""
    if isinstance(rate, Constant):
        return angle0 + rate.value * t, rate.value, 0.0
    a, v, acc = trapezoid_at(rate, t)
    return angle0 + a, v, acc


def position_at(value: float | Tabulated, t: float) -> tuple[float, float, float]:
    """(value, rate, acceleration) of a boom-tip coordinate: a number, or a two-point table
    (a cubic Hermite with zero end slopes, y₀ + Δy·(3s² − 2s³)) with t inside the table."""
    if not isinstance(value, Tabulated):
        return float(value), 0.0, 0.0
    (t0, t1), (y0, y1) = value.times, value.values
    assert len(value.times) == 2 and t0 < t < t1
    dt, dy = t1 - t0, y1 - y0
    s = (t - t0) / dt
    return y0 + dy * (3 * s**2 - 2 * s**3), dy * 6 * s * (1 - s) / dt, dy * (6 - 12 * s) / dt**2


def drive_at(sc: Scenario, t: float) -> dict[str, float]:
    out: dict[str, float] = {}
    for prefix, vals in (("phi", angle_at(sc.slew, sc.phi0, t)),
                         ("Phi", angle_at(sc.rotation, sc.Phi0, t)),
                         ("rho", position_at(sc.boom_radius, t)),
                         ("hb", position_at(sc.boom_height, t))):
        out[prefix], out["d" + prefix], out["dd" + prefix] = vals
    return out


# --------------------------------------------------------------------------------------------
# Comparison
# --------------------------------------------------------------------------------------------


def engine(sc: Scenario, t: float, q, qd) -> tuple[np.ndarray, np.ndarray]:
    m, h = crane_dynamics(sc.to_engine_json(), t, list(q), list(qd))
    m, h = np.asarray(m, dtype=float), np.asarray(h, dtype=float)
    assert m.shape == (2, 2) and h.shape == (2,)
    return m, h


def bias_scale(m_ref: np.ndarray, qd, drive: dict[str, float], dims, densities) -> float:
    """The size of the individual terms of h (their sum may cancel): inertia × squared rates
    and angular accelerations, mass × length × (g + base acceleration)."""
    masses = [r * a * b * c for (a, b, c), r in zip(dims, densities)]
    length = sum(d[2] for d in dims)
    rates = (abs(qd[0]) + abs(qd[1]) + abs(drive["dphi"]) + abs(drive["dPhi"])) ** 2
    ang_acc = abs(drive["ddphi"]) + abs(drive["ddPhi"])
    base = (G + abs(drive["ddrho"]) + abs(drive["ddhb"])
            + drive["rho"] * (drive["dphi"] ** 2 + abs(drive["ddphi"]))
            + 2 * abs(drive["drho"] * drive["dphi"]))
    return float(np.abs(m_ref).max() * (rates + ang_acc) + sum(masses) * length * base)


def assert_matches(sc: Scenario, t: float, q, qd, lagrange, dims=PAPER_DIMS, densities=PAPER_DENSITIES) -> None:
    drive = drive_at(sc, t)
    m_ref, h_ref = reference(lagrange, q, qd, drive, dims, densities)
    m, h = engine(sc, t, q, qd)
    m_tol = RTOL * np.abs(m_ref).max()
    h_tol = RTOL * (np.abs(h_ref).max() + bias_scale(m_ref, qd, drive, dims, densities))
    context = f"t={t}, q={q}, qd={qd}, drive={drive}"
    assert np.abs(m - m_ref).max() <= m_tol, f"M: engine {m.tolist()} vs Lagrange {m_ref.tolist()} ({context})"
    assert np.abs(h - h_ref).max() <= h_tol, f"h: engine {h.tolist()} vs Lagrange {h_ref.tolist()} ({context})"


# --------------------------------------------------------------------------------------------
# Strategies
# --------------------------------------------------------------------------------------------

angles = st.floats(-math.pi, math.pi, allow_nan=False)
rates = st.floats(-3.0, 3.0, allow_nan=False)
states = st.tuples(st.tuples(angles, angles), st.tuples(rates, rates))
times = st.floats(4.0, 8.0, allow_nan=False)


@st.composite
def peaks(draw) -> float:
    return draw(st.sampled_from((-1.0, 1.0))) * draw(st.floats(0.05, 1.5))


@st.composite
def trapezoid_around(draw, t: float, segments=("rise", "fall")) -> Trapezoid:
    """A velocity trapezoid with t strictly inside the segment drawn (``start ≥ 1`` for
    t ≥ 4), so that its rate and acceleration at t are known exactly."""
    ramp = draw(st.floats(0.2, 1.0))
    plateau = draw(st.floats(0.05, 1.0))
    u = draw(st.floats(0.05, 0.95))
    segment = draw(st.sampled_from(segments))
    if segment == "rise":
        start = t - u * ramp
    elif segment == "hold":
        start = t - ramp - u * plateau
    else:
        start = t + (1 - u) * ramp - 2 * ramp - plateau
    return Trapezoid(start=start, end=start + 2 * ramp + plateau, peak=draw(peaks()), ramp=ramp)


@st.composite
def two_point_table(draw, t: float, lo: float, hi: float) -> Tabulated:
    t0 = draw(st.floats(0.0, t - 0.1))
    t1 = draw(st.floats(t + 0.1, t + 3.0))
    return Tabulated(times=(t0, t1), values=(draw(st.floats(lo, hi)), draw(st.floats(lo, hi))))


cuboid_dims = st.tuples(*[st.floats(0.05, 3.0)] * 3)
densities_ = st.floats(100.0, 10000.0)


# --------------------------------------------------------------------------------------------
# Tests
# --------------------------------------------------------------------------------------------


def test_derivation_is_the_paper_system(lagrange):
    """Sanity of the reference: at rest, hanging straight down, h = 0 and M is the sum of the
    bodies' moments of inertia about the joint axes (parallel-axis theorem by hand)."""
    m, h = reference(lagrange, (0.0, 0.0), (0.0, 0.0),
                     dict.fromkeys(_DRIVE_NAMES, 0.0) | {"rho": 2.898, "hb": 5.298})
    (a1, b1, c1), (a2, b2, c2), (a3, b3, c3) = PAPER_DIMS
    m1, m2, m3 = (r * a * b * c for (a, b, c), r in zip(PAPER_DIMS, PAPER_DENSITIES))
    # About y of Ω (θ₁): all three bodies; about x of P (θ₂): bodies II and III.
    i_y = (m1 / 12 * (a1**2 + c1**2) + m1 * (c1 / 2) ** 2
           + m2 / 12 * (a2**2 + c2**2) + m2 * (c1 + c2 / 2) ** 2
           + m3 / 12 * (a3**2 + c3**2) + m3 * (c1 + c2 + c3 / 2) ** 2)
    i_x = (m2 / 12 * (b2**2 + c2**2) + m2 * (c2 / 2) ** 2
           + m3 / 12 * (b3**2 + c3**2) + m3 * (c2 + c3 / 2) ** 2)
    np.testing.assert_allclose(m, [[i_y, 0.0], [0.0, i_x]], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(h, [0.0, 0.0], atol=1e-9)


@given(state=states, t=times, data=st.data(),
       phi0=angles, big_phi0=angles)
def test_paper_bodies_both_drives_accelerating(lagrange, state, t, data, phi0, big_phi0):
    """Slewing and rotator both on a ramp (φ̈ ≠ 0 and Φ̈ ≠ 0) at a random state."""
    q, qd = state
    sc = Scenario(slew=data.draw(trapezoid_around(t)), rotation=data.draw(trapezoid_around(t)),
                  phi0=phi0, Phi0=big_phi0)
    assert_matches(sc, t, q, qd, lagrange)


@given(state=states, t=times, data=st.data(), phi0=angles, big_phi0=angles,
       dims=st.tuples(cuboid_dims, cuboid_dims, cuboid_dims),
       densities=st.tuples(densities_, densities_, densities_))
def test_random_bodies_any_drive_segment(lagrange, state, t, data, phi0, big_phi0, dims, densities):
    """Random cuboids; each drive on any segment of its trapezoid (ramp or plateau)."""
    q, qd = state
    segments = ("rise", "hold", "fall")
    sc = Scenario(bodies=tuple(Body(dims=d, density=r) for d, r in zip(dims, densities)),
                  slew=data.draw(trapezoid_around(t, segments)),
                  rotation=data.draw(trapezoid_around(t, segments)),
                  phi0=phi0, Phi0=big_phi0)
    assert_matches(sc, t, q, qd, lagrange, dims, densities)


@given(state=states, t=times, data=st.data(), phi0=angles, big_phi0=angles)
def test_moving_boom_tip(lagrange, state, t, data, phi0, big_phi0):
    """Telescoping and luffing (tabulated ρ(t), h(t)) on top of accelerating slew and rotator."""
    q, qd = state
    sc = Scenario(boom_radius=data.draw(two_point_table(t, 1.0, 6.0)),
                  boom_height=data.draw(two_point_table(t, 2.0, 8.0)),
                  slew=data.draw(trapezoid_around(t)), rotation=data.draw(trapezoid_around(t)),
                  phi0=phi0, Phi0=big_phi0)
    assert_matches(sc, t, q, qd, lagrange)


@given(state=states, t=st.floats(0.0, 20.0), slew=st.floats(-1.0, 1.0), rot=st.floats(-2.0, 2.0),
       phi0=angles, big_phi0=angles)
def test_constant_rates(lagrange, state, t, slew, rot, phi0, big_phi0):
    """Steady slewing and rotation (φ = φ₀ + φ̇t, Φ = Φ₀ + Φ̇t): centrifugal and Coriolis
    terms of the moving frame without angular acceleration."""
    q, qd = state
    sc = Scenario(slew=Constant(slew), rotation=Constant(rot), phi0=phi0, Phi0=big_phi0)
    assert_matches(sc, t, q, qd, lagrange)


@pytest.mark.parametrize("t", [1.0, 3.25, 3.9, 5.0, 6.5, 7.2, 7.3, 8.0, 9.8, 20.0])
@pytest.mark.parametrize("state", [((0.0, 0.0), (0.0, 0.0)), ((0.3, -0.2), (0.5, -1.0)),
                                   ((-2.5, 1.9), (-2.0, 2.5))])
def test_paper_working_cycle(lagrange, t, state):
    """The paper preset at instants on every segment of its working cycle (docs/model.md §10)."""
    q, qd = state
    assert_matches(Scenario.paper(), t, q, qd, lagrange)


@given(state=states, t=times, data=st.data(), big_phi0=angles,
       dims=st.tuples(cuboid_dims, cuboid_dims, cuboid_dims),
       densities=st.tuples(densities_, densities_, densities_))
def test_mass_matrix_symmetric_positive_definite(state, t, data, big_phi0, dims, densities):
    q, qd = state
    sc = Scenario(bodies=tuple(Body(dims=d, density=r) for d, r in zip(dims, densities)),
                  slew=data.draw(trapezoid_around(t)), rotation=data.draw(trapezoid_around(t)),
                  Phi0=big_phi0)
    m, _ = engine(sc, t, q, qd)
    assert m[0, 1] == pytest.approx(m[1, 0], rel=1e-12, abs=1e-12 * np.abs(m).max())
    eig = np.linalg.eigvalsh(0.5 * (m + m.T))
    assert eig.min() > 0.0, f"M = {m.tolist()} not positive definite"


@given(state=states, t=times, data=st.data(), big_phi0=angles)
def test_mass_matrix_depends_on_configuration_only(state, t, data, big_phi0):
    """M depends on θ and Φ, not on the rates or the drive's accelerations."""
    q, qd = state
    sc = Scenario(slew=data.draw(trapezoid_around(t)), rotation=data.draw(trapezoid_around(t)),
                  Phi0=big_phi0)
    m, _ = engine(sc, t, q, qd)
    # The same configuration (Φ(t) equal) with the drive at rest and the chain at rest.
    big_phi = angle_at(sc.rotation, big_phi0, t)[0]
    m0, _ = engine(Scenario(Phi0=big_phi, phi0=1.0), 0.0, q, (0.0, 0.0))
    np.testing.assert_allclose(m, m0, rtol=1e-11, atol=1e-11 * np.abs(m0).max())


@pytest.mark.parametrize("phi0", [0.0, 0.7, -2.0])
@pytest.mark.parametrize("big_phi0", [0.0, math.pi / 2, math.pi])
def test_modes_decouple_hanging_straight_down(phi0, big_phi0):
    """θ = 0 with a static drive and the log aligned with the gripper (Φ = 0, or a multiple of
    π/2 by the cuboid's symmetry): M is diagonal and the chain is in equilibrium (h = 0)."""
    sc = Scenario(phi0=phi0, Phi0=big_phi0)
    m, h = engine(sc, 0.0, (0.0, 0.0), (0.0, 0.0))
    scale = np.abs(m).max()
    assert abs(m[0, 1]) <= 1e-12 * scale and abs(m[1, 0]) <= 1e-12 * scale, m.tolist()
    assert np.all(np.diag(m) > 0)
    np.testing.assert_allclose(h, 0.0, atol=1e-9 * scale)


def test_log_yaw_couples_the_modes(lagrange):
    """A log turned by Φ = 0.4 rad has a product of inertia in the gripper's frame: M₁₂ ≠ 0 even
    hanging straight down (and the engine agrees with the derivation on its value)."""
    sc = Scenario(Phi0=0.4)
    m, _ = engine(sc, 0.0, (0.0, 0.0), (0.0, 0.0))
    assert abs(m[0, 1]) > 1e-3 * np.abs(m).max()
    assert_matches(sc, 0.0, (0.0, 0.0), (0.0, 0.0), lagrange)


@given(state=states, t=times, data=st.data(), dims=st.tuples(cuboid_dims, cuboid_dims, cuboid_dims),
       densities=st.tuples(densities_, densities_, densities_))
def test_mass_properties_body_equals_cuboid(state, t, data, dims, densities):
    """A body given by mass, centre and inertia equal to a cuboid's gives the cuboid's M and h."""
    q, qd = state
    bodies = cranepy.info(Scenario(bodies=tuple(Body(dims=d, density=r) for d, r in zip(dims, densities))))["bodies"]
    as_mass = tuple(Body(mass=b["mass"], centre=tuple(b["centre"]), inertia=tuple(map(tuple, b["inertia"])),
                         length=b["length"]) for b in bodies)
    as_cuboid = tuple(Body(dims=d, density=r) for d, r in zip(dims, densities))
    drive = dict(slew=data.draw(trapezoid_around(t)), rotation=data.draw(trapezoid_around(t)))
    m1, h1 = engine(Scenario(bodies=as_cuboid, **drive), t, q, qd)
    m2, h2 = engine(Scenario(bodies=as_mass, **drive), t, q, qd)
    np.testing.assert_allclose(m2, m1, rtol=1e-12, atol=1e-12 * np.abs(m1).max())
    np.testing.assert_allclose(h2, h1, rtol=1e-12, atol=1e-12 * (np.abs(h1).max() + np.abs(m1).max()))
    for (a, b, c), r, body in zip(dims, densities, bodies):
        assert body["mass"] == pytest.approx(r * a * b * c, rel=1e-12)
        assert body["centre"] == pytest.approx([0.0, 0.0, -c / 2], abs=1e-15)
        assert body["length"] == pytest.approx(c, rel=1e-15)
