"""cranepy.modes: the small oscillations of docs/model.md against independent answers.

1. The paper preset's periods 3.10157 s and 2.19765 s; undamped (ζ = 0).
2. A 3-D four-body chain: periods and shapes against M and K from a sympy linearisation; with a
   joint locked, the eigenproblem of the remaining rows and columns.
3. Damping: the analytic damped oscillator (ω_n² = K/M, ζ = c/(2√(KM))) and the logarithmic
   decrement of a simulated free swing.
4. Inputs frozen at t; drag linearised about a steady wind; shapers from rows and frames; the CLI;
   errors.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from test_chains import DENSITIES, DIMS, four_body, sympy_m_k

import cranepy
from cranepy import Constant, Scenario, ScenarioError, Wind, shaping
from cranepy.cli import main


def with_damping(sc: Scenario, **damping: float) -> Scenario:
    joints = dict(sc.joints)
    for name, c in damping.items():
        joints[name] = dataclasses.replace(joints[name], damping=c)
    return sc.replace(joints=joints)


def test_paper_preset_periods():
    m = cranepy.modes(Scenario.paper())
    assert list(m.columns) == ["mode", "frequency", "period", "omega", "damping_ratio", "damped_period",
                               "shape_theta1", "shape_theta2"]
    assert m["period"].to_list() == pytest.approx([3.10157, 2.19765], abs=5e-6)
    assert m["damping_ratio"].to_list() == [0.0, 0.0]
    np.testing.assert_allclose(m["frequency"], 1 / m["period"], rtol=1e-15)
    np.testing.assert_allclose(m["omega"], 2 * np.pi / m["period"], rtol=1e-15)
    assert m["damped_period"].to_list() == m["period"].to_list()
    # At Φ = 0 the swing about Ω and the gripper's about P are uncoupled.
    np.testing.assert_allclose(m.select("shape_theta1", "shape_theta2").to_numpy(), np.eye(2), atol=1e-9)


def _generalized_eig(mm: np.ndarray, kk: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Periods (slowest first) and shapes (columns, largest component +1) of M δq̈ + K δq = 0."""
    w2, vecs = np.linalg.eig(np.linalg.solve(mm, kk))
    order = np.argsort(w2.real)
    w2, vecs = w2.real[order], vecs.real[:, order]
    big = vecs[np.argmax(np.abs(vecs), axis=0), np.arange(vecs.shape[1])]
    return 2 * np.pi / np.sqrt(w2), vecs / big


def test_four_body_chain_against_sympy():
    sc = four_body(friction=False, rotation=Constant(0.0), angle0=0.3, slew=Constant(0.0))
    mm, kk = sympy_m_k(DIMS, DENSITIES, ("y", "x", "z", "x"), {2: 0.3})
    periods, shapes = _generalized_eig(mm, kk)
    m = cranepy.modes(sc)
    np.testing.assert_allclose(m["period"], periods, rtol=1e-8)
    np.testing.assert_allclose(m.select("shape_theta1", "shape_theta2", "shape_theta3").to_numpy().T, shapes,
                               atol=1e-6)
    assert np.all(m["damping_ratio"].to_numpy() == 0.0)
    # R (theta2) locked: the eigenproblem of the other rows and columns; its shape entry 0.
    keep = [0, 2]
    periods, shapes = _generalized_eig(mm[np.ix_(keep, keep)], kk[np.ix_(keep, keep)])
    locked = cranepy.modes(sc, locked=["R"])
    np.testing.assert_allclose(locked["period"], periods, rtol=1e-8)
    np.testing.assert_allclose(locked.select("shape_theta1", "shape_theta3").to_numpy().T, shapes, atol=1e-6)
    assert locked["shape_theta2"].to_list() == [0.0, 0.0]
    assert cranepy.modes(sc, locked=("omega", "R", "P")).height == 0


def test_damped_oscillator():
    """Damping on P with Ω locked: one degree of freedom, M δθ̈ + c δθ̇ + K δθ = 0 exactly."""
    c = 150.0
    sc = with_damping(Scenario.paper(), P=c)
    info = cranepy.info(sc)
    mass, k = info["mass_matrix"][1][1], info["stiffness"][1][1]
    m = cranepy.modes(sc, locked="omega").row(0, named=True)
    omega = math.sqrt(k / mass)
    zeta = c / (2 * math.sqrt(k * mass))
    assert m["omega"] == pytest.approx(omega, rel=1e-9)
    assert m["damping_ratio"] == pytest.approx(zeta, rel=1e-8)
    assert m["damped_period"] == pytest.approx(2 * math.pi / (omega * math.sqrt(1 - zeta**2)), rel=1e-9)
    # Both joints free: at Φ = 0 they are uncoupled, so the same numbers for mode 2, ζ = 0 for mode 1.
    both = cranepy.modes(sc)
    assert both["damping_ratio"].to_list() == pytest.approx([0.0, zeta], rel=1e-8, abs=1e-12)


def test_damping_ratio_matches_the_simulated_decrement():
    """A small free swing of the gripper (no friction, slew at rest) decays by the damped
    oscillator's logarithmic decrement δ = 2πζ/√(1 − ζ²) from one peak to the next."""
    sc = with_damping(Scenario(friction=False, initial={"theta2": 1e-3}, t_end=12.0, output_step=1e-3,
                               rtol=1e-12, max_step=0.01), P=150.0)
    zeta = cranepy.modes(sc)["damping_ratio"][1]
    r = cranepy.simulate(sc)
    th = r.table["theta2"].to_numpy()
    peaks = [i for i in range(1, len(th) - 1) if th[i] > th[i - 1] and th[i] >= th[i + 1] and th[i] > 0]
    # Refine each peak on the parabola through its three rows.
    vals = []
    for i in peaks[:4]:
        a, b, c = th[i - 1], th[i], th[i + 1]
        vals.append(b - (a - c) ** 2 / (8 * (a - 2 * b + c)))
    decrements = np.log(np.array(vals[:-1]) / np.array(vals[1:]))
    expected = 2 * math.pi * zeta / math.sqrt(1 - zeta**2)
    np.testing.assert_allclose(decrements, expected, rtol=2e-3)


def test_inputs_frozen_at_t():
    """At t = 12 s the rotator stands at Φ = 0.5·2.5 rad: the modes of the chain built with
    Φ(0) there and no motion."""
    sc = Scenario.paper()
    frozen = cranepy.modes(sc, t=12.0)
    at_rest = cranepy.modes(Scenario(Phi0=1.25, phi0=0.25 * 3.0))
    np.testing.assert_allclose(frozen["period"], at_rest["period"], rtol=1e-9)
    np.testing.assert_allclose(frozen.select("shape_theta1", "shape_theta2").to_numpy(),
                               at_rest.select("shape_theta1", "shape_theta2").to_numpy(), atol=1e-7)
    # Turned by 1.25 rad the log couples the two swings.
    assert abs(frozen["shape_theta1"][1]) > 0.01


def test_wind_adds_aerodynamic_damping():
    still = cranepy.modes(Scenario.paper(wind=Wind(x=0.0, y=0.0)))
    assert still["damping_ratio"].to_list() == [0.0, 0.0]
    windy = cranepy.modes(Scenario.paper(wind=Wind(x=0.0, y=8.0)))
    assert np.all(windy["damping_ratio"].to_numpy() > 1e-4)
    assert np.all(windy["damping_ratio"].to_numpy() < 0.05)


def test_shapers_from_rows_and_frames():
    m = cranepy.modes(with_damping(Scenario.paper(), P=150.0))
    row = m.row(1, named=True)
    assert shaping.zv(row) == shaping.zv(row["frequency"], row["damping_ratio"])
    assert shaping.zvd(row, damping_ratio=0.0) == shaping.zvd(row["frequency"])
    assert shaping.ei(row, residual=0.1) == shaping.ei(row["frequency"], row["damping_ratio"], residual=0.1)
    both = shaping.zv(m)
    assert both == shaping.zv(m.row(0, named=True)).convolve(shaping.zv(row))
    assert sum(both.amplitudes) == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(ScenarioError, match="frequency"):
        shaping.zv({"period": 2.0})
    with pytest.raises(ScenarioError, match="at least one mode"):
        shaping.zv(m.head(0))


def test_bad_input_names_the_field():
    sc = Scenario.paper()
    with pytest.raises(ScenarioError, match=r'locked: "Q" is not a free joint of the chain \(free joints: omega, P\)'):
        cranepy.modes(sc, locked=["Q"])
    with pytest.raises(ScenarioError, match="locked"):
        cranepy.modes(sc, locked=[1])  # type: ignore[list-item]
    with pytest.raises(ScenarioError, match="t = nan"):
        cranepy.modes(sc, t=float("nan"))


def test_cli_info_prints_the_modes(capsys):
    assert main(["info", "paper", "--t", "12", "--locked", "omega"]) == 0
    out = capsys.readouterr().out
    assert "inputs frozen at t = 12 s, omega locked" in out
    assert "mode 1:" in out and "mode 2:" not in out and "ζ = 0" in out
    assert main(["info", "paper", "--locked", "Q"]) == 2  # a refused option: 2
    captured = capsys.readouterr()
    assert "small oscillations" not in captured.out and "not a free joint" in captured.err
