"""Chains other than the crane's three bodies, through every layer of the package.

1. A four-body chain (``examples/four_body.toml``): link on Ω (free about y, the paper's Ω
   friction), a rotator link on R (a second free axis, about x, the paper's P friction), the
   rotator on Q (driven about z), grapple with log on P (free about x, frictionless): simulate,
   columns, TOML, the command line, info and a sweep, each with known answers (kinematics,
   closed-form drive integrals, masses, static capacities, the power balance).
2. Energy: conserved without friction and drive; E − E(0) = W_drive with the drive moving.
3. Small-oscillation periods against an independent linearisation: a planar four-body chain
   (numpy, derived by hand below), the four-body chain in 3-D (sympy) and the engine's own
   simulated periods.
4. A driven joint other than the rotator (the crane with P driven and Q free; a two-body chain
   whose first joint is driven): the driven angle is angle0 + ∫drive, the power balance holds.
5. Bad input names its field.

"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import polars as pl
import pytest
import sympy as sp

import cranepy
from cranepy import Body, Constant, Joint, Scenario, ScenarioError, Trapezoid
from cranepy.cli import main
from cranepy.scenario import CRANE_JOINTS, PAPER_JOINTS
from cranepy.sweep import with_parameters

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "four_body.toml"
G = 9.81
MODES = {"stick", "slip+", "slip-"}

# The four-body chain of examples/four_body.toml.
DIMS = ((0.1, 0.15, 1.0), (0.15, 0.15, 0.3), (0.2, 0.2, 0.25), (3.0, 0.4, 0.8))
DENSITIES = (7700.0, 7700.0, 7700.0, 800.0)
SLEW = Trapezoid(start=1.0, end=4.0, peak=0.25, ramp=1.0)
ROTATION = Trapezoid(start=4.0, end=6.0, peak=0.5, ramp=0.5)
BOOM_RADIUS, BOOM_HEIGHT = 2.898, 5.298     # the defaults (Table III)


def four_body_joints(friction: bool = True, rotation=ROTATION, angle0: float = 0.0) -> dict[str, Joint]:
    omega = Joint(axis="y", coordinate="theta1")
    r = Joint(axis="x", coordinate="theta2")
    if friction:
        omega = omega.with_friction(PAPER_JOINTS["omega"])
        r = r.with_friction(PAPER_JOINTS["P"])
    return {"omega": omega, "R": r,
            "Q": Joint(axis="z", coordinate="Phi", drive=rotation, angle0=angle0),
            "P": Joint(axis="x", coordinate="theta3")}


def four_body(friction: bool = True, rotation=ROTATION, angle0: float = 0.0, **changes) -> Scenario:
    values = dict(bodies=tuple(Body(dims=d, density=r) for d, r in zip(DIMS, DENSITIES, strict=True)),
                  joints=four_body_joints(friction, rotation, angle0), slew=SLEW, t_end=10.0)
    return Scenario(**{**values, **changes})


def same(a: Scenario, b: Scenario) -> bool:
    """Equal scenarios, joints in the same order (Scenario == compares the order too; checked twice)."""
    return a == b and list(a.joints.items()) == list(b.joints.items())


def trapezoid_integral(p: Trapezoid, t: np.ndarray) -> np.ndarray:
    """∫₀ᵗ of the velocity trapezoid, in closed form."""
    t = np.asarray(t, dtype=float)
    s, e, v, r = p.start, p.end, p.peak, p.ramp
    return np.select([t < s, t < s + r, t < e - r, t < e],
                     [0.0 * t, v * (t - s) ** 2 / (2 * r), v * r / 2 + v * (t - s - r),
                      v * (e - s - r) - v * (e - t) ** 2 / (2 * r)],
                     v * (e - s - r))


def trapezoid_rate(p: Trapezoid, t: np.ndarray) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    s, e, v, r = p.start, p.end, p.peak, p.ramp
    return np.select([t < s, t < s + r, t < e - r, t < e],
                     [0.0 * t, v * (t - s) / r, v + 0.0 * t, v * (e - t) / r], 0.0 * t)


def col(r: cranepy.Result, name: str) -> np.ndarray:
    return r.table[name].to_numpy()


def point(r: cranepy.Result, name: str) -> np.ndarray:
    return np.stack([col(r, f"{name}_{c}") for c in "xyz"], -1)


def rx(a):
    c, s = np.cos(a), np.sin(a)
    o, i = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([i, o, o], -1), np.stack([o, c, -s], -1), np.stack([o, s, c], -1)], -2)


def ry(a):
    c, s = np.cos(a), np.sin(a)
    o, i = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, o, s], -1), np.stack([o, i, o], -1), np.stack([-s, o, c], -1)], -2)


def rz(a):
    c, s = np.cos(a), np.sin(a)
    o, i = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, o], -1), np.stack([s, c, o], -1), np.stack([o, o, i], -1)], -2)


def power_balance_error(r: cranepy.Result) -> float:
    """max |E − E(0) − W_drive − W_friction| over the rows, relative to max |E|."""
    e, w = col(r, "E"), col(r, "W_drive") + col(r, "W_friction")
    return float(np.max(np.abs(e - e[0] - w)) / np.max(np.abs(e)))


@pytest.fixture(scope="module")
def four_body_run() -> cranepy.Result:
    return cranepy.simulate(four_body())


# ============================================================================================
# 1. The four-body chain through every layer
# ============================================================================================


def test_example_file_is_the_four_body_chain():
    sc = Scenario.from_toml(EXAMPLE)
    assert same(sc, four_body())
    assert list(sc.joints) == ["omega", "R", "Q", "P"]
    assert sc.coordinates == ("theta1", "theta2", "theta3")


def test_four_body_columns(four_body_run):
    r, sc = four_body_run, four_body_run.scenario
    cols = r.table.columns
    for name in ("t", "theta1", "theta2", "theta3", "dtheta1", "dtheta2", "dtheta3", "ddtheta1", "ddtheta2",
                 "ddtheta3", "Phi", "dPhi", "phi", "dphi", "Omega_x", "R_x", "R_y", "R_z", "Q_x", "P_x",
                 "C1_x", "C2_x", "C3_x", "C4_x", "C4_z", "E", "E_kin", "E_pot", "P_drive", "W_drive",
                 "M_f1", "M_f2", "M_f3", "mode1", "mode2", "mode3", "F_R_radial", "F_R_axial",
                 "P_friction", "W_friction"):
        assert name in cols, name
    assert "ddPhi" not in cols and "theta4" not in cols and "C5_x" not in cols and "mode4" not in cols
    assert len(set(cols)) == len(cols)
    # Every layer reads the engine's column table.
    assert list(cranepy.columns(sc)["name"]) == cols
    assert list(cranepy.metrics(sc)["name"]) == list(r.summary())
    assert r.table.height == 1001 and r.table["t"][-1] == 10.0
    # Modes: the joints with friction (omega, R) have them, the frictionless P has none.
    for c in ("mode1", "mode2"):
        assert r.table[c].null_count() == 0 and set(r.table[c].cast(pl.String).unique()) <= MODES
    assert r.table["mode3"].null_count() == r.table.height
    assert np.all(col(r, "M_f3") == 0.0)
    assert set(r.events["joint"].unique()) == {"omega", "R"}


def test_four_body_kinematics_and_drive(four_body_run):
    """Known answers: the boom tip, the link's far end R, the rigid bodies, the driven Φ."""
    r = four_body_run
    t = col(r, "t")
    # φ and Φ: the closed-form integrals of their trapezoids; their rates the trapezoids.
    assert np.max(np.abs(col(r, "phi") - trapezoid_integral(SLEW, t))) < 1e-9
    assert np.max(np.abs(col(r, "Phi") - trapezoid_integral(ROTATION, t))) < 1e-9
    assert np.max(np.abs(col(r, "dPhi") - trapezoid_rate(ROTATION, t))) < 1e-12
    phi, th1 = col(r, "phi"), col(r, "theta1")
    omega = point(r, "Omega")
    np.testing.assert_allclose(omega, np.stack([BOOM_RADIUS * np.cos(phi), BOOM_RADIUS * np.sin(phi),
                                                np.full_like(phi, BOOM_HEIGHT)], -1), rtol=0, atol=1e-12)
    # R = Ω − L₁·Rz(φ)Ry(θ₁)e_z, C₁ half way.
    l1 = DIMS[0][2]
    down = -np.stack([np.cos(phi) * np.sin(th1), np.sin(phi) * np.sin(th1), np.cos(th1)], -1)
    np.testing.assert_allclose(point(r, "R"), omega + l1 * down, rtol=0, atol=1e-12)
    np.testing.assert_allclose(point(r, "C1"), omega + 0.5 * l1 * down, rtol=0, atol=1e-12)
    # The rest of the chain: rigid distances joint to joint and joint to centre.
    for a, b, dist in (("R", "Q", DIMS[1][2]), ("Q", "P", DIMS[2][2]), ("R", "C2", DIMS[1][2] / 2),
                       ("Q", "C3", DIMS[2][2] / 2), ("P", "C4", DIMS[3][2] / 2)):
        d = np.linalg.norm(point(r, b) - point(r, a), axis=1)
        assert np.max(np.abs(d - dist)) < 1e-12, (a, b)
    # At t = 0 the chain hangs straight down from the boom tip.
    row = r.table.row(0, named=True)
    assert row["R_x"] == pytest.approx(BOOM_RADIUS, abs=1e-15)
    assert row["C4_z"] == pytest.approx(BOOM_HEIGHT - sum(d[2] for d in DIMS[:3]) - DIMS[3][2] / 2, abs=1e-12)


def test_four_body_power_balance(four_body_run):
    r = four_body_run
    err = power_balance_error(r)
    assert err < 1e-8
    w_f = col(r, "W_friction")
    assert np.all(np.diff(w_f) <= 1e-12) and w_f[-1] < -1.0     # friction only takes energy out
    assert r.summary()["energy_dissipated"] == pytest.approx(-w_f[-1], rel=1e-12)
    assert np.max(np.abs(col(r, "W_drive"))) > 10.0              # the drive did work


def test_four_body_toml_round_trip(tmp_path, four_body_run):
    sc = four_body_run.scenario
    sc.to_toml(tmp_path / "s.toml")
    back = Scenario.from_toml(tmp_path / "s.toml")
    assert same(back, sc)
    assert cranepy.simulate(back).table.equals(four_body_run.table)


def test_four_body_cli_run_without_plots(tmp_path, capsys, four_body_run):
    out = tmp_path / "out"
    assert main(["run", str(EXAMPLE), "--out", str(out), "--no-plots"]) == 0
    assert pl.read_parquet(out / "table.parquet").equals(four_body_run.table)
    events = pl.read_parquet(out / "events.parquet")
    assert events.height == four_body_run.events.height > 0
    assert same(Scenario.from_toml(out / "scenario.toml"), four_body_run.scenario)
    assert not list(out.glob("*.png"))
    stdout = capsys.readouterr().out
    assert "final theta1 = " in stdout and "theta3 = " in stdout


def test_four_body_cli_run_with_figures(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(EXAMPLE), "--out", str(out)]) == 0
    assert (out / "table.parquet").exists()
    pngs = sorted(p.name for p in out.glob("*.png"))
    for name in ("fig6_angles", "fig9_energy", "chain_3d"):
        assert f"{name}.png" in pngs, pngs
    for p in out.glob("*.png"):
        assert p.stat().st_size > 10_000, p.name
    wrote = re.findall(r"wrote (\S+\.png)", capsys.readouterr().out)
    assert sorted(Path(w).name for w in wrote) == pngs


def test_four_body_boxes_of_the_3d_view_sit_on_the_table(four_body_run):
    """The 3-D view's boxes: the centre of each (homogeneous) box is that body's centre of mass
    and the middle of its top face the joint that carries it, as in the table."""
    from cranepy.view3d import chain_boxes

    r = four_body_run
    for t in (0.0, 3.0, 5.5, 10.0):
        i = int(round(t / 0.01))
        boxes = chain_boxes(r, t)
        assert len(boxes) == 4
        for k, (joint, box) in enumerate(zip(["Omega", "R", "Q", "P"], boxes, strict=True)):
            box = np.asarray(box)
            assert box.shape == (8, 3)
            np.testing.assert_allclose(box.mean(axis=0), point(r, f"C{k + 1}")[i], rtol=0, atol=1e-9)
            np.testing.assert_allclose(box[4:].mean(axis=0), point(r, joint)[i], rtol=0, atol=1e-9)


def test_four_body_cli_info_and_validate(capsys):
    assert main(["info", str(EXAMPLE)]) == 0
    out = capsys.readouterr().out
    periods = [float(x) for x in re.findall(r"mode \d+: .*T = ([0-9.]+) s", out)]
    expected = [m["period"] for m in cranepy.info(four_body())["modes"]]
    assert len(periods) == 3
    np.testing.assert_allclose(periods, expected, rtol=1e-5)
    for i, name in enumerate(("omega", "R", "Q", "P")):
        assert re.search(rf"^  body {i + 1} +on {name} +mass", out, re.M), name  # the body, and its joint
    assert main(["validate", str(EXAMPLE)]) == 0
    assert "valid" in capsys.readouterr().out


def test_four_body_info():
    sc = four_body()
    info = cranepy.info(sc)
    assert info["coordinates"] == ["theta1", "theta2", "theta3"]
    assert len(info["modes"]) == 3 and np.array(info["mass_matrix"]).shape == (3, 3)
    periods = [m["period"] for m in info["modes"]]
    assert periods == sorted(periods, reverse=True) and all(0 < p < math.inf for p in periods)
    for m in info["modes"]:
        assert m["period"] == pytest.approx(2 * math.pi / m["omega"], rel=1e-12)
        assert max(m["shape"], key=abs) == pytest.approx(1.0)
    masses = [d[0] * d[1] * d[2] * rho for d, rho in zip(DIMS, DENSITIES, strict=True)]
    for b, m, d in zip(info["bodies"], masses, DIMS, strict=True):
        assert b["mass"] == pytest.approx(m, rel=1e-14)
        assert b["length"] == d[2]
        np.testing.assert_allclose(b["centre"], (0.0, 0.0, -d[2] / 2), atol=1e-15)
        np.testing.assert_allclose(np.diag(b["inertia"]), np.array(
            [d[1] ** 2 + d[2] ** 2, d[0] ** 2 + d[2] ** 2, d[0] ** 2 + d[1] ** 2]) * m / 12, rtol=1e-14)
    # Static capacity at rest: the journal carries the weight below the joint, the ring nothing:
    # M_T(μ_S) = r₁·μ_S/√(1 + μ_S²)·g·Σm (friction circle).
    assert set(info["capacities"]) == {"omega", "R"}
    for name, below in (("omega", masses), ("R", masses[1:])):
        fr = PAPER_JOINTS["omega" if name == "omega" else "P"]
        radial = G * sum(below)
        cap = info["capacities"][name]
        assert cap["radial"] == pytest.approx(radial, rel=1e-12)
        assert cap["axial"] == pytest.approx(0.0, abs=1e-9)
        assert cap["static_capacity"] == pytest.approx(
            fr.journal_radius * fr.static / math.sqrt(1 + fr.static ** 2) * radial, rel=1e-12)


def test_four_body_sweep():
    base = four_body(t_end=5.0)
    grid = {"joints.R.static": [0.25, 0.4], "bodies[3].density": [700.0, 900.0]}
    frame = cranepy.sweep(base, grid=grid)
    assert frame.height == 4
    assert frame["error"].null_count() == 4
    assert frame["joints.R.static"].to_list() == [0.25, 0.25, 0.4, 0.4]
    assert frame["bodies[3].density"].to_list() == [700.0, 900.0, 700.0, 900.0]
    for m in ("peak_theta1", "peak_theta2", "peak_theta3", "max_F_R_radial", "max_abs_M_f2"):
        assert m in frame.columns and frame[m].null_count() == 0, m
    # A row is the run of that scenario.
    params = {"joints.R.static": 0.4, "bodies[3].density": 700.0}
    sc = with_parameters(base, params)
    assert sc.joints["R"].static == 0.4 and sc.bodies[3].density == 700.0
    summary = cranepy.simulate(sc).summary()
    row = frame.row(2, named=True)
    for m in ("peak_theta2", "peak_theta3", "energy_dissipated", "max_F_Omega_radial"):
        assert row[m] == summary[m], m
    # The log's density loads the joints: a heavier log, a larger reaction at R.
    assert frame["max_F_R_radial"][1] > frame["max_F_R_radial"][0]
    # A bad value gives an error row naming the joint; the sweep goes on.
    frame = cranepy.sweep(base, grid={"joints.R.static": [0.1, 0.3]})
    assert frame["error"][0].startswith("joints.R.") and frame["error"][1] is None


# ============================================================================================
# 2. Energy
# ============================================================================================

INITIAL = {"theta1": 0.1, "theta2": -0.1, "theta3": 0.05}


@pytest.mark.parametrize("estimate", ["step-doubling", "embedded"])
def test_energy_is_conserved_without_friction_and_drive(estimate):
    sc = four_body(friction=False, rotation=Constant(0.0), angle0=0.3, slew=Constant(0.0), initial=INITIAL,
                   t_end=20.0, error_estimate=estimate)
    r = cranepy.simulate(sc)
    e, e_kin = col(r, "E"), col(r, "E_kin")
    err = np.max(np.abs(e - e[0]))
    assert err <= 1e-9 * abs(e[0])
    assert err <= 1e-9 * np.max(e_kin)          # also on the scale of the motion (max E_kin ≈ 116 J)
    assert np.max(e_kin) > 10.0                  # it does swing
    assert np.all(col(r, "W_drive") == 0.0) and np.all(col(r, "W_friction") == 0.0)
    assert r.events.height == 0 and r.table["mode1"].null_count() == r.table.height


@pytest.mark.parametrize("estimate", ["step-doubling", "embedded"])
def test_energy_follows_the_drive_without_friction(estimate):
    sc = four_body(friction=False, initial=INITIAL, t_end=12.0, error_estimate=estimate)
    r = cranepy.simulate(sc)
    e, w = col(r, "E"), col(r, "W_drive")
    assert np.max(np.abs(e - e[0] - w)) <= 1e-8 * np.max(np.abs(e))
    assert np.max(np.abs(w)) > 10.0 and np.all(col(r, "W_friction") == 0.0)
    # Once the drive has stopped (t ≥ 6 s), E is conserved again and the drive does no work.
    after = col(r, "t") >= sc.drive_end()
    assert sc.drive_end() == 6.0
    assert np.ptp(e[after]) <= 1e-9 * np.max(np.abs(e))
    assert np.ptp(w[after]) <= 1e-9 * np.max(np.abs(e))


# ============================================================================================
# 3. Small-oscillation periods against independent linearisations
# ============================================================================================

PLANAR_DIMS = ((0.1, 0.15, 1.0), (0.2, 0.15, 0.3), (0.15, 0.1, 0.9), (0.5, 0.4, 0.6))
PLANAR_DENSITIES = (7700.0, 7700.0, 7700.0, 900.0)


def planar_chain(**changes) -> Scenario:
    joints = {n: Joint(axis="y") for n in ("A", "B", "C", "D")}
    bodies = tuple(Body(dims=d, density=r) for d, r in zip(PLANAR_DIMS, PLANAR_DENSITIES, strict=True))
    return Scenario(**{"bodies": bodies, "joints": joints, "t_end": 1.0, **changes})


def planar_m_k() -> tuple[np.ndarray, np.ndarray]:
    """M and K at q = 0 of a planar chain of cuboids on parallel (y) axes, by hand.

    Body i hangs from joint i at absolute angle θᵢ = Σ_{k≤i} q_k; its centre lies at the
    distance dᵢ = cᵢ/2 below its joint, each joint at the far end Lᵢ = cᵢ of the body above.
    With ℓᵢⱼ = Σ_{j≤k<i} L_k + dᵢ (j ≤ i) the distance along the chain from joint j to Cᵢ:
    x_Ci ≈ −Σⱼ ℓᵢⱼ qⱼ (linearised), Z_Ci = const − Σ_{k<i} L_k cos θ_k − dᵢ cos θᵢ, so
    T = ½ Σᵢ [mᵢ (Σⱼ ℓᵢⱼ q̇ⱼ)² + I_yy,i (Σ_{j≤i} q̇ⱼ)²] and V's Hessian at 0 is
    Σᵢ mᵢ g ℓᵢ,max(j,k):
    M_jk = Σ_{i ≥ max(j,k)} (mᵢ ℓᵢⱼ ℓᵢₖ + I_yy,i),   K_jk = g Σ_{i ≥ max(j,k)} mᵢ ℓᵢ,max(j,k).
    """
    n = len(PLANAR_DIMS)
    m = np.array([r * a * b * c for (a, b, c), r in zip(PLANAR_DIMS, PLANAR_DENSITIES, strict=True)])
    length = np.array([c for _, _, c in PLANAR_DIMS])
    i_yy = m / 12 * np.array([a * a + c * c for a, _, c in PLANAR_DIMS])
    ell = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            ell[i, j] = length[j:i].sum() + length[i] / 2
    mm, kk = np.zeros((n, n)), np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            for k in range(i + 1):
                mm[j, k] += m[i] * ell[i, j] * ell[i, k] + i_yy[i]
                kk[j, k] += m[i] * G * ell[i, max(j, k)]
    return mm, kk


def test_planar_chain_periods_against_numpy():
    mm, kk = planar_m_k()
    w2 = np.linalg.eigvals(np.linalg.solve(mm, kk))
    assert np.all(np.abs(w2.imag) == 0) and np.all(w2.real > 0)
    periods = np.sort(2 * np.pi / np.sqrt(w2.real))[::-1]
    info = cranepy.info(planar_chain())
    assert info["coordinates"] == ["theta1", "theta2", "theta3", "theta4"]
    np.testing.assert_allclose(info["mass_matrix"], mm, rtol=1e-12, atol=1e-12 * np.abs(mm).max())
    np.testing.assert_allclose(info["stiffness"], kk, rtol=0, atol=1e-8 * np.abs(kk).max())
    np.testing.assert_allclose([m["period"] for m in info["modes"]], periods, rtol=1e-6)
    assert info["capacities"] == {}


def test_planar_chain_oscillates_at_the_mode_periods():
    """Started on a mode shape at 10⁻⁴ rad, the engine's own motion repeats with that mode's
    period (zero crossings of the largest component; the amplitude shifts it by ~θ²/16)."""
    mm, kk = planar_m_k()
    w2, vecs = np.linalg.eig(np.linalg.solve(mm, kk))
    for idx in (int(np.argmin(w2.real)), int(np.argmax(w2.real))):
        v = vecs[:, idx].real
        v = v / v[np.argmax(np.abs(v))]               # largest component +1
        period = 2 * np.pi / math.sqrt(w2[idx].real)
        sc = planar_chain(initial={f"theta{k + 1}": 1e-4 * v[k] for k in range(4)}, t_end=3.3 * period,
                          output_step=1e-3)
        r = cranepy.simulate(sc)
        k = int(np.argmax(np.abs(v)))
        x, t = col(r, f"theta{k + 1}"), col(r, "t")
        i = np.nonzero((x[:-1] > 0) & (x[1:] <= 0))[0]
        crossings = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
        assert len(crossings) == 4                    # at T/4, 5T/4, 9T/4, 13T/4
        np.testing.assert_allclose(np.diff(crossings), period, rtol=1e-6)


def _rot_sym(axis: str, a):
    c, s = sp.cos(a), sp.sin(a)
    return {"x": sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def sympy_m_k(dims, densities, axes, driven: dict[int, float]) -> tuple[np.ndarray, np.ndarray]:
    """M and K at q = 0 of a chain of cuboids on revolute joints hanging from a fixed point
    (every joint at the far end (0, 0, −L) of the body above, centres at (0, 0, −c/2)), from
    T = Σ ½ m|v_C|² + ½ ωᵀ I ω and V = Σ m g Z_C by symbolic differentiation; ``driven``: the
    fixed angles of the driven joints, by index."""
    n_free = len(dims) - len(driven)
    q = sp.symbols(f"q1:{n_free + 1}")
    free = iter(q)
    rot, origin = sp.eye(3), sp.zeros(3, 1)
    m_total, v_pot = sp.zeros(n_free, n_free), sp.Integer(0)
    at0 = {s: 0 for s in q}
    for i, ((a, b, c), rho, axis) in enumerate(zip(dims, densities, axes, strict=True)):
        if i > 0:
            origin = origin + rot * sp.Matrix([0, 0, -sp.Float(dims[i - 1][2], 30)])
        angle = sp.Float(driven[i], 30) if i in driven else next(free)
        rot = rot * _rot_sym(axis, angle)
        centre = origin + rot * sp.Matrix([0, 0, -sp.Float(c, 30) / 2])
        mass = sp.Float(rho, 30) * sp.Float(a, 30) * sp.Float(b, 30) * sp.Float(c, 30)
        inertia = sp.diag(b * b + c * c, a * a + c * c, a * a + b * b) * mass / 12
        v_pot += mass * G * centre[2]
        jv = centre.jacobian(q).subs(at0)
        r0 = rot.subs(at0)
        # ω̃ = Ṙ Rᵀ = Σ_k (∂R/∂q_k) Rᵀ q̇_k: the columns of the angular-velocity Jacobian.
        jw = sp.zeros(3, n_free)
        for k, s in enumerate(q):
            w = rot.diff(s).subs(at0) * r0.T
            jw[:, k] = sp.Matrix([w[2, 1], w[0, 2], w[1, 0]])
        m_total += mass * jv.T * jv + jw.T * (r0 * inertia * r0.T) * jw
    k_total = sp.hessian(v_pot, q).subs(at0)
    return np.array(m_total.evalf(), dtype=float), np.array(k_total.evalf(), dtype=float)


def test_four_body_chain_m_k_and_periods_against_sympy():
    """The 3-D four-body chain (axes y, x, z driven at Φ = 0.3 rad, x: the log's axis P turned
    by the rotator), frictionless, drive at rest."""
    sc = four_body(friction=False, rotation=Constant(0.0), angle0=0.3, slew=Constant(0.0))
    mm, kk = sympy_m_k(DIMS, DENSITIES, ("y", "x", "z", "x"), {2: 0.3})
    info = cranepy.info(sc)
    np.testing.assert_allclose(info["mass_matrix"], mm, rtol=0, atol=1e-12 * np.abs(mm).max())
    np.testing.assert_allclose(info["stiffness"], kk, rtol=0, atol=1e-8 * np.abs(kk).max())
    w2 = np.linalg.eigvals(np.linalg.solve(mm, kk)).real
    periods = np.sort(2 * np.pi / np.sqrt(w2))[::-1]
    np.testing.assert_allclose([m["period"] for m in info["modes"]], periods, rtol=1e-6)
    # The rotator's turn couples the two x axes' swing with the swing about y: not diagonal.
    assert abs(mm[0, 2]) > 1.0


# ============================================================================================
# 4. A driven joint other than the rotator
# ============================================================================================

P_DRIVE = Trapezoid(start=1.0, end=4.0, peak=0.3, ramp=0.8)


def crane_with_p_driven(**changes) -> Scenario:
    joints = dict(CRANE_JOINTS)
    joints["P"] = Joint(axis="x", coordinate="theta2", drive=P_DRIVE, angle0=0.05)
    joints["Q"] = Joint(axis="z", coordinate="Phi")
    values = dict(joints=joints, slew=Trapezoid(start=0.5, end=3.0, peak=0.2, ramp=0.5), t_end=8.0,
                  initial={"dPhi": 0.2})
    return Scenario(**{**values, **changes})


def test_crane_with_p_driven_and_q_free():
    sc = crane_with_p_driven()
    assert sc.coordinates == ("theta1", "Phi")
    r = cranepy.simulate(sc)
    cols = r.table.columns
    assert {"theta1", "Phi", "dPhi", "ddPhi", "theta2", "dtheta2"} <= set(cols) and "ddtheta2" not in cols
    assert list(cranepy.columns(sc)["name"]) == cols
    t = col(r, "t")
    # The driven angle: angle0 + the trapezoid's integral; its rate the trapezoid.
    for ti in (0.0, 1.0, 1.4, 1.8, 2.5, 3.2, 3.7, 4.0, 6.0, 8.0):
        i = int(round(ti / 0.01))
        assert r.table["theta2"][i] == pytest.approx(0.05 + trapezoid_integral(P_DRIVE, ti), abs=1e-9), ti
    assert np.max(np.abs(col(r, "theta2") - 0.05 - trapezoid_integral(P_DRIVE, t))) < 1e-9
    assert np.max(np.abs(col(r, "dtheta2") - trapezoid_rate(P_DRIVE, t))) < 1e-12
    assert col(r, "theta2")[-1] == pytest.approx(0.05 + 0.3 * (3.0 - 0.8), abs=1e-12)
    # The driven angle turns the gripper: Q = P − L₂·Rz(φ)Ry(θ₁)Rx(θ₂)e_z.
    rot = rz(col(r, "phi")) @ ry(col(r, "theta1")) @ rx(col(r, "theta2"))
    np.testing.assert_allclose(point(r, "Q"), point(r, "P") - 0.9 * rot[:, :, 2], rtol=0, atol=1e-12)
    # Friction only at omega; the free, frictionless Q has no mode.
    assert r.table["mode2"].null_count() == r.table.height and np.all(col(r, "M_f2") == 0.0)
    assert set(r.events["joint"].unique()) == {"omega"}
    # The power balance, with the driven P's power in W_drive.
    assert power_balance_error(r) < 1e-8
    assert col(r, "W_friction")[-1] < 0.0 and np.max(np.abs(col(r, "W_drive"))) > 100.0
    info = cranepy.info(sc)
    assert info["coordinates"] == ["theta1", "Phi"] and set(info["capacities"]) == {"omega"}
    # Q turns freely about the vertical: a zero mode; the other is the swing about Ω.
    assert info["modes"][-1]["period"] > 2.0
    assert [m["omega"] for m in info["modes"]][0] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("drive", [Trapezoid(start=0.5, end=2.5, peak=0.4, ramp=0.5), Constant(0.3)],
                         ids=["trapezoid", "constant"])
def test_two_body_chain_with_its_first_joint_driven(drive, tmp_path):
    joints = {"A": Joint(axis="y", coordinate="alpha", drive=drive, angle0=0.1),
              "B": Joint(axis="x", coordinate="beta").with_friction(PAPER_JOINTS["P"])}
    sc = Scenario(bodies=(Body(dims=(0.1, 0.15, 1.0), density=7700.0), Body(dims=(3.0, 0.4, 0.6), density=900.0)),
                  joints=joints, t_end=4.0, initial={"beta": 0.05})
    assert sc.coordinates == ("beta",)
    r = cranepy.simulate(sc)
    t = col(r, "t")
    expected = 0.1 + (trapezoid_integral(drive, t) if isinstance(drive, Trapezoid) else 0.3 * t)
    assert np.max(np.abs(col(r, "alpha") - expected)) < 1e-9
    for ti in (0.5, 0.8, 1.5, 2.3, 4.0):
        assert r.table["alpha"][int(round(ti / 0.01))] == pytest.approx(
            0.1 + (trapezoid_integral(drive, ti) if isinstance(drive, Trapezoid) else 0.3 * ti), abs=1e-9)
    # B = Ω − L₁·Ry(α)e_z (the boom tip at rest, φ = 0).
    a = col(r, "alpha")
    np.testing.assert_allclose(point(r, "B") - point(r, "A"),
                               -1.0 * np.stack([np.sin(a), 0 * a, np.cos(a)], -1), rtol=0, atol=1e-12)
    assert power_balance_error(r) < 1e-8
    assert cranepy.info(sc)["coordinates"] == ["beta"]
    sc.to_toml(tmp_path / "s.toml")
    assert same(Scenario.from_toml(tmp_path / "s.toml"), sc)


# ============================================================================================
# 5. Bad input names the field
# ============================================================================================


def _raises(build, field_start: str) -> ScenarioError:
    """``build()`` (and, if it builds, validate and simulate) raise a ScenarioError whose field
    starts with ``field_start``."""
    try:
        sc = build()
    except ScenarioError as e:
        assert e.field is not None and e.field.startswith(field_start), (e.field, str(e))
        return e
    for check in (sc.validate, lambda: cranepy.simulate(sc), lambda: cranepy.info(sc)):
        with pytest.raises(ScenarioError) as e:
            check()
        assert e.value.field is not None and e.value.field.startswith(field_start), (e.value.field, str(e.value))
    return e.value


def _with_joint(name: str, joint: Joint) -> Scenario:
    joints = four_body_joints()
    joints[name] = joint
    return four_body(joints=joints)


def test_driven_joint_with_friction_names_the_joint():
    e = _raises(lambda: _with_joint("Q", Joint(axis="z", coordinate="Phi", drive=ROTATION)
                                    .with_friction(PAPER_JOINTS["P"])), "joints.Q")
    assert "driven" in str(e)
    # Incomplete friction data on a driven joint.
    _raises(lambda: _with_joint("Q", Joint(axis="z", coordinate="Phi", drive=ROTATION, static=0.2)), "joints.Q")
    # The same from a file: the error names the file, the key and its line.
    text = EXAMPLE.read_text().replace('coordinate = "Phi"\n', 'coordinate = "Phi"\nstatic = 0.2\nkinetic = 0.1\n'
                                       'journal_radius = 0.05\nring_outer_radius = 0.06\n')
    with pytest.raises(ScenarioError) as e:
        cranepy.tomlio.loads(text, "bad.toml")
    assert e.value.field.startswith("joints.Q") and re.match(r"bad\.toml:\d+: joints\.Q", str(e.value))
    # A sweep cannot give a driven joint friction.
    with pytest.raises(ScenarioError) as e:
        cranepy.sweep(four_body(), grid={"joints.Q.static": [0.2]})
    assert e.value.field.startswith("joints.Q")


def test_duplicate_coordinate_names_the_joint():
    e = _raises(lambda: _with_joint("P", Joint(axis="x", coordinate="theta2")), "joints.")
    assert "theta2" in str(e)
    _raises(lambda: _with_joint("P", Joint(axis="x", coordinate="Phi")), "joints.")


@pytest.mark.parametrize("key", ["Phi", "dPhi", "theta4", "phi"])
def test_initial_key_that_is_not_a_free_coordinate(key):
    with pytest.raises(ScenarioError) as e:
        four_body(initial={key: 0.1})
    assert e.value.field == "initial" and key in str(e.value)
    with pytest.raises(ScenarioError) as e:
        four_body().replace(initial={"theta3": 0.1, key: 0.1})
    assert e.value.field == "initial"


# --------------------------------------------------------------------------------------------
# Names and order: found by these tests, fixed in the package
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("names, coords, joint", [
    (("omega", "R", "Q", "P"), ("theta1", "phi", "Phi", "theta3"), "R"),
    (("omega", "R", "Q", "P"), ("theta1", "theta2", "Phi", "t"), "P"),
    (("omega", "R", "Q", "P"), ("theta1", "theta2", "Phi", "E"), "P"),
    (("omega", "R", "Q", "P"), ("theta1", "theta2", "Phi", "dtheta2"), "P"),
    (("omega", "r", "Q", "R"), ("theta1", "theta2", "Phi", "theta3"), "R"),
], ids=["coordinate-phi", "coordinate-t", "coordinate-E", "coordinate-dtheta2", "joints-r-R"])
def test_names_that_collide_in_the_table_are_scenario_errors(names, coords, joint):
    joints = {n: dataclasses.replace(j, coordinate=c)
              for n, j, c in zip(names, four_body_joints().values(), coords, strict=True)}
    sc = four_body(joints=joints, t_end=0.1)
    with pytest.raises(ScenarioError) as e:
        sc.validate()
    assert e.value.field.startswith(f"joints.{joint}")
    with pytest.raises(ScenarioError):
        cranepy.simulate(sc)



@pytest.mark.parametrize("case", ["frictionless", "p_driven", "order"])
def test_toml_round_trip_of_three_body_chains_with_the_crane_names(case, tmp_path):
    if case == "frictionless":
        sc = Scenario(joints={"omega": Joint(axis="y", coordinate="theta1"), "P": Joint(axis="x", coordinate="theta2"),
                              "Q": Joint(axis="z", coordinate="Phi", drive=Constant(0.0))})
    elif case == "p_driven":
        sc = crane_with_p_driven()
    else:
        sc = Scenario(joints={"omega": CRANE_JOINTS["omega"],
                              "Q": Joint(axis="z", coordinate="Phi", drive=Constant(0.1)),
                              "P": CRANE_JOINTS["P"]})
    sc.to_toml(tmp_path / "s.toml")
    back = Scenario.from_toml(tmp_path / "s.toml")
    assert same(back, sc)



def test_scenarios_with_joints_in_another_order_differ():
    a = four_body()
    b = four_body(joints={k: a.joints[k] for k in ("omega", "Q", "R", "P")})
    assert list(a.joints) != list(b.joints)
    assert cranepy.simulate(a.replace(t_end=0.5)).table.columns != cranepy.simulate(b.replace(t_end=0.5)).table.columns
    assert a != b


def test_info_of_a_chain_without_free_joints_has_no_modes():
    sc = Scenario(bodies=(Body(dims=(0.1, 0.1, 1.0), density=7700.0),),
                  joints={"Q": Joint(axis="z", coordinate="Phi", drive=Constant(0.5))})
    info = cranepy.info(sc)
    assert info["modes"] == [] and info["coordinates"] == []


def test_a_long_frictional_chain_at_rest_decides_its_modes_without_enumerating_them_all():
    """Fifteen frictional links at rest: 3¹⁵ candidate mode sets, of which the first (all
    stuck) is consistent; the decision must not build them all (it took 4.7 s and 1.5 GB)."""
    n = 15
    link = Body(dims=(0.05, 0.05, 0.3), density=7700.0)
    joints = {f"j{i}": Joint(axis="y" if i % 2 == 0 else "x", static=0.2, kinetic=0.1,
                             journal_radius=0.02, ring_outer_radius=0.03) for i in range(n)}
    r = cranepy.simulate(Scenario(bodies=(link,) * n, joints=joints, t_end=0.05, output_step=0.01))
    assert r.events.height == n and set(r.events["to"].cast(str).to_list()) == {"stick"}
