"""Sweeps: grid and list forms, errors recorded, order and bits independent of workers, the
same on a real Dask LocalCluster."""

import math

import polars as pl
import pytest

import cranepy
from cranepy import Scenario, ScenarioError, Trapezoid
from cranepy.sweep import METRICS, ParameterPathError, with_parameters

# Paper-like and quick: 13 s, coarse output (3 s after the drives stop: more than the chain's
# longest period, 2.95 s, so that the residual swing is determined).
BASE = Scenario.paper(t_end=13.0, output_step=0.05)


def test_with_parameters_paths():
    sc = with_parameters(BASE, {"slew.peak": 0.3, "bodies[2].density": 950.0, "initial.theta1": 0.01,
                                "joints.omega.static": 0.25, "t_end": 5.0})
    assert sc.slew.peak == 0.3 and sc.bodies[2].density == 950.0 and sc.initial["theta1"] == 0.01
    assert sc.joints["omega"].static == 0.25 and sc.t_end == 5.0
    assert sc.bodies[0] == BASE.bodies[0] and BASE.slew.peak == 0.25
    for bad in ("slew.peek", "bodies[5].density", "initial.theta9", "t_end.value", "joints.Q.static", "1abc"):
        with pytest.raises(ParameterPathError):
            with_parameters(BASE, {bad: 1.0})


def test_grid_is_the_cartesian_product_in_order():
    grid = {"slew.peak": [0.1, 0.2], "slew.ramp": [0.5, 1.0, 1.5]}
    f = cranepy.sweep(BASE, grid=grid, progress=False)
    assert f.height == 6
    assert f["slew.peak"].to_list() == [0.1, 0.1, 0.1, 0.2, 0.2, 0.2]
    assert f["slew.ramp"].to_list() == [0.5, 1.0, 1.5] * 2
    assert f.columns == ["slew.peak", "slew.ramp", *METRICS, "error"]
    assert f["error"].null_count() == 6


def test_rows_equal_single_runs():
    grid = {"slew.peak": [0.15, 0.3], "joints.P.kinetic": [0.1, 0.2]}
    f = cranepy.sweep(BASE, grid=grid, progress=False)
    for row in f.iter_rows(named=True):
        sc = with_parameters(BASE, {k: row[k] for k in grid})
        s = cranepy.simulate(sc).summary()
        for m in METRICS:
            assert (row[m] is None and s[m] is None) or row[m] == s[m], m


def test_failures_are_recorded_and_the_sweep_goes_on():
    items = [
        {"slew.ramp": 0.5},
        {"slew.ramp": 3.0},                      # longer than half the trapezoid: invalid
        {"bodies[2].density": -1.0},             # invalid
        {"rtol": 1e-15, "atol": 1e-300, "min_step": 1e-6},  # fails part-way
        BASE.replace(slew=Trapezoid(start=1.0, end=3.0, peak=0.1, ramp=0.5)),
    ]
    f = cranepy.sweep(BASE, scenarios=items, progress=False)
    assert f["scenario"].to_list() == [0, 1, 2, 3, 4]
    err = f["error"].to_list()
    assert err[0] is None and err[4] is None
    assert "slew.ramp" in err[1] and "bodies[2].density" in err[2]
    assert "below the minimum" in err[3]
    assert f["peak_theta1"][1] is None and f["peak_theta1"][0] > 0


def test_bit_identical_whatever_the_workers():
    grid = {"slew.peak": [0.1, 0.17, 0.25, 0.31], "bodies[2].density": [800.0, 950.0]}
    a = cranepy.sweep(BASE, grid=grid, workers=1, progress=False)
    b = cranepy.sweep(BASE, grid=grid, workers=2, progress=False)
    c = cranepy.sweep(BASE, grid=grid, progress=False)
    assert a.equals(b) and a.equals(c)


def test_tables_on_request_and_bad_arguments():
    f, results = cranepy.sweep(BASE, scenarios=[{"slew.peak": 0.2}, {"slew.ramp": 9.0}], tables=True, progress=False)
    assert isinstance(results[0], cranepy.Result) and results[1] is None
    assert results[0].table.equals(cranepy.simulate(with_parameters(BASE, {"slew.peak": 0.2})).table)
    with pytest.raises(ValueError):
        cranepy.sweep(BASE, grid={"t_end": [1.0]}, scenarios=[BASE])
    with pytest.raises(ValueError):
        cranepy.sweep(BASE, grid={"t_end": [1.0]}, metrics=["nope"])
    with pytest.raises(ValueError):
        cranepy.sweep(BASE, grid={"t_end": [1.0]}, workers=0)


def test_dask_local_cluster_equals_local_sweep():
    distributed = pytest.importorskip("dask.distributed")
    grid = {"slew.peak": [0.1, 0.2, 0.3], "slew.ramp": [0.5, 1.0]}
    local = cranepy.sweep(BASE, grid=grid, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            remote = cranepy.sweep(BASE, grid=grid, client=client, chunk_size=2, progress=False)
    assert remote.equals(local)


def test_residual_swing_too_short_a_window_is_null_and_warned():
    """(issue 35) A sweep over t_end showed a residual swing of 0 for runs that end when the
    drives stop, as if damped perfectly: null below the chain's longest period after the drives
    stop, one warning for the sweep, and the rows determined where the window is long enough."""
    with pytest.warns(cranepy.MetricWarning, match=r"residual_theta1, residual_theta2: null in 2 of 3 rows") as w:
        f = cranepy.sweep(BASE, grid={"t_end": [10.0, 10.5, 13.0]}, progress=False)
    assert len([x for x in w if issubclass(x.category, cranepy.MetricWarning)]) == 1
    assert f["residual_theta2"].to_list()[:2] == [None, None]
    assert f["residual_theta2"][2] == cranepy.simulate(BASE).summary()["residual_theta2"]
    assert f["error"].null_count() == 3
    # A sweep that keeps other metrics only says nothing.
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error", cranepy.MetricWarning)
        cranepy.sweep(BASE, grid={"t_end": [10.0]}, metrics=["peak_theta2"], progress=False)
