"""Friction facts (docs/model.md §6–7): the paper scenario's stick–slip history, the events table,
the friction-moment columns against the capacity formulas, the ``ring`` and
``friction_circle`` switches, and the frictionless case.

Run with ``pytest -s`` to see the paper scenario's numbers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import polars as pl
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

import cranepy
from cranepy import Body, Friction, Scenario, Trapezoid

JOINTS = ("omega", "P")
REACTIONS = {"omega": "F_Omega", "P": "F_P"}
KINDS = {"initial", "stick", "breakaway", "reversal", "enter_band", "leave_band"}
MODES = {"stick", "slip+", "slip-"}

# |M_f| against a capacity computed here from the reported reaction columns. The engine solves
# the algebraic loop friction ↔ reactions by Newton until max|Δτ| ≤ 1e-13·max(1 N·m, max|τ|)
# (rust/src/dynamics.rs LoopSettings), so M_f and the reactions are consistent to about that:
# allow 1e-12·max(1 N·m, |M_f1|, |M_f2|) per row (observed ≤ 7.5e-14 of that, joint P).
CAPACITY_RTOL = 1e-12
# A stuck joint carries τ* ≤ M_T(μ_S); a breakaway is located to the event tolerance (default
# 1e-12 s; the bound here allows 1e-9 s), during which τ* moves
# by ≪ 1e-9 of its value; rows never sit past a breakaway.
STICK_RTOL = 1e-9
# Rows whose |θ̇| is within 1 % of the band edge ε are not classified as in or out of the band:
# the band crossing is located to the event tolerance (≤ 1e-9 s allowed for), during which θ̇
# changes by ≲ 1e-9 rad/s (θ̈ ~ 1 rad/s²),
# i.e. 0.1 % of ε = 1e-6 rad/s; the row values come from the step's interpolant.
BAND_MARGIN = 0.01


# --------------------------------------------------------------------------------------------
# helpers


def capacity(f: Friction, mu: float, radial: np.ndarray, axial: np.ndarray) -> np.ndarray:
    """M_T = M_T1 + M_T2 of docs/model.md §6, from |R⊥| and F_ax (computed independently here)."""
    normal = radial / math.sqrt(1.0 + mu * mu) if f.friction_circle else radial
    m_t1 = f.journal_radius * mu * normal
    if not f.ring:
        return m_t1
    r1, r2 = f.journal_radius, f.ring_outer_radius
    m_t2 = (2.0 / 3.0) * mu * np.abs(axial) * (r1 * r1 + r1 * r2 + r2 * r2) / (r1 + r2)
    return m_t1 + m_t2


def modes(table: pl.DataFrame, k: int) -> np.ndarray:
    return np.array(table[f"mode{k}"].cast(pl.String).to_list(), dtype=object)


def joint_arrays(r: cranepy.Result, k: int):
    joint = JOINTS[k - 1]
    T = r.table
    return (r.scenario.joints[joint], T[f"{REACTIONS[joint]}_radial"].to_numpy(),
            T[f"{REACTIONS[joint]}_axial"].to_numpy(), T[f"M_f{k}"].to_numpy(),
            T[f"dtheta{k}"].to_numpy(), modes(T, k))


def check_friction_moments(r: cranepy.Result, min_slip_rows: int = 0) -> dict[str, float]:
    """M_f against the capacities: kinetic level out of the band, static level in it, sign
    opposite to θ̇ while slipping; |M_f| ≤ static capacity while stuck. Returns worst errors."""
    worst = {}
    loop_scale = np.maximum.reduce([np.ones(r.table.height), np.abs(r.table["M_f1"].to_numpy()),
                                    np.abs(r.table["M_f2"].to_numpy())])
    for k, joint in enumerate(JOINTS, 1):
        f, rad, ax, mf, w, m = joint_arrays(r, k)
        slipping = m != "stick"
        out_band = slipping & (np.abs(w) >= f.stick_band * (1 + BAND_MARGIN))
        in_band = slipping & (np.abs(w) < f.stick_band * (1 - BAND_MARGIN))
        kin = capacity(f, f.kinetic, rad, ax)
        sta = capacity(f, f.static, rad, ax)
        assert out_band.sum() >= min_slip_rows, f"{joint}: only {out_band.sum()} slipping rows"
        err = np.abs(np.abs(mf[out_band]) - kin[out_band])
        assert np.all(err <= CAPACITY_RTOL * loop_scale[out_band]), (
            f"{joint}: |M_f| != kinetic capacity while slipping: worst error "
            f"{np.max(err / loop_scale[out_band]):.3e} of max(1 N·m, |M_f|)")
        err_b = np.abs(np.abs(mf[in_band]) - sta[in_band])
        assert np.all(err_b <= CAPACITY_RTOL * loop_scale[in_band]), f"{joint}: in-band |M_f| != static capacity"
        # sign(M_f) = −sign(θ̇) wherever the capacity is not zero; at the instant of a
        # breakaway θ̇ is still 0.0 and the direction is the mode's (slip±)
        direction = np.where(m == "slip+", 1.0, np.where(m == "slip-", -1.0, 0.0))
        moving = slipping & (w != 0.0)
        assert np.all(np.sign(w[moving]) == direction[moving]), f"{joint}: mode direction != sign(dtheta)"
        nz = slipping & (np.abs(mf) > 0)
        assert np.all(np.sign(mf[nz]) == -direction[nz]), f"{joint}: M_f does not oppose the motion"
        assert np.all(mf[slipping & (kin == 0) & (sta == 0)] == 0.0)
        stuck = m == "stick"
        over = np.abs(mf[stuck]) - sta[stuck] * (1 + STICK_RTOL)
        assert np.all(over <= CAPACITY_RTOL * loop_scale[stuck]), f"{joint}: stuck joint carries more than its static capacity"
        if out_band.any():
            worst[f"{joint} kinetic |err|/max(1,|M_f|)"] = float(np.max(err / loop_scale[out_band]))
        if stuck.any() and np.any(sta[stuck] > 0):
            worst[f"{joint} stuck |M_f|/M_T(mu_S)"] = float(np.max(np.abs(mf[stuck]) / np.maximum(sta[stuck], 1e-300)))
    return worst


def check_events_table(r: cranepy.Result) -> None:
    ev = r.events
    assert ev.columns == ["t", "joint", "kind", "from", "to"]
    t = ev["t"].to_numpy()
    assert np.all(np.diff(t) >= 0), "event times decrease"
    assert np.all((t >= 0) & (t <= r.scenario.t_end))
    assert set(ev["kind"].to_list()) <= KINDS
    assert set(ev["joint"].to_list()) <= set(JOINTS)
    assert ev["from"].null_count() == 0 and ev["to"].null_count() == 0
    for joint in JOINTS:
        e = ev.filter(pl.col("joint") == joint)
        kinds = e["kind"].to_list()
        frm = e["from"].cast(pl.String).to_list()
        to = e["to"].cast(pl.String).to_list()
        times = e["t"].to_list()
        # an 'initial' event only at t = 0, first, at most once
        for i, kd in enumerate(kinds):
            if kd == "initial":
                assert i == 0 and times[i] == 0.0, f"{joint}: 'initial' event not first / not at t = 0"
        for i in range(1, len(kinds)):
            assert frm[i] == to[i - 1], f"{joint}: event {i} ({kinds[i]} at t={times[i]}) from {frm[i]} != previous to {to[i - 1]}"
        # what each kind means
        for kd, a, b, ti in zip(kinds, frm, to, times):
            where = f"{joint} {kd} at t={ti}: {a} -> {b}"
            if kd == "stick":
                assert a != "stick" and b == "stick", where
            elif kd == "breakaway":
                assert a == "stick" and b != "stick", where
            elif kd == "reversal":
                assert {a, b} == {"slip+", "slip-"}, where
            elif kd in ("enter_band", "leave_band"):
                assert a == b and a != "stick", where


def allowed_modes(events: pl.DataFrame, joint: str, t: float, dtheta0: float) -> set[str]:
    """The mode after the last event before t (rows at an event instant may show either side;
    before any event, the direction of the initial velocity, or the first event's 'from')."""
    ev = events.filter(pl.col("joint") == joint)
    et = ev["t"].to_numpy()
    frm = ev["from"].cast(pl.String).to_list()
    to = ev["to"].cast(pl.String).to_list()
    start = frm[0] if frm else ("slip-" if dtheta0 < 0 else "slip+")
    lt = int(np.searchsorted(et, t, side="left"))
    le = int(np.searchsorted(et, t, side="right"))
    allowed = {to[lt - 1] if lt > 0 else start}
    for j in range(lt, le):
        allowed.update((frm[j], to[j]))
    return allowed


def check_modes_follow_events(r: cranepy.Result) -> None:
    t = r.table["t"].to_numpy()
    for k, joint in enumerate(JOINTS, 1):
        m = modes(r.table, k)
        assert set(m) <= MODES
        d0 = r.scenario.initial[f"dtheta{k}"]
        bad = [(ti, mi) for ti, mi in zip(t, m) if mi not in allowed_modes(r.events, joint, ti, d0)]
        assert not bad, f"{joint}: mode column disagrees with the last event at {bad[:5]}"


# --------------------------------------------------------------------------------------------
# the paper scenario


@pytest.fixture(scope="module")
def paper() -> cranepy.Result:
    return cranepy.simulate(Scenario.paper())


def test_paper_stuck_until_the_drive_starts(paper):
    T, ev = paper.table, paper.events
    first = T.row(0, named=True)
    assert first["mode1"] == "stick" and first["mode2"] == "stick"
    init = ev.filter(pl.col("kind") == "initial")
    assert sorted(init["joint"].to_list()) == sorted(JOINTS)
    assert init["to"].cast(pl.String).to_list() == ["stick", "stick"]
    early = T.filter(pl.col("t") < 3.0)
    assert early.height >= 300
    assert (early["mode1"] == "stick").all() and (early["mode2"] == "stick").all()
    for c in ("theta1", "theta2", "dtheta1", "dtheta2", "ddtheta1", "ddtheta2", "M_f1", "M_f2",
              "P_friction", "W_friction", "W_drive"):
        assert np.all(early[c].to_numpy() == 0.0), c
    # nothing happens before the slew starts
    assert ev.filter((pl.col("t") > 0) & (pl.col("t") < 3.0)).height == 0


def test_paper_both_joints_slip_during_the_working_cycle(paper):
    cycle = paper.table.filter((pl.col("t") >= 3.0) & (pl.col("t") <= 10.0))
    for k, joint in enumerate(JOINTS, 1):
        m = modes(cycle, k)
        assert np.any(m != "stick"), f"{joint} never slips during 3–10 s"
        br = paper.events.filter((pl.col("joint") == joint) & (pl.col("kind") == "breakaway"))
        assert br.height >= 1 and 3.0 <= br["t"][0] <= 10.0, f"{joint} first breakaway {br['t'].to_list()}"


def test_paper_comes_to_rest(paper):
    T, ev = paper.table, paper.events
    last = T.row(-1, named=True)
    assert last["t"] == pytest.approx(30.0)
    assert last["mode1"] == "stick" and last["mode2"] == "stick"
    assert last["dtheta1"] == 0.0 and last["dtheta2"] == 0.0
    last_stick = {}
    for joint in JOINTS:
        e = ev.filter(pl.col("joint") == joint)
        assert e["kind"][-1] == "stick" and e["to"][-1] == "stick", f"{joint} does not end stuck"
        last_stick[joint] = float(e["t"][-1])
    theta1, theta2 = last["theta1"], last["theta2"]
    print(f"\npaper: final theta1 = {theta1:.6g} rad, theta2 = {theta2:.6g} rad; "
          f"last stick: omega at {last_stick['omega']:.6f} s, P at {last_stick['P']:.6f} s; "
          f"{ev.height} events; W_friction(30 s) = {last['W_friction']:.4f} J, W_drive = {last['W_drive']:.4f} J")
    # friction holds the chain close to hanging straight: the static moment capacity (~50–70 N·m)
    # balances the gravity moment of a ~870 kg chain tilted by only a few mrad
    assert 0 < abs(theta1) < 0.02 and 0 < abs(theta2) < 0.05
    # both come to rest after the working cycle has ended and well before the end of the run
    assert 10.0 < last_stick["omega"] < 28.0 and 10.0 < last_stick["P"] < 28.0
    # and stay at rest: the rows after the last stick are all identical in θ̇
    after = T.filter(pl.col("t") > max(last_stick.values()))
    assert after.height > 100
    assert np.all(after["dtheta1"].to_numpy() == 0.0) and np.all(after["dtheta2"].to_numpy() == 0.0)
    # at rest, E(30) − E(0) = W_drive + W_friction is the potential energy of the slightly
    # tilted chain: ≥ 0 (hanging straight is the minimum) and small: friction dissipated
    # nearly all the work the drive put in
    gain = last["W_drive"] + last["W_friction"]
    assert last["W_drive"] > 1.0 and last["W_friction"] < 0
    assert 0.0 <= gain < 0.01 * last["W_drive"]
    assert gain == pytest.approx(last["E"] - T["E"][0], rel=1e-6, abs=1e-6)


def test_paper_friction_dissipates(paper):
    T = paper.table
    pf = T["P_friction"].to_numpy()
    wf = T["W_friction"].to_numpy()
    # P_friction = Σ τ_f·θ̇ = −Σ M_T |θ̇|: non-positive without any tolerance
    assert np.all(pf <= 0.0), f"P_friction > 0: {pf.max():.3e} W"
    # W_friction ≤ 0 and non-increasing, to 1e-9 of the energy scale (the event-location slack
    # justified in test_invariants.assert_dissipative; observed: exactly non-increasing)
    e = T["E"].to_numpy()
    tol = 1e-9 * max(float(np.max(np.abs(e - e[0]))), float(T["E_kin"].max()), 1.0)
    assert np.all(wf <= tol)
    dw = np.diff(wf)
    assert np.all(dw <= tol), f"W_friction rises by {dw.max():.3e} J"
    print(f"\npaper: max row-to-row change of W_friction {dw.max():.3e} J, max P_friction {pf.max():.3e} W")
    assert wf[-1] < -1.0  # it did dissipate
    # P_friction and M_f agree: P = M_f1·θ̇1 + M_f2·θ̇2
    p = T["M_f1"].to_numpy() * T["dtheta1"].to_numpy() + T["M_f2"].to_numpy() * T["dtheta2"].to_numpy()
    np.testing.assert_allclose(pf, p, rtol=1e-12, atol=1e-12)


def test_paper_friction_moments(paper):
    worst = check_friction_moments(paper, min_slip_rows=100)
    print("\npaper friction moments:", {k: f"{v:.3e}" for k, v in worst.items()})
    # the hold while stuck goes up close to the capacity somewhere (the breakaways)
    assert worst["omega stuck |M_f|/M_T(mu_S)"] > 0.5


def test_paper_events_table(paper):
    check_events_table(paper)
    check_modes_follow_events(paper)
    kinds = set(paper.events["kind"].to_list())
    assert {"initial", "stick", "breakaway", "reversal", "enter_band", "leave_band"} <= kinds


def test_paper_mode_columns_match_velocity(paper):
    for k in (1, 2):
        m = modes(paper.table, k)
        w = paper.table[f"dtheta{k}"].to_numpy()
        assert np.all(w[m == "stick"] == 0.0)
        assert np.all(w[m == "slip+"] > 0.0) and np.all(w[m == "slip-"] < 0.0)


# --------------------------------------------------------------------------------------------
# switches: ring = False, friction_circle = False


def _with(sc: Scenario, **opts) -> Scenario:
    return sc.replace(joints={k: dataclasses.replace(v, **opts) for k, v in sc.joints.items()})


SWITCHES = [{"ring": True, "friction_circle": True}, {"ring": False, "friction_circle": True},
            {"ring": True, "friction_circle": False}, {"ring": False, "friction_circle": False}]


@pytest.mark.parametrize("opts", SWITCHES[1:], ids=["no_ring", "no_friction_circle", "neither"])
def test_switches_change_the_friction_moment(opts):
    """With the switch, |M_f| follows the switched formula (ring=False: no M_T2;
    friction_circle=False: |N| = |R⊥|) on the run's own reactions, and differs clearly from
    each of the other three formulas on the same reactions."""
    base = Scenario.paper(t_end=12.0, output_step=0.01)
    r = cranepy.simulate(_with(base, **opts))
    check_friction_moments(r, min_slip_rows=100)
    for k, joint in enumerate(JOINTS, 1):
        f, rad, ax, mf, w, m = joint_arrays(r, k)
        out_band = (m != "stick") & (np.abs(w) >= f.stick_band * (1 + BAND_MARGIN))
        for other in SWITCHES:
            if other == opts:
                continue
            g = dataclasses.replace(f, **other)
            ref = capacity(g, f.kinetic, rad, ax)[out_band]
            rel = np.abs(np.abs(mf[out_band]) - ref) / ref
            assert rel.max() > 1e-3, f"{joint}: {opts} indistinguishable from {other}"
    # with ring=False the moment is the journal term alone
    if opts["ring"] is False:
        for k, joint in enumerate(JOINTS, 1):
            f, rad, ax, mf, w, m = joint_arrays(r, k)
            out_band = (m != "stick") & (np.abs(w) >= f.stick_band * (1 + BAND_MARGIN))
            normal = rad / math.sqrt(1 + f.kinetic ** 2) if f.friction_circle else rad
            np.testing.assert_allclose(np.abs(mf[out_band]), f.journal_radius * f.kinetic * normal[out_band],
                                       rtol=CAPACITY_RTOL, atol=CAPACITY_RTOL)
    # and the motion itself changes
    assert not cranepy.simulate(base).table["theta1"].equals(r.table["theta1"])


# --------------------------------------------------------------------------------------------
# random scenarios: the friction moment formulas and the events table


def fl(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


# anywhere in ±1 rad/s, plus event-boundary values (at rest, subnormal, far below ε, exactly
# on the stick bands; see the regression tests at the end of test_invariants.py).
RATES = st.one_of(fl(-1.0, 1.0), st.sampled_from([0.0, 5e-324, -5e-324, 1e-10, -1e-10, 1e-6, -1e-6, 1e-5, 1e-4]))


@st.composite
def friction_scenarios(draw) -> Scenario:
    def fr():
        mu_s = draw(fl(0.0, 0.5))
        r1 = draw(fl(0.01, 0.1))
        return Friction(static=mu_s, kinetic=mu_s * draw(fl(0.0, 1.0)), journal_radius=r1,
                        ring_outer_radius=r1 + draw(fl(0.001, 0.05)),
                        stick_band=draw(st.sampled_from([1e-6, 1e-5, 1e-4])),
                        ring=draw(st.booleans()), friction_circle=draw(st.booleans()))

    def trap(peak):
        start, dur = draw(fl(0.0, 2.0)), draw(fl(0.2, 3.0))
        end = start + dur
        # up to the limiting triangle profile
        return Trapezoid(start=start, end=end, peak=draw(fl(-peak, peak)), ramp=(end - start) / 2 * draw(fl(0.05, 1.0)))

    bodies = (Body(dims=(0.1, 0.15, draw(fl(0.3, 2.0))), density=7700.0),
              Body(dims=(0.15, 0.1, draw(fl(0.3, 1.5))), density=7700.0),
              Body(dims=(draw(fl(0.3, 5.0)), draw(fl(0.1, 0.8)), draw(fl(0.1, 0.8))), density=draw(fl(300, 1200))))
    return Scenario(bodies=bodies, slew=trap(0.5), rotation=trap(1.0),
                    initial={"theta1": draw(fl(-0.5, 0.5)), "theta2": draw(fl(-0.5, 0.5)),
                             "dtheta1": draw(RATES), "dtheta2": draw(RATES)},
                    joints={"omega": fr(), "P": fr()}, t_end=6.0, output_step=0.02)


def drawn(link: float, load: tuple[float, float, float], rotation: Trapezoid, omega: Friction,
          p: Friction) -> Scenario:
    """A scenario this test drew: the boom at rest, θ₁ = 0.5 rad, 6 s; the link's length, the
    load's dimensions (density 300 kg/m³), the rotator's drive and the joints' friction as drawn."""
    return Scenario(
        bodies=(Body(dims=(0.1, 0.15, link), density=7700.0), Body(dims=(0.15, 0.1, 1.0), density=7700.0),
                Body(dims=load, density=300.0)),
        slew=Trapezoid(start=0.0, end=1.0, peak=0.0, ramp=0.5), rotation=rotation,
        initial={"theta1": 0.5, "theta2": 0.0, "dtheta1": 0.0, "dtheta2": 0.0},
        joints={"omega": omega, "P": p}, t_end=6.0, output_step=0.02)


# Found by this test: without friction (μ = 0), the rotator starting up at 1.9375 s turns P back
# and forth within a single step while its velocity is inside the band; the step's ends did not
# show the two velocity zeros, so the row at 1.94 s had θ̇₂ < 0 under slip+.
FRICTIONLESS = Friction(static=0.0, kinetic=0.0, journal_radius=0.0625, ring_outer_radius=0.09375,
                        stick_band=1e-6, ring=False, friction_circle=False)
DIP_IN_A_STEP = drawn(1.125, (4.0, 0.125, 0.5), Trapezoid(start=1.9375, end=2.9375, peak=1.0, ramp=0.5),
                      FRICTIONLESS, FRICTIONLESS)


# Found by this test: P (μ_S = 0.125, μ_K = 0) breaks away at 0.165 s where its slipping
# acceleration, (|τ*| − M_T(μ_S))/inertia, is zero up to round-off: it came out 3e-15 rad/s²
# the wrong way, the velocity zero that followed stuck P again with |τ*| above M_T(μ_S) by 8e-15
# of it (which the choice of modes allows, within 1e-12), and the breakaway's function, negative
# from the start, never crossed zero: P carried 28 N·m against its 16 N·m capacity until the
# drive's breakpoint at 0.25 s. Both now read the same bound (`holds` in rust/src/hybrid.rs).
SINGLE_STICKS = Friction(static=0.5, kinetic=0.5, journal_radius=0.0625, ring_outer_radius=0.09375,
                         stick_band=1e-6, ring=True, friction_circle=False)
NO_KINETIC = Friction(static=0.125, kinetic=0.0, journal_radius=0.0625, ring_outer_radius=0.09375,
                      stick_band=1e-6, ring=False, friction_circle=False)
STUCK_PAST_CAPACITY = drawn(1.0, (3.0, 0.5, 0.5), Trapezoid(start=0.0, end=1.0, peak=1.0, ramp=0.25),
                            SINGLE_STICKS, NO_KINETIC)


@given(sc=friction_scenarios())
@example(sc=DIP_IN_A_STEP)
@example(sc=STUCK_PAST_CAPACITY)
def test_random_friction_moments_and_events(sc):
    r = cranepy.simulate(sc)
    check_friction_moments(r)
    check_events_table(r)
    check_modes_follow_events(r)
    assert np.all(r.table["P_friction"].to_numpy() <= 0.0)


# --------------------------------------------------------------------------------------------
# without friction


@pytest.mark.parametrize("sc", [
    Scenario.paper(friction=False, t_end=12.0),
    Scenario(friction=False, initial={"theta1": 0.3, "dtheta2": -0.5}, t_end=4.0),
], ids=["paper", "free"])
def test_without_friction(sc):
    r = cranepy.simulate(sc)
    T = r.table
    for c in ("M_f1", "M_f2", "W_friction", "P_friction"):
        assert np.all(T[c].to_numpy() == 0.0), c
    assert T["mode1"].null_count() == T.height and T["mode2"].null_count() == T.height
    assert r.events.height == 0
    assert r.events.columns == ["t", "joint", "kind", "from", "to"]
    # and the joints do move (nothing holds them)
    assert np.any(T["dtheta1"].to_numpy() != 0.0) and np.any(T["dtheta2"].to_numpy() != 0.0)
