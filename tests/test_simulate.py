"""simulate(), Result and failures during a run."""

import math

import numpy as np
import polars as pl
import pytest

import cranepy
from cranepy import IntegrationError, ScenarioError
from cranepy.results import MODES

COLUMNS = (["t", "theta1", "theta2", "dtheta1", "dtheta2", "ddtheta1", "ddtheta2", "phi", "dphi", "Phi", "dPhi"]
           + [f"{p}_{a}" for p in ("Omega", "P", "Q", "C1", "C2", "C3") for a in "xyz"]
           + ["E_kin", "E_pot", "E", "P_drive", "W_drive", "M_f1", "M_f2", "F_Omega_radial", "F_Omega_axial",
              "F_P_radial", "F_P_axial", "mode1", "mode2", "P_friction", "W_friction"])


def test_table_has_every_documented_column():
    r = cranepy.simulate(cranepy.Scenario.paper(t_end=1.0))
    assert r.table.columns == COLUMNS
    assert r.table.height == 101
    assert np.allclose(r.table["t"].to_numpy(), np.arange(101) * 0.01, rtol=0, atol=1e-12)
    assert r.table["mode1"].dtype == pl.Enum(list(MODES))
    assert r.events.columns == ["t", "joint", "kind", "from", "to"]
    assert set(r.stats) >= {"steps", "rejected", "rhs_evals", "events", "breakpoints"}
    assert "101 rows" in repr(r)


def test_points_follow_model_md_geometry():
    # At rest at θ = 0 the chain hangs straight down from Ω (docs/model.md §2).
    r = cranepy.simulate(cranepy.Scenario(t_end=0.1))
    row = r.table.row(0, named=True)
    assert (row["Omega_x"], row["Omega_y"], row["Omega_z"]) == pytest.approx((2.898, 0.0, 5.298))
    assert row["P_z"] == pytest.approx(5.298 - 1.0)
    assert row["Q_z"] == pytest.approx(5.298 - 1.9)
    assert row["C3_z"] == pytest.approx(5.298 - 1.9 - 0.3)
    assert row["E_kin"] == 0.0


def test_frictionless_has_no_modes_or_friction():
    r = cranepy.simulate(cranepy.Scenario.paper(friction=False, t_end=12.0))
    assert r.table["mode1"].null_count() == r.table.height
    assert (r.table["M_f1"] == 0).all() and (r.table["W_friction"] == 0).all()
    assert r.events.height == 0


def test_both_ways_of_building_the_table_agree():
    # The table and the events are built from polars' building blocks (`_assemble_direct`,
    # `_gather_direct`), with its public constructors as the fallback (`_assemble_public`,
    # `_gather_public`): the same frames, column for column, for a run with mode columns and
    # events (friction) and one with null modes and none (frictionless), and the shared null
    # column keeps its own name.
    from cranepy import _engine, results

    if (results._ASSEMBLE, results._GATHER) != (results._assemble_direct, results._gather_direct):
        pytest.skip("this polars' internals differ: the public path is in use")
    for sc in (cranepy.Scenario.paper(t_end=6.0), cranepy.Scenario.paper(friction=False, t_end=6.0)):
        raw = _engine.simulate(sc.to_engine_json())
        direct = results._to_result(sc, raw)
        results._ASSEMBLE, results._GATHER = results._assemble_public, results._gather_public
        try:
            public = results._to_result(sc, raw)
        finally:
            results._ASSEMBLE, results._GATHER = results._assemble_direct, results._gather_direct
        for d, p in ((direct.table, public.table), (direct.events, public.events)):
            assert d.schema == p.schema and d.equals(p)
        assert direct.table.height == raw["rows"] and direct.table.width == len(raw["names"])
        assert direct.events.height == len(raw["events"]["t"])
    assert results._no_mode(direct.table.height).name == ""


def test_mode_columns_and_events_read_the_engine_codes():
    # Every Enum column comes out of one gather: each joint's modes from its own codes, the
    # events' `from` and `to` from theirs. Held against the codes and names themselves.
    from cranepy import _engine, results

    sc = cranepy.Scenario.paper(t_end=8.0)
    raw = _engine.simulate(sc.to_engine_json())
    r = results._to_result(sc, raw)
    cap, rows = raw["capacity"], raw["rows"]
    name_of = {-1: "slip-", 0: "stick", 1: "slip+"}
    for i, (name, kind) in enumerate(zip(raw["names"], raw["kinds"])):
        if kind == "mode":
            assert r.table[name].to_list() == [name_of[int(c)] for c in raw["data"][i * cap:i * cap + rows]]
    assert r.events.height > 10
    for end in ("from", "to"):
        assert r.events[end].to_list() == raw["events"][end]
    assert {"stick", "slip+", "slip-"} <= set(r.table["mode1"].to_list()) | set(r.table["mode2"].to_list())


def test_bad_engine_mode_codes_are_internal_errors():
    from cranepy import _engine, results
    from cranepy.exceptions import InternalError

    sc = cranepy.Scenario.paper(t_end=4.0)
    raw = _engine.simulate(sc.to_engine_json())
    i = raw["kinds"].index("mode")
    for bad in (2.0, 0.5, float("nan")):
        raw["data"][i * raw["capacity"]] = bad
        with pytest.raises(InternalError, match=raw["names"][i]):
            results._to_result(sc, raw)
    raw = _engine.simulate(sc.to_engine_json())
    raw["events"]["to"][0] = "sliding"
    with pytest.raises(InternalError, match="sliding"):
        results._to_result(sc, raw)


def test_step_size_too_small_raises_with_partial_results():
    # The smallest relative tolerance accepted, no absolute one and a floor on the step: the
    # stick–slip transitions at ~3.9 s ask for steps below min_step.
    sc = cranepy.Scenario.paper(rtol=1e-15, atol=1e-300, min_step=1e-6)
    with pytest.raises(IntegrationError) as info:
        cranepy.simulate(sc)
    e = info.value
    assert isinstance(e, cranepy.CraneError)
    assert e.cause == "step_size_too_small"
    shown = repr(e.time).removesuffix(".0")           # as the engine prints a time: 3, 3.89…
    assert "below the minimum" in str(e) and f"t = {shown} s" in str(e)
    assert isinstance(e.partial, cranepy.Result)
    assert e.partial.table["t"].max() <= e.time


@pytest.mark.parametrize(("changes", "field", "words"), [
    ({"rtol": 1e-18}, "rtol", "cannot be met"),
    ({"max_step": 1e-12, "t_end": 2.0}, "max_step", "needs at least 2.000e12 steps"),
    ({"max_step": 1e-3, "max_steps": 29_999}, "max_step", "step limit of 29999 steps"),
])
def test_runs_that_cannot_finish_are_refused_at_once(changes, field, words):
    """A tolerance below double precision's rounding, or a step bound that needs more steps than
    max_steps, fails before the run (not minutes later at the step limit)."""
    with pytest.raises(ScenarioError) as info:
        cranepy.simulate(cranepy.Scenario.paper(**changes))
    assert info.value.field == field and words in str(info.value), str(info.value)
    cranepy.Scenario.paper(max_step=1e-3, max_steps=30_000, t_end=30.0).validate()  # exactly enough


def test_row_limit_refused_before_the_run():
    with pytest.raises(ScenarioError) as info:
        cranepy.simulate(cranepy.Scenario(t_end=3600.0 * 24 * 365, output_step=1e-3))
    assert info.value.field == "output_step" and "row limit" in str(info.value)


def test_to_parquet_round_trip(tmp_path):
    r = cranepy.simulate(cranepy.Scenario.paper(t_end=4.0))
    path = tmp_path / "t.parquet"
    r.to_parquet(path)
    assert pl.read_parquet(path).equals(r.table)


def _longest_period(sc: cranepy.Scenario, t: float) -> float:
    """The chain's longest small-oscillation period with the inputs frozen at ``t`` [s]."""
    return float(cranepy.modes(sc, t=t)["period"].max())


def test_residual_swing_is_null_until_the_run_can_show_it():
    """(issue 35) The paper's drives stop at 10 s: a run to 10 s reported residual swings of 0
    ("perfect damping"), one to 10.5 s 0.078 rad where the swing is 0.133 rad. A window after
    the drives stop shorter than the chain's longest period is null, and summary() says why."""
    full = cranepy.simulate(cranepy.Scenario.paper()).summary()
    period = _longest_period(cranepy.Scenario.paper(), full["drive_end"])
    assert 2.0 < period < 5.0
    for t_end in (8.0, 10.0, 10.5, 10.0 + 0.99 * period):
        r = cranepy.simulate(cranepy.Scenario.paper(t_end=t_end))
        with pytest.warns(cranepy.MetricWarning, match="residual_theta1, residual_theta2") as caught:
            s = r.summary()
        assert s["residual_theta1"] is None and s["residual_theta2"] is None, (t_end, s)
        assert s["peak_theta2"] is not None and s["energy_dissipated"] is not None
        if t_end >= 10.0:
            assert f"period, {period:.4f}".rstrip("0") in str(caught[0].message), caught[0].message
            assert f"t_end ≥ {math.ceil((10.0 + period) * 1e4) / 1e4:g} s determines it" in str(caught[0].message)
    # A window of one period (on the output grid) shows the swing: close to the full run's.
    r = cranepy.simulate(cranepy.Scenario.paper(t_end=10.0 + math.ceil(period / 0.01) * 0.01))
    s = r.summary()
    assert s["residual_theta2"] == pytest.approx(full["residual_theta2"], rel=0.02)
    # The rule is in the metric's description.
    described = cranepy.metrics(cranepy.Scenario.paper()).filter(pl.col("name") == "residual_theta2")
    assert "longest small-oscillation period" in described["description"][0]


def test_stats_events_is_the_events_tables_length():
    """(issue 35) stats['events'] was 112 for the paper's 88 events: the integrator's stops at
    located zeros of the event functions (the kinks among them), now stats['event_stops']."""
    for sc in (cranepy.Scenario.paper(), cranepy.Scenario.paper(t_end=12.0, friction=False)):
        r = cranepy.simulate(sc)
        assert r.stats["events"] == r.events.height
        assert "event_stops" in r.stats
    r = cranepy.simulate(cranepy.Scenario.paper())
    # Every located mode change is a stop; those decided at t = 0 or at a breakpoint are not.
    located = r.events.filter(pl.col("t") > 0).height
    assert r.stats["event_stops"] >= located - r.stats["breakpoints"]


def test_a_failed_runs_partial_carries_its_stats_and_summary():
    """(issue 35) The partial Result of a failed run had every stats counter at 0 and an empty
    summary(): it has the work done up to the failure, and the metrics of its rows (the residual
    swing null: the run failed before the drives stopped)."""
    sc = cranepy.Scenario.paper(rtol=1e-15, atol=1e-300, min_step=1e-6)
    with pytest.raises(IntegrationError) as info:
        cranepy.simulate(sc)
    partial = info.value.partial
    assert partial.stats["steps"] > 0 and partial.stats["rhs_evals"] > partial.stats["steps"]
    assert partial.stats["events"] == partial.events.height
    with pytest.warns(cranepy.MetricWarning, match="before the drives stop"):
        s = partial.summary()
    assert list(s) == list(cranepy.metrics(sc)["name"])
    t = partial.table
    assert s["peak_theta1"] == t["theta1"].abs().max()
    assert s["max_F_P_radial"] == t["F_P_radial"].max()
    assert s["energy_dissipated"] == -t["W_friction"][-1]
    assert s["residual_theta1"] is None and s["time_to_rest"] is None
