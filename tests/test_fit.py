"""cranepy.fit: known answers on data the engine makes from known parameters.

Every record here is simulated with fast step settings (the same settings for the data and the
fit, so that a noise-free fit can reach the truth to the optimizer's tolerance): short records
(8–12 s at 100 Hz), and noise from numpy's default_rng(seed) where a test needs it.
"""

from __future__ import annotations

import importlib.util
import json
import math
import re
import statistics
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402
import pytest  # noqa: E402

import cranepy  # noqa: E402
from cranepy import CorrelationWarning, ScenarioError  # noqa: E402
from cranepy.cli import main  # noqa: E402
from cranepy.fit import CORRELATION_LIMIT, SEARCH_PER_PARAMETER  # noqa: E402
from cranepy.sweep import parameter, with_parameters  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FAST = {"rtol": 1e-8, "atol": 1e-11, "max_step": 0.05}
SIGMA = 1e-4  # [rad] encoder noise
FRICTION_BOUNDS = (0.05, 0.6)


def times(t_end: float, rate: float = 100.0) -> np.ndarray:
    return np.round(np.arange(0.0, t_end + 1e-9, 1.0 / rate), 10)


def record(truth_scenario: cranepy.Scenario, t: np.ndarray, cols=("theta1", "theta2")) -> pl.DataFrame:
    """The engine's θ at the times t: measurements without noise."""
    r = cranepy.simulate(truth_scenario.replace(output_times=tuple(float(x) for x in t), t_end=float(t[-1])))
    return r.table.select("t", *cols)


def noisy(clean: pl.DataFrame, seed: int, sigma: float = SIGMA) -> pl.DataFrame:
    rng = np.random.default_rng(seed)
    cols = [c for c in clean.columns if c != "t"]
    return clean.with_columns([pl.col(c) + rng.normal(0.0, sigma, clean.height) for c in cols])


def paper(t_end: float, **changes) -> cranepy.Scenario:
    return cranepy.Scenario.paper(t_end=t_end, **FAST, **changes)


def pendulum(damping: float = 50.0) -> cranepy.Scenario:
    """One cuboid on one frictionless joint, swinging from 0.2 rad: its motion depends on the
    damping over the moment of inertia, c/I ∝ c/ρ, not on the density and damping apart (and
    without damping not on the density at all)."""
    return cranepy.Scenario(bodies=(cranepy.Body(dims=(0.2, 0.2, 2.0), density=900.0),),
                            joints={"omega": cranepy.Joint(axis="y", damping=damping)}, friction=False,
                            initial={"theta1": 0.2}, t_end=8.0, **FAST)


@pytest.fixture(scope="module")
def small_fit(tmp_path_factory):
    """A two-parameter fit of an 8 s noisy record (omega's static, P's kinetic coefficient),
    with the data also written as CSV and Parquet."""
    truth = {"joints.omega.static": 0.21, "joints.P.kinetic": 0.21}
    base = paper(8.0)
    data = noisy(record(with_parameters(base, truth), times(8.0)), seed=7)
    folder = tmp_path_factory.mktemp("fitdata")
    data.write_csv(folder / "data.csv")
    data.write_parquet(folder / "data.parquet")
    bounds = {p: FRICTION_BOUNDS for p in truth}
    return {"base": base, "truth": truth, "data": data, "folder": folder, "bounds": bounds,
            "fit": cranepy.fit(base, data, bounds)}


# 1. Noise-free data made by the engine from known parameters: recovered to 1e-6 relative.

def test_noise_free_friction_coefficients_are_recovered():
    # Ω's static and kinetic and P's kinetic coefficient, from Table II as the first guess.
    truth = {"joints.omega.static": 0.21, "joints.omega.kinetic": 0.095, "joints.P.kinetic": 0.21}
    base = paper(10.0)
    data = record(with_parameters(base, truth), times(10.0))
    f = cranepy.fit(base, data, {p: FRICTION_BOUNDS for p in truth})
    assert f.initial == {"joints.omega.static": 0.2, "joints.omega.kinetic": 0.1, "joints.P.kinetic": 0.2}
    for p, v in truth.items():
        assert f.values[p] == pytest.approx(v, rel=1e-6), p
    assert max(f.residual_rms.values()) < 1e-9
    assert f.simulations > f.evaluations > 0 and f.jacobians > 0
    # A smooth residual at the integration's own error is no local minimum.
    assert f.converged and f.searched == 3 * SEARCH_PER_PARAMETER


def test_noise_free_density_and_damping_are_recovered():
    # Friction off: the log's density (its mass) and a viscous damper on P, through the drive.
    truth = {"bodies[2].density": 950.0, "joints.P.damping": 120.0}
    base = with_parameters(paper(10.0, friction=False), {"joints.P.damping": 100.0})
    data = record(with_parameters(base, truth), times(10.0))
    f = cranepy.fit(base, data, {"bodies[2].density": (500.0, 1500.0), "joints.P.damping": (0.0, 1000.0)})
    for p, v in truth.items():
        assert f.values[p] == pytest.approx(v, rel=1e-6), p
    assert f.unidentifiable == []


# 2. Gaussian noise: the standard errors are right (the truth within 3 of them in ≥ 90 % of draws).

def test_standard_errors_cover_the_truth():
    truth = {"joints.omega.kinetic": 0.095, "joints.P.kinetic": 0.21}
    base = paper(12.0)
    clean = record(with_parameters(base, truth), times(12.0))
    z = {p: [] for p in truth}
    for seed in range(10):
        with warnings.catch_warnings():
            warnings.simplefilter("error", CorrelationWarning)
            f = cranepy.fit(base, noisy(clean, seed), {p: FRICTION_BOUNDS for p in truth})
        for p in truth:
            assert 0.0 < f.std_errors[p] < 1e-3, (p, f.std_errors[p])
            z[p].append((f.values[p] - truth[p]) / f.std_errors[p])
        # The residual is the noise.
        for c, rms in f.residual_rms.items():
            assert rms == pytest.approx(SIGMA, rel=0.1), c
    for p, zs in z.items():
        zs = np.array(zs)
        assert np.sum(np.abs(zs) <= 3.0) >= 9, (p, zs)
        # Standard errors neither too small nor inflated (a huge one would pass the count above):
        # the spread of the standardized errors is about 1 (10 draws: 0.4–2 is far outside chance).
        assert 0.4 < math.sqrt(np.mean(zs ** 2)) < 2.0, (p, zs)


# 3. An unidentifiable pair: CorrelationWarning, FitResult.unidentifiable names it.

def test_unidentifiable_pair_warns():
    truth = {"bodies[0].density": 950.0, "joints.omega.damping": 60.0}
    base = pendulum()
    data = noisy(record(with_parameters(base, truth), times(8.0), cols=("theta1",)), seed=1)
    with pytest.warns(CorrelationWarning, match=r"bodies\[0\]\.density and joints\.omega\.damping"):
        f = cranepy.fit(base, data, {"bodies[0].density": (500.0, 1500.0), "joints.omega.damping": (0.0, 500.0)})
    assert f.unidentifiable == [("bodies[0].density", "joints.omega.damping")]
    corr = f.correlation.filter(pl.col("parameter") == "bodies[0].density")["joints.omega.damping"][0]
    assert abs(corr) > CORRELATION_LIMIT
    # What the data do determine: the ratio c/ρ.
    ratio = f.values["joints.omega.damping"] / f.values["bodies[0].density"]
    assert ratio == pytest.approx(60.0 / 950.0, rel=1e-3)


def test_an_identifiable_parameter_does_not_warn():
    # The control: the log's density in the three-body chain (friction off, no drive, a swing
    # from rest) changes the mass ratios, so the periods: determined, no warning.
    base = cranepy.Scenario(friction=False, initial={"theta1": 0.1, "theta2": 0.05}, t_end=8.0, **FAST)
    data = noisy(record(with_parameters(base, {"bodies[2].density": 950.0}), times(8.0)), seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CorrelationWarning)
        f = cranepy.fit(base, data, {"bodies[2].density": (500.0, 1500.0)})
    assert f.unidentifiable == []
    assert abs(f.values["bodies[2].density"] - 950.0) <= 3 * f.std_errors["bodies[2].density"] < 1.0


def test_a_parameter_the_data_do_not_see_warns():
    base = pendulum(damping=0.0)
    data = noisy(record(with_parameters(base, {"bodies[0].density": 950.0}), times(8.0), cols=("theta1",)), seed=1)
    with pytest.warns(CorrelationWarning):
        f = cranepy.fit(base, data, {"bodies[0].density": (500.0, 1500.0)})
    assert f.unidentifiable == [("bodies[0].density",)]
    assert f.std_errors["bodies[0].density"] == math.inf


# 4. Inputs: CSV and Parquet, missing values, errors.

def test_csv_parquet_and_frame_give_the_same_fit(small_fit):
    a = small_fit["fit"]
    for path in ("data.csv", "data.parquet"):
        b = cranepy.fit(small_fit["base"], small_fit["folder"] / path, small_fit["bounds"])
        assert b.values == pytest.approx(a.values, rel=1e-12, abs=0), path
        assert b.std_errors == pytest.approx(a.std_errors, rel=1e-9), path
    b = cranepy.fit(small_fit["base"], str(small_fit["folder"] / "data.csv"), small_fit["bounds"])
    assert b.values == pytest.approx(a.values, rel=1e-12, abs=0)


def test_missing_values_are_skipped(small_fit, tmp_path):
    data = small_fit["data"]
    n = data.height
    idx = np.arange(n)
    th1 = data["theta1"].to_numpy().copy()
    th1[idx % 7 == 3] = np.nan                                  # NaN in theta1
    th2 = pl.Series("theta2", data["theta2"].to_numpy()).scatter(np.flatnonzero(idx % 11 == 5), None)  # null
    holes = data.with_columns(pl.Series("theta1", th1), th2)
    assert holes["theta2"].null_count() > 0 and holes["theta1"].is_nan().sum() > 0
    holes.write_csv(tmp_path / "holes.csv")
    holes.write_parquet(tmp_path / "holes.parquet")
    base, bounds = small_fit["base"], small_fit["bounds"]
    f = cranepy.fit(base, holes, bounds)
    assert all(math.isfinite(v) for v in f.values.values())
    assert all(math.isfinite(v) for v in f.residual_rms.values())
    for path in ("holes.csv", "holes.parquet"):
        assert cranepy.fit(base, tmp_path / path, bounds).values == pytest.approx(f.values, rel=1e-12, abs=0)
    # Skipping a missing sample is the same as leaving its row out (one column: rows drop cleanly).
    one = cranepy.fit(base, holes, bounds, columns=["theta1"])
    dropped = cranepy.fit(base, holes.select("t", "theta1").filter(pl.col("theta1").is_not_nan()), bounds)
    assert one.values == pytest.approx(dropped.values, rel=1e-9, abs=0)
    assert one.std_errors == pytest.approx(dropped.std_errors, rel=1e-6)
    assert one.residual_rms == pytest.approx(dropped.residual_rms, rel=1e-6)
    # ... and the fit with the holes is not the fit of the whole record (the holes did matter).
    assert one.values != pytest.approx(cranepy.fit(base, data, bounds, columns=["theta1"]).values, rel=1e-9)


def test_initial_guess_outside_bounds_names_the_path(small_fit):
    with pytest.raises(ScenarioError, match=r"joints\.P\.static") as e:
        cranepy.fit(small_fit["base"], small_fit["data"], {"joints.P.static": (0.35, 0.6)})  # 0.3 is below
    assert e.value.field == "joints.P.static"


def test_bad_columns_and_data_are_refused(small_fit):
    base, data, bounds = small_fit["base"], small_fit["data"], small_fit["bounds"]
    with pytest.raises(ScenarioError, match="not in the data"):
        cranepy.fit(base, data, bounds, columns=["dtheta1"])            # an output column, not measured
    with pytest.raises(ScenarioError, match="not an output column"):
        cranepy.fit(base, data.with_columns(pl.col("theta1").alias("encoder")), bounds, columns=["encoder"])
    with pytest.raises(ScenarioError, match="'t'"):
        cranepy.fit(base, data.rename({"t": "time"}), bounds)
    with pytest.raises(ScenarioError, match="does not exist"):
        cranepy.fit(base, "no/such/record.csv", bounds)


# 5. FitResult.

def test_fit_result(small_fit, tmp_path):
    f, truth, data = small_fit["fit"], small_fit["truth"], small_fit["data"]
    paths = list(truth)
    assert list(f.values) == list(f.std_errors) == paths
    for p in paths:
        assert abs(f.values[p] - truth[p]) <= 3 * f.std_errors[p], p
    assert f.correlation.columns == ["parameter", *paths]
    assert f.correlation["parameter"].to_list() == paths
    c = f.correlation.select(paths).to_numpy()
    assert np.allclose(np.diag(c), 1.0) and np.allclose(c, c.T) and np.all(np.abs(c) <= 1.0 + 1e-12)
    assert set(f.residual_rms) == {"theta1", "theta2"}
    assert all(rms == pytest.approx(SIGMA, rel=0.15) for rms in f.residual_rms.values())
    # The fitted scenario: the base with the values at the paths.
    for p in paths:
        assert parameter(f.scenario, p) == f.values[p]
    assert f.scenario == with_parameters(small_fit["base"], f.values)
    # Its run, at the data's times; the residual rms from it.
    assert f.result.table["t"].to_list() == data["t"].to_list()
    for col, rms in f.residual_rms.items():
        d = data[col].to_numpy() - f.result.table[col].to_numpy()
        assert rms == pytest.approx(float(np.sqrt(np.mean(d * d))), rel=1e-12)
    t = f.table()
    assert t.columns == ["parameter", "value", "std_error", "initial", "lower", "upper"]
    assert t["parameter"].to_list() == paths and t["value"].to_list() == [f.values[p] for p in paths]
    assert t["initial"].to_list() == [0.2, 0.2] and t["lower"].to_list() == [0.05, 0.05]
    assert f.success and f.unidentifiable == [] and f.seconds > 0


def test_fit_result_plot(small_fit, tmp_path):
    f = small_fit["fit"]
    written = f.plot(tmp_path / "figs")
    assert sorted(Path(p).name for p in written) == ["fit_theta1.png", "fit_theta2.png"]
    for p in written:
        assert Path(p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and Path(p).stat().st_size > 10_000
    figs = f.plot()
    assert sorted(figs) == ["fit_theta1", "fit_theta2"]
    for fig in figs.values():
        assert len(fig.axes) == 2
        plt.close(fig)


# 6. The command line.

def test_cli_fit(small_fit, tmp_path, capsys):
    # P's kinetic coefficient known (the truth's), Ω's static fitted from Table II's 0.2.
    known = with_parameters(small_fit["base"], {"joints.P.kinetic": 0.21})
    scenario = tmp_path / "scenario.toml"
    known.to_toml(scenario)
    data = str(small_fit["folder"] / "data.csv")
    out = tmp_path / "fit"
    args = ["fit", str(scenario), data, "--param", "joints.omega.static=0.05:0.6", "--out", str(out)]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "joints.omega.static = " in printed
    for name in ("fitted.toml", "parameters.csv", "correlation.csv", "fit_theta1.png", "fit_theta2.png"):
        assert (out / name).stat().st_size > 0, name
    params = pl.read_csv(out / "parameters.csv")
    assert params["parameter"].to_list() == ["joints.omega.static"]
    value = params["value"][0]
    assert value == pytest.approx(0.21, abs=0.01) and params["std_error"][0] > 0
    fitted = cranepy.Scenario.from_toml(out / "fitted.toml")
    assert fitted.joints["omega"].static == pytest.approx(value, rel=1e-12)
    assert with_parameters(fitted, {"joints.omega.static": 0.2}) == known   # nothing else changed
    corr = pl.read_csv(out / "correlation.csv")
    assert corr.columns == ["parameter", "joints.omega.static"] and corr["joints.omega.static"][0] == 1.0
    # Nothing is overwritten without --force.
    before = (out / "fitted.toml").read_bytes()
    assert main(args) == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "fitted.toml").read_bytes() == before
    assert main([*args, "--force", "--no-plots"]) == 0


def test_cli_fit_bad_param(small_fit, tmp_path, capsys):
    scenario = tmp_path / "scenario.toml"
    small_fit["base"].to_toml(scenario)
    data = str(small_fit["folder"] / "data.csv")
    for bad, message in (("joints.omega.static=0.05", "PATH=LOWER:UPPER"),
                         ("joints.omega.static=low:0.6", "PATH=LOWER:UPPER"),
                         ("joints.nope.static=0.05:0.6", "joints.nope.static"),
                         ("joints.omega.static=0.3:0.6", "initial guess")):
        out = tmp_path / "never"
        assert main(["fit", str(scenario), data, "--param", bad, "--out", str(out)]) == 2, bad  # refused input: 2
        err = capsys.readouterr().err
        assert err.startswith("cranepy: ") and message in err, (bad, err)
        assert not out.exists(), bad


def test_cli_fit_does_not_overwrite_a_figure(small_fit, tmp_path):
    scenario = tmp_path / "scenario.toml"
    small_fit["base"].to_toml(scenario)
    out = tmp_path / "fit"
    out.mkdir()
    (out / "fit_theta1.png").write_bytes(b"someone else's figure")
    code = main(["fit", str(scenario), str(small_fit["folder"] / "data.csv"), "--param",
                 "joints.omega.static=0.05:0.6", "--out", str(out)])
    assert (out / "fit_theta1.png").read_bytes() == b"someone else's figure"
    assert code == 2


# Known bug: the finite-difference step of the Jacobian crosses μ_K ≤ μ_S.

def test_standard_error_next_to_the_kinetic_static_constraint():
    base = paper(12.0)                                    # P: μ_S = 0.3 (Table II), μ_K fitted
    data = noisy(record(with_parameters(base, {"joints.P.kinetic": 0.29999}), times(12.0)), seed=0)
    f = cranepy.fit(base, data, {"joints.P.kinetic": FRICTION_BOUNDS})
    # A little further from the constraint (truth 0.2999) the same fit gives 1.8e-5.
    assert f.std_errors["joints.P.kinetic"] > 1e-6


# Known limitation: a parameter that acts through a threshold (P's static coefficient in the
# paper's cycle: it only decides whether P stays stuck at its reversal at 21.24 s).

def test_standard_error_of_a_threshold_parameter():
    truth = {"joints.omega.static": 0.21, "joints.omega.kinetic": 0.095, "joints.P.static": 0.29,
             "joints.P.kinetic": 0.21}
    base = with_parameters(paper(30.0), {**truth, "joints.P.static": 0.3})
    data = noisy(record(with_parameters(base, truth), times(30.0)), seed=5)
    f = cranepy.fit(base, data, {"joints.P.static": FRICTION_BOUNDS})

    def chi2(value: float) -> float:
        r = record(with_parameters(base, {"joints.P.static": value}), data["t"].to_numpy())
        return sum(float(((r[c] - data[c]).to_numpy() ** 2).sum()) for c in ("theta1", "theta2")) / SIGMA**2

    est, se = f.values["joints.P.static"], f.std_errors["joints.P.static"]
    # The truth fits the data as well as the estimate (well within Δχ² = 9, "3 σ")...
    assert chi2(0.29) - chi2(est) < 9.0
    # ... so it should be within 3 standard errors, or the parameter flagged as not determined.
    assert abs(est - 0.29) <= 3 * se or f.unidentifiable, (est, se)


# Found in review: columns by name when a parameter switches a source on, probes at a bound.

def test_a_parameter_that_switches_damping_on_reads_the_right_column():
    """Started at damping 0 (no damping source, no M_d1 column), the variants have the
    damper's columns before the wind's: the fit must compare the data with F_aero1_x all the
    same."""
    windy = pendulum(damping=0.0).replace(wind=cranepy.Wind(x=8.0), t_end=4.0)
    truth = with_parameters(windy, {"joints.omega.damping": 10.0})
    data = record(truth, times(4.0), cols=("F_aero1_x",))
    f = cranepy.fit(windy, data, {"joints.omega.damping": (0.0, 50.0)})
    assert f.values["joints.omega.damping"] == pytest.approx(10.0, rel=1e-6)


def test_an_estimate_next_to_its_bound_is_not_flagged():
    truth = with_parameters(pendulum(), {"joints.omega.damping": 50.0})
    data = noisy(record(truth, times(8.0), cols=("theta1",)), seed=3)
    free = cranepy.fit(pendulum(), data, {"joints.omega.damping": (0.0, 100.0)})
    se = free.std_errors["joints.omega.damping"]
    near = cranepy.fit(pendulum(), data, {"joints.omega.damping": (free.values["joints.omega.damping"] - se, 100.0)})
    assert not free.unidentifiable and not near.unidentifiable


# 7. Records whose friction is 10–40 % away from Table II, fitted with bounds alone: the default
# (a global Sobol search, then local fits) finds the basin; a fit left in a local minimum says so.

TABLE_II = {"joints.omega.static": 0.2, "joints.omega.kinetic": 0.1, "joints.P.static": 0.3, "joints.P.kinetic": 0.2}
#: Truths of the 30 s cycle from which the local fit from Table II alone (search=0) stops in a
#: local minimum (residuals 10–100 times the noise), each with the seed of its noise.
FAR_TRUTHS = [
    ((0.25, 0.12, 0.35, 0.17), 200),     # +25 %, +20 %, +17 %, −15 %: the issue's record
    ((0.27, 0.07, 0.25, 0.16), 1),       # +35 %, −30 %, −17 %, −20 %
    ((0.22, 0.14, 0.42, 0.25), 2),       # +10 %, +40 %, +40 %, +25 %
    ((0.18, 0.12, 0.24, 0.14), 3),       # −10 %, +20 %, −20 %, −30 %
]


def far_record(values: tuple[float, ...], seed: int) -> tuple[cranepy.Scenario, dict[str, float], pl.DataFrame]:
    base = paper(30.0)
    truth = dict(zip(TABLE_II, values))
    return base, truth, noisy(record(with_parameters(base, truth), times(30.0)), seed)


def assert_found(f: cranepy.FitResult, truth: dict[str, float]) -> None:
    """The fit reached the noise, and the parameters it determines are the truth's."""
    assert f.converged
    for c, rms in f.residual_rms.items():                 # the residual is the noise
        assert rms == pytest.approx(SIGMA, rel=0.05), c
        assert abs(f.autocorrelation[c]) < 0.1 and f.noise[c] == pytest.approx(SIGMA, rel=0.05), c
    flagged = {p for u in f.unidentifiable for p in u}
    for p, v in truth.items():
        # Determined: within 3 % (the kinetic coefficients always are, to 0.1 %); undetermined
        # (P's static coefficient, which only decides a stick or two): flagged.
        assert p in flagged or f.values[p] == pytest.approx(v, rel=0.03), (p, f.values[p], v)
    for p in ("joints.omega.kinetic", "joints.P.kinetic"):
        assert f.values[p] == pytest.approx(truth[p], rel=1e-3), p
    assert f.values["joints.omega.static"] == pytest.approx(truth["joints.omega.static"], rel=0.03)


@pytest.mark.parametrize(("values", "seed"), FAR_TRUTHS[1:])   # (the first: in the test below)
def test_bounds_alone_find_the_basin(values, seed):
    base, truth, data = far_record(values, seed)
    for p, v in truth.items():                            # 10–40 % away from the first guess
        assert 0.09 <= abs(v / TABLE_II[p] - 1) <= 0.41, p
    with warnings.catch_warnings():
        warnings.simplefilter("error", cranepy.LocalMinimumWarning)
        warnings.simplefilter("ignore", CorrelationWarning)
        f = cranepy.fit(base, data, {p: FRICTION_BOUNDS for p in truth})
    assert f.searched == 4 * SEARCH_PER_PARAMETER
    assert_found(f, truth)


@pytest.fixture(scope="module")
def issue_record():
    """The issue's record (FAR_TRUTHS[0]; the example's case 5): the local fit alone from
    Table II, with its warnings, and the default fit."""
    base, truth, data = far_record(*FAR_TRUTHS[0])
    bounds = {p: FRICTION_BOUNDS for p in truth}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        local = cranepy.fit(base, data, bounds, search=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", cranepy.LocalMinimumWarning)
        warnings.simplefilter("ignore", CorrelationWarning)
        default = cranepy.fit(base, data, bounds)
    return {"base": base, "truth": truth, "data": data, "local": local, "warnings": caught, "default": default}


def _reference_least_squares(base, data, truth, x0, **kw):
    """SciPy's least_squares on the same residual, written here from cranepy.simulate alone:
    the parameters scaled to [0, 1] by the bounds, forward differences of 1e-4 (the fit's step;
    SciPy's default √ε is far below the stick–slip landscape's kinks)."""
    from scipy.optimize import least_squares

    lo, hi = FRICTION_BOUNDS
    sc = base.replace(output_times=tuple(data["t"].to_list()))
    measured = np.concatenate([data[c].to_numpy() for c in ("theta1", "theta2")])

    def residual(x):
        values = dict(zip(truth, lo + np.clip(x, 0.0, 1.0) * (hi - lo)))
        try:
            table = cranepy.simulate(with_parameters(sc, values)).table
        except ScenarioError:                              # μ_K > μ_S: far off, step back
            return np.full(measured.size, 1.0)
        return np.concatenate([table[c].to_numpy() for c in ("theta1", "theta2")]) - measured

    return least_squares(residual, (np.asarray(x0) - lo) / (hi - lo), bounds=(0.0, 1.0), method="trf",
                         diff_step=1e-4, x_scale=1.0, **kw)


def test_a_local_minimum_is_reported_not_called_success(issue_record):
    # The local fit alone from Table II (search=0): a local minimum, and it says so.
    base, truth, data, f = (issue_record[k] for k in ("base", "truth", "data", "local"))
    ours = [w for w in issue_record["warnings"] if w.category is cranepy.LocalMinimumWarning]
    assert len(ours) == 1
    assert re.search(r"local minimum.*search=0.*theta1: rms .*theta2: rms .*search=\d+", str(ours[0].message))
    assert not issubclass(cranepy.LocalMinimumWarning, CorrelationWarning)
    assert issubclass(cranepy.LocalMinimumWarning, cranepy.CraneWarning)
    assert not f.converged and f.searched == 0 and f.local_fits == 1
    assert all(rms > 10 * SIGMA for rms in f.residual_rms.values())
    assert all(rho > 0.9 for rho in f.autocorrelation.values())
    # The noise level the residual's differences show is still about the noise: the misfit is
    # smooth from one sample to the next.
    assert all(n == pytest.approx(SIGMA, rel=0.6) for n in f.noise.values())
    # The default, from the same bounds, finds the basin.
    assert_found(issue_record["default"], truth)
    # The independent reference: SciPy's least_squares from the same start stops in a local
    # minimum as well (the basin is the landscape's, not an artefact of cranepy.fit) ...
    ref = _reference_least_squares(base, data, truth, list(TABLE_II.values()), max_nfev=40)
    assert ref.status > 0, ref.message                             # (it converged, to its tolerances)
    assert math.sqrt(2 * ref.cost / data.height / 2) > 10 * SIGMA
    # ... and from the default fit's estimate finds nothing better: it is the minimum.
    good = issue_record["default"]
    best = _reference_least_squares(base, data, truth, list(good.values.values()), max_nfev=15)
    ours_ssr = sum(float(((good.result.table[c] - data[c]).to_numpy() ** 2).sum()) for c in ("theta1", "theta2"))
    assert 2 * best.cost >= ours_ssr - 1.0 * SIGMA**2              # Δχ² < 1


def test_search_is_validated(small_fit):
    for bad in (-1, 2.5, True, "64"):
        with pytest.raises(ScenarioError, match="search") as e:
            cranepy.fit(small_fit["base"], small_fit["data"], small_fit["bounds"], search=bad)
        assert e.value.field == "search"


# 8. docs/identify_friction.md quotes the run of examples/identify_friction.py that wrote
# docs/identify_friction.json (`--out docs`), and the fits of its §1, §4 and §5 give those
# numbers in this state of the code.

DOCS = ROOT / "docs"


def _minus(text: str) -> str:
    return text.replace("-", "−")


def _pow(x: float, digits: int = 2) -> str:
    """2.4·10⁻⁵ as the page writes it."""
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    sup = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
    return f"{mantissa}·10{str(int(exponent)).translate(sup)}"


@pytest.fixture(scope="module")
def page():
    numbers = json.loads((DOCS / "identify_friction.json").read_text(encoding="utf-8"))
    text = " ".join((DOCS / "identify_friction.md").read_text(encoding="utf-8").split())
    return numbers, text


def test_the_identify_friction_page_quotes_its_run(page):
    n, text = page
    missing = [q for q in _quotes(n) if q not in text]
    assert not missing, missing


def _quotes(n: dict) -> list[str]:
    c1, c2, c4, c5l, c5 = n["case1"], n["case2"], n["case4"], n["case5_local"], n["case5"]
    sym = {"joints.omega.static": "μ_S,Ω", "joints.omega.kinetic": "μ_K,Ω", "joints.P.static": "μ_S,P",
           "joints.P.kinetic": "μ_K,P"}
    q = [f"took {n['seconds']:.0f} s in all", f"record took {n['simulation_ms']:.1f} ms here"]
    # 1.
    assert c1["converged"] and c1["unidentifiable"] == [["joints.P.static"]]
    for p, v in c1["values"].items():
        se, z = c1["std_errors"][p], (v - c1["truth"][p]) / c1["std_errors"][p]
        se_text = f"{se:.2g}" if se >= 1e-3 else _pow(se)
        q.append(f"`{p}` | {v:.6g} ± {se_text}")
        q.append(_minus(f"| {c1['truth'][p]:g} | {z:+.2f} |"))
    q += [f"the rms is {c1['residual_rms']['theta1'] / 1e-4:.3f}·10⁻⁴ rad (θ₁) and "
          f"{c1['residual_rms']['theta2'] / 1e-4:.3f}·10⁻⁴ rad (θ₂)",
          _minus(f"autocorrelation {c1['autocorrelation']['theta1']:+.3f} and {c1['autocorrelation']['theta2']:+.3f}"),
          f"{c1['simulations']} simulations: {c1['searched']} of the search, then {c1['local_fits']} local fits "
          f"({c1['evaluations']} residual evaluations, {c1['jacobians']} Jacobians",
          f"in {c1['seconds']:.2f} s of wall time, {1e3 * c1['seconds'] / c1['simulations']:.1f} ms per simulation"]
    corr = c1["correlation"]
    q += [_minus(f"{corr['joints.P.kinetic']['joints.omega.static']:+.2f} with μ_S,Ω, "
                 f"{corr['joints.P.kinetic']['joints.omega.kinetic']:+.2f} with μ_K,Ω"),
          _minus(f"μ_S,Ω with μ_K,Ω ({corr['joints.omega.static']['joints.omega.kinetic']:+.2f})"),
          f"(|r| ≤ {max(abs(corr['joints.P.static'][p]) for p in sym if p != 'joints.P.static'):.3f})"]
    # 2.
    stick = next(t for k, t in c2["events"][f"{c1['values']['joints.P.static']:.5g}"] if k == "stick")
    q += [f"{c2['points']} points", f"Δχ² ≤ 1 from {c2['from']:.3f} to {c2['free_to']:.4f}",
          f"Below {c2['cliff']:.4f} it never exceeds {c2['below_cliff_max']:.2f}",
          f"At the truth, 0.29, it is {c2['at_truth']:.2f}", f"At {c2['cliff']:.4f} Δχ² is {c2['at_cliff']:.0f}",
          f"μ_S,P ≥ {c2['threshold']:.5f}", f"reversal at {c2['stuck']:.3f} s", f"sticks at {stick:.2f} s",
          f"< {math.ceil(c2['threshold'] * 1000) / 1000:.3f}"]
    # 3.
    draws = n["draws"]
    assert len(draws) == 10 and all(d["converged"] for d in draws)
    flag = [k for k, d in enumerate(draws) if ["joints.P.static"] in d["unidentifiable"]]
    assert all(d["unidentifiable"] in ([], [["joints.P.static"]]) for d in draws)
    words = {9: "Nine", 10: "Every one"}
    q.append(f"{words[len(flag)]} of the ten flag μ_S,P, and only μ_S,P")
    for k in sorted(set(range(10)) - set(flag)):
        d = draws[k]
        z = (d["values"]["joints.P.static"] - 0.29) / d["std_errors"]["joints.P.static"]
        se = d["std_errors"]["joints.P.static"]
        q.append(f"seed {k} does not flag it, but gives it a standard error of {se:.2g}")
        q.append(f"the truth {z:.1f} SE away")
    infinite = [k for k, d in enumerate(draws) if math.isinf(d["std_errors"]["joints.P.static"])]
    q.append(f"(seeds {', '.join(map(str, infinite))})")
    finite = [d["std_errors"]["joints.P.static"] for k, d in enumerate(draws) if k in flag and k not in infinite]
    q.append(f"from {min(finite):.2g} to {max(finite):.2g}")
    for p in sym:
        within = sum(abs(d["values"][p] - d["truth"][p]) <= 3 * d["std_errors"][p] for d in draws)
        vals = [d["values"][p] for d in draws]
        q.append(f"{within}/10 | {min(vals):.5f} … {max(vals):.5f}")
    sims = [d["simulations"] for d in draws]
    secs = [d["seconds"] for d in draws]
    q += [f"{min(sims)}–{max(sims)} simulations (median {statistics.median(sims):g})",
          f"the median is {statistics.median(secs):.2f} s (at most {max(secs):.2f} s",
          f"{1e3 * sum(secs) / sum(sims):.1f} ms per simulation"]
    # 4.
    v, se = c4["values"]["bodies[2].density"], c4["std_errors"]["bodies[2].density"]
    assert c4["converged"] and not c4["unidentifiable"]
    q += [f"{v:.6g} ± {se:.2g} kg/m³ ({(v - 950) / se:+.2f} SE)", f"{v * 0.72:.2f} ± {se * 0.72:.2g} kg",
          "rms residual {:.3f}·10⁻⁴ / {:.3f}·10⁻⁴".format(*(x / 1e-4 for x in c4["residual_rms"].values())),
          f"{c4['simulations']} simulations ({c4['searched']} of the search, one local fit) in {c4['seconds']:.1f} s"]
    # 5.
    assert not c5l["converged"] and c5["converged"] and c5l["searched"] == 0
    rms = list(c5l["residual_rms"].values())
    q += ["(" + ", ".join(f"{x:.3f}" for x in c5l["values"].values()) + ")",
          f"rms residuals of {_pow(rms[0])} and {_pow(rms[1])} rad: {rms[0] / 1e-4:.0f}–{rms[1] / 1e-4:.0f} times",
          "autocorrelation {:.3f} and {:.3f}".format(*c5l["autocorrelation"].values()),
          f"{c5l['simulations']} simulations in {c5l['seconds']:.1f} s",
          f"({c5['searched']} points) and one local fit", f"{c5['simulations']} simulations in {c5['seconds']:.1f} s",
          "({:.3f}·10⁻⁴ and {:.3f}·10⁻⁴ rad, white)".format(*(x / 1e-4 for x in c5["residual_rms"].values())),
          f"χ²(truth) − χ²(estimate) = {c5['chi2_truth_minus_estimate']:+.2f}",
          ", ".join(f"{sym[p]} {v:.6g}" for p, v in c5["values"].items()),
          "the fit flags all four"]
    assert sorted(u[0] for u in c5["unidentifiable"]) == sorted(sym)
    return q


def test_the_identify_friction_numbers_are_this_codes(page, issue_record):
    """§1, §4 and §5 fitted again: the page's (deterministic) numbers, not a stale run's."""
    n, _ = page
    spec = importlib.util.spec_from_file_location("identify_friction", ROOT / "examples" / "identify_friction.py")
    assert spec is not None and spec.loader is not None
    ex = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ex)
    base = cranepy.Scenario.paper(**ex.FAST)
    truth_sc = with_parameters(base, ex.TRUTH)
    data, _ = ex.measure(truth_sc, seed=0)
    c1, _ = ex.fit(base, data, {p: ex.BOUNDS for p in ex.TRUTH})
    dens_data, _ = ex.measure(with_parameters(truth_sc, {"bodies[2].density": ex.DENSITY_TRUTH}), seed=100)
    c4, _ = ex.fit(truth_sc, dens_data, {"bodies[2].density": ex.DENSITY_BOUNDS})
    # §5 is the issue's record of section 7, fitted there.
    assert dict(zip(TABLE_II, FAR_TRUTHS[0][0])) == ex.FAR_TRUTH and FAR_TRUTHS[0][1] == 200
    for key, f in (("case1", c1), ("case4", c4), ("case5_local", issue_record["local"]),
                   ("case5", issue_record["default"])):
        quoted = n[key]
        for count in ("simulations", "searched", "local_fits", "evaluations", "jacobians", "converged"):
            assert getattr(f, count) == quoted[count], (key, count)
        assert f.values == pytest.approx(quoted["values"], rel=1e-6), key
        assert f.residual_rms == pytest.approx(quoted["residual_rms"], rel=1e-6), key
        assert [list(u) for u in f.unidentifiable] == quoted["unidentifiable"], key


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_bad_workers_are_refused_naming_the_field(workers):
    """As sweep's: before any simulation, a ScenarioError naming `workers` (a negative number
    once reached the engine as a raw OverflowError)."""
    data = pl.DataFrame({"t": [0.0, 0.1], "theta1": [0.0, 0.0]})
    with pytest.raises(cranepy.ScenarioError, match="workers") as e:
        cranepy.fit(cranepy.Scenario.paper(t_end=0.1), data, {"joints.P.kinetic": (0.1, 0.3)}, workers=workers)
    assert e.value.field == "workers"
