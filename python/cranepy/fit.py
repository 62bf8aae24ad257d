"""Fitting a scenario to measurements: friction coefficients, brake moments, damping, the log's
mass — whatever a dotted path names — from logged joint angles (or any output column).

>>> fitted = cranepy.fit(cranepy.Scenario.paper(), "record.csv",
...                      {"joints.omega.static": (0.05, 0.6), "joints.P.static": (0.05, 0.6)})
>>> fitted.values, fitted.std_errors, fitted.converged

The engine reports at the data's own times (``Scenario.output_times``: the dense output at each,
no interpolation in Python). First a global search: a scrambled Sobol sequence over the bounds
(``scipy.stats.qmc``), :data:`SEARCH_PER_PARAMETER` points per parameter by default, simulated
in parallel in the engine (the sweep machinery, the GIL released). Then least squares by
SciPy's bounded trust-region reflective method (``scipy.optimize.least_squares``,
``method="trf"``) from the best point, on the parameters scaled to [0, 1] by their bounds; the
Jacobian by forward differences, its columns simulated in parallel in the engine. A local fit
whose residual is not white (the measurement noise) stopped in a local minimum: the next best
distinct point of the search is tried, and a continuation from the first half of the record
(at most :data:`LOCAL_FITS` local fits); a fit that still does not reach the noise says so
(``FitResult.converged``, :class:`LocalMinimumWarning`).
Standard errors from the Jacobian at the optimum and the residual variance,
``cov = s²·(JᵀJ)⁻¹`` with ``s² = Σr²/(m − n)``: they assume independent errors of equal
variance after weighting (weights scale columns: ``1/σ_c`` for columns of different noise).
"""

from __future__ import annotations

import math
import numbers
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from . import _engine
from .exceptions import CorrelationWarning, LocalMinimumWarning, ScenarioError
from .results import Result, _to_result, columns
from .scenario import Scenario
from .sweep import _tokens, check_workers, parameter, with_parameters

#: The largest |correlation| between two estimates that the data still separate.
CORRELATION_LIMIT = 0.99
#: Forward-difference step in the scaled parameters (bounds span [0, 1]).
DIFFERENCE_STEP = 1e-4
#: Forward and backward differences at the optimum that differ by more than this fraction of
#: their size mark a kink: the estimate is not determined there.
KINK_LIMIT = 0.25
#: Growth of the sum of squares (in units of s²) 3 standard errors from the estimate below which
#: the linearised standard error is not trusted (a linear model gives 9).
FLAT_LIMIT = 2.25
#: A standard error this many times over the bounds' width (±2 SE spanning them): the data
#: hardly narrow the bounds, the parameter is flagged (its standard error is kept; beyond the
#: width itself it is inf).
VAGUE_LIMIT = 4.0
#: Largest first step of the optimizer, as a fraction of each parameter's range.
FIRST_STEP = 0.02
#: Residual of a simulation that failed: large, so the optimizer steps back.
FAILED_RESIDUAL = 1e6
#: Points of the default global search per fitted parameter (``search=None``): 128 for four
#: friction coefficients. Stick–slip makes the least-squares landscape of friction rough, with
#: basins a few per cent of the range wide; on the paper's 30 s cycle 32 points per parameter,
#: with the local fits from the best of them, find the basin of truths 10–40 % away from
#: Table II (tests/test_fit.py), for about the cost of one local fit.
SEARCH_PER_PARAMETER = 32
#: Most local fits of one call: from the best point of the search and, while the fit has not
#: converged, from the next best points at least :data:`DISTINCT_START` away from those tried.
LOCAL_FITS = 4
#: Which of the local fits (from 0) is the continuation from the first half of the record.
CONTINUATION_AT = 2
#: Two starts (or a start and a local fit's end) closer than this in every scaled parameter
#: (bounds span [0, 1]) are taken to lie in one basin.
DISTINCT_START = 0.1
#: Lag-1 autocorrelation of a column's residual above which it is not the (white) measurement
#: noise: a smooth misfit of about 0.65 times the noise's rms beside it (ρ₁ ≈ s²/(s² + σ²)),
#: an rms residual about 1.2 times the noise level the residual's sample-to-sample differences
#: show. (White noise: ρ₁ ≈ 0 ± 1/√m, which the limit exceeds by 16 standard deviations at
#: m = 3000 samples; for short columns the limit is at least 4/√m.)
WHITENESS_LIMIT = 0.3
#: A residual rms below this many local error tolerances of the step control
#: (``rtol·max|measured| + atol``) is the integration's own error, not a misfit: noise-free
#: data fitted to the last digits, whose residual is smooth but says nothing of a local minimum.
NUMERICAL_FLOOR = 1e3


@dataclass(frozen=True)
class FitResult:
    """What :func:`fit` found. SI units, as the scenario's fields."""

    #: The fitted values, by parameter path.
    values: dict[str, float]
    #: Standard errors of the values (inf where the data do not determine a parameter).
    std_errors: dict[str, float]
    #: Correlation of the estimates: a column ``parameter`` and one column per parameter.
    correlation: pl.DataFrame
    #: Root-mean-square of the (unweighted) residual, measured − simulated, per fitted column.
    residual_rms: dict[str, float]
    #: The base scenario with the fitted values.
    scenario: Scenario
    #: The fitted scenario simulated at the data's times.
    result: Result
    #: The measurements that were fitted (``t`` and the fitted columns).
    data: pl.DataFrame
    #: The initial guess (the base scenario's values).
    initial: dict[str, float]
    #: The bounds, by parameter path.
    bounds: dict[str, tuple[float, float]]
    #: Simulations run, evaluations of the residual and of the Jacobian, wall time [s].
    simulations: int = 0
    evaluations: int = 0
    jacobians: int = 0
    seconds: float = 0.0
    #: Whether the optimizer met its tolerance, and its message.
    success: bool = True
    message: str = ""
    #: Parameter pairs (or single parameters) the data cannot separate.
    unidentifiable: list[tuple[str, ...]] = field(default_factory=list)
    #: Whether the fit reached the measurement noise: every fitted column's residual is white
    #: (lag-1 autocorrelation ≤ :data:`WHITENESS_LIMIT`) or at the integration's own error.
    #: False: a local minimum, not the best fit (:class:`LocalMinimumWarning` says what to try).
    converged: bool = True
    #: Per fitted column, the lag-1 autocorrelation of the residual (≈ 0 for white noise, → 1
    #: for a smooth misfit).
    autocorrelation: dict[str, float] = field(default_factory=dict)
    #: Per fitted column, the noise level the residual's sample-to-sample differences show,
    #: √(Σ(Δr)²/(2(m − 1))) [the column's unit]: the measurement noise, whatever the misfit
    #: (a smooth misfit hardly changes from one sample to the next); ``residual_rms`` far above
    #: it means a systematic misfit.
    noise: dict[str, float] = field(default_factory=dict)
    #: Points of the global search simulated (0: none), and local fits run.
    searched: int = 0
    local_fits: int = 1

    def table(self) -> pl.DataFrame:
        """The parameters: path, value, standard error, initial guess, bounds."""
        paths = list(self.values)
        return pl.DataFrame({
            "parameter": paths,
            "value": [self.values[p] for p in paths],
            "std_error": [self.std_errors[p] for p in paths],
            "initial": [self.initial[p] for p in paths],
            "lower": [self.bounds[p][0] for p in paths],
            "upper": [self.bounds[p][1] for p in paths],
        })

    def plot(self, out: str | Path | None = None) -> Any:
        """Measured against fitted, and the residuals, per fitted column: PNG files in the folder
        ``out`` (returns their paths) or, without a folder, the figures by name."""
        import matplotlib.pyplot as plt

        from ._io import write_atomic
        from ._style import STYLE

        figures = {}
        t = self.data["t"].to_numpy()
        with plt.rc_context(STYLE):
            for name in self.residual_rms:
                fig, (ax, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 5.5), height_ratios=(2, 1),
                                              layout="constrained")
                measured = self.data[name].to_numpy()
                fitted = self.result.table[name].to_numpy()
                # The fitted line below, the measured points on top of it (dark, small, half
                # transparent): where the fit misses, the points stand off the line.
                ax.plot(t, fitted, "-", lw=2.0, color="C0", alpha=0.55, zorder=2, label="fitted")
                ax.plot(t, measured, ".", ms=2.5, mew=0, color="k", alpha=0.6, zorder=3, label="measured")
                unit = _unit(self.scenario, name)
                ax.set_ylabel(f"{name} [{unit}]")
                state = "" if self.converged else "\nNOT converged: a local minimum (see the LocalMinimumWarning)"
                ax.set_title(f"Fit of {name}: rms residual {self.residual_rms[name]:.3g} {unit}{state}")
                ax.legend(markerscale=4)
                ax2.plot(t, measured - fitted, ".", ms=2.5, mew=0, color="C1")
                ax2.axhline(0.0, color="0.3", lw=0.8)
                ax2.set_ylabel(f"measured − fitted\n[{unit}]")
                ax2.set_xlabel("time t [s]")
                figures[f"fit_{name}"] = fig
        if out is None:
            return figures
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        paths = []
        for name, fig in figures.items():
            def save(tmp: Path, fig: Any = fig) -> None:
                fig.savefig(tmp, format="png")

            paths.append(write_atomic(folder / f"{name}.png", save))
            plt.close(fig)
        return paths


def _unit(sc: Scenario, name: str) -> str:
    cols = columns(sc)
    return str(cols.filter(pl.col("name") == name)["unit"][0])


def read_data(data: pl.DataFrame | str | Path) -> pl.DataFrame:
    """Measurements as a frame: a polars DataFrame as it is, or a CSV or Parquet file."""
    if isinstance(data, pl.DataFrame):
        return data
    path = Path(data)
    if not path.exists():
        raise ScenarioError(f"data: {path} does not exist", field="data")
    if path.suffix.lower() == ".parquet":
        return pl.read_parquet(path)
    if path.suffix.lower() in (".csv", ".txt"):
        return pl.read_csv(path)
    raise ScenarioError(f"data: {path}: a .csv or .parquet file expected", field="data")


def fit(base: Scenario, data: pl.DataFrame | str | Path, params: Mapping[str, tuple[float, float]],
        columns: Sequence[str] | None = None, weights: Mapping[str, float] | None = None,
        workers: int | None = None, search: int | None = None, seed: int = 0, **options: Any) -> FitResult:
    """Fit the parameters ``params`` of ``base`` to the measurements ``data``.

    - ``base``: the scenario; its values at the parameter paths are the initial guess (one of
      the starts the search compares).
    - ``data``: a polars DataFrame, or a CSV or Parquet file, with a column ``t`` [s] (any
      increasing times, not necessarily regular) and measured columns named like the output
      columns (``theta1``, ``theta2``, any subset); missing values (null or NaN) are skipped.
    - ``params``: ``{path: (lower, upper)}``, dotted paths as for :func:`cranepy.sweep`
      (``"joints.P.static": (0.05, 0.6)``, ``"bodies[2].density": (500, 1200)``).
    - ``columns``: which measured columns to fit (default: all that are output columns).
    - ``weights``: per column, multiplying its residuals (default 1; e.g. ``1/σ``).
    - ``workers``: engine threads for the search's and the Jacobian's simulations (default: all
      cores).
    - ``search``: before the local fit, simulate this many points spread over the bounds (a
      scrambled Sobol sequence, ``seed``; points the scenario does not allow, a kinetic
      coefficient above the static one, are skipped for the next ones), in parallel, and start
      from the best of them and the initial guess. Stick–slip makes the least-squares
      landscape of friction parameters rough, with local minima next to the truth's basin.
      Default (None): :data:`SEARCH_PER_PARAMETER` points per parameter (128 for four, about
      the cost of one local fit); ``search=0``: no search, one local fit from the initial guess.
    - ``options``: passed to ``scipy.optimize.least_squares`` (``xtol``, ``ftol``, ``gtol``,
      ``max_nfev``, ``verbose``); defaults ``xtol=ftol=gtol=1e-12``, ``max_nfev=100``.

    A local fit whose residual is not white (not the measurement noise) is followed by one from
    the next best distinct point of the search (or a continuation from the first half of the
    record), up to :data:`LOCAL_FITS`; the best is returned.
    If even that does not reach the noise, ``FitResult.converged`` is False and
    :class:`LocalMinimumWarning` names the columns and what to try. :class:`CorrelationWarning`
    names the parameters the data cannot determine or separate (a property of the record).

    A drive known only from a log (a measured φ(t)) enters as a :class:`cranepy.Tabulated`
    rate profile of the scenario (the log's rate, e.g. differentiated and smoothed), before
    fitting.
    """
    from scipy.optimize import least_squares

    started = time.perf_counter()
    check_workers("fit", workers)
    frame = read_data(data)
    if "t" not in frame.columns:
        raise ScenarioError(f"data: a column 't' [s] expected; columns: {', '.join(frame.columns)}", field="data")
    outputs = set(_engine_columns(base))
    chosen = list(columns) if columns is not None else [c for c in frame.columns if c != "t" and c in outputs]
    for c in chosen:
        if c not in frame.columns:
            raise ScenarioError(f"columns: {c!r} is not in the data (columns: {', '.join(frame.columns)})",
                                field="columns")
        if c not in outputs or c == "t":
            raise ScenarioError(f"columns: {c!r} is not an output column of the scenario "
                                "(cranepy.columns(scenario) lists them)", field="columns")
    if not chosen:
        raise ScenarioError("data: no measured column is an output column of the scenario (e.g. theta1, theta2)",
                            field="data")
    weights = dict(weights or {})
    for c, w in weights.items():
        if c not in chosen:
            raise ScenarioError(f"weights: {c!r} is not a fitted column ({', '.join(chosen)})", field="weights")
        if not (isinstance(w, (int, float)) and math.isfinite(w) and w > 0):
            raise ScenarioError(f"weights[{c!r}] = {w!r}: a finite number > 0 expected (e.g. 1/σ)",
                                field="weights", value=w)
    frame = frame.select(["t", *chosen]).sort("t")
    t = frame["t"].cast(pl.Float64).to_numpy()
    if len(t) == 0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0) or t[0] < 0:
        raise ScenarioError("data.t: finite, increasing times ≥ 0 expected", field="data")
    measured = np.stack([frame[c].cast(pl.Float64).fill_null(np.nan).to_numpy() for c in chosen])
    mask = np.isfinite(measured)
    scale = np.array([float(weights.get(c, 1.0)) for c in chosen])[:, None]

    paths = list(params)
    if not paths:
        raise ScenarioError("params: at least one {path: (lower, upper)} expected", field="params")
    lo = np.empty(len(paths))
    hi = np.empty(len(paths))
    x0 = np.empty(len(paths))
    initial: dict[str, float] = {}
    for i, p in enumerate(paths):
        _tokens(p)
        bounds = params[p]
        if not (isinstance(bounds, Sequence) and len(bounds) == 2):
            raise ScenarioError(f"params[{p!r}] = {bounds!r}: (lower, upper) expected", field=p)
        lo[i], hi[i] = float(bounds[0]), float(bounds[1])
        if not (math.isfinite(lo[i]) and math.isfinite(hi[i]) and lo[i] < hi[i]):
            raise ScenarioError(f"params[{p!r}] = {bounds!r}: finite bounds with lower < upper expected", field=p)
        raw_value = parameter(base, p)
        if isinstance(raw_value, bool) or not isinstance(raw_value, (int, float)):
            raise ScenarioError(f"{p} = {raw_value!r}: a number to fit expected there (give the base scenario a "
                                "value at this path)", field=p, value=raw_value)
        value = float(raw_value)
        initial[p] = value
        if not lo[i] <= value <= hi[i]:
            raise ScenarioError(f"{p} = {value}: the initial guess (the base scenario's value) must lie within "
                                f"the bounds [{lo[i]}, {hi[i]}]", field=p, value=value)
        x0[i] = (value - lo[i]) / (hi[i] - lo[i])
    if search is not None and (isinstance(search, bool) or not isinstance(search, numbers.Integral) or search < 0):
        raise ScenarioError(f"search = {search!r}: a whole number of points ≥ 0 expected (0: no search; default "
                            f"None: {SEARCH_PER_PARAMETER} per parameter)", field="search", value=search)
    n_search = SEARCH_PER_PARAMETER * len(paths) if search is None else int(search)
    output_times = tuple(float(x) for x in t)
    run = base.replace(output_times=output_times, t_end=max(float(t[-1]), 0.0) or base.output_step)
    counts = {"simulations": 0, "evaluations": 0, "jacobians": 0}
    failed = np.full(int(mask.sum()), FAILED_RESIDUAL)

    def values_of(x: np.ndarray) -> dict[str, float]:
        return {p: float(lo[i] + np.clip(x[i], 0.0, 1.0) * (hi[i] - lo[i])) for i, p in enumerate(paths)}

    def engine_json(x: np.ndarray, rows: int) -> str | None:
        """The run at the point x over the first ``rows`` samples, or None where the scenario is
        invalid there (a kinetic coefficient above the static one)."""
        try:
            sc = with_parameters(run, values_of(x))
            if rows < len(t):
                sc = sc.replace(output_times=output_times[:rows], t_end=float(t[rows - 1]) or base.output_step)
            return sc.to_engine_json()
        except ScenarioError:
            return None

    def residuals(xs: list[np.ndarray], rows: int, jsons: list[str | None] | None = None) -> list[np.ndarray | None]:
        """The weighted residuals of the first ``rows`` samples at each point; None where the
        scenario is invalid there or its run fails. The valid points are simulated in one
        parallel batch of the engine."""
        if jsons is None:
            jsons = [engine_json(x, rows) for x in xs]
        valid = [j for j in jsons if j is not None]
        raw = iter(_engine.sweep(valid, workers, True) if valid else [])
        counts["simulations"] += len(valid)
        out: list[np.ndarray | None] = []
        for j in jsons:
            d = next(raw).get("data") if j is not None else None
            if d is None or d["rows"] != rows:
                out.append(None)
                continue
            # By name in each run's own columns: a variant that switches a damper or a brake on or
            # off has columns the base has not.
            cap, names = d["capacity"], list(d["names"])
            sim = np.stack([d["data"][k * cap:k * cap + rows] for k in (names.index(c) for c in chosen)])
            out.append(((sim - measured[:, :rows]) * scale)[mask[:, :rows]])
        return out

    cache: dict[tuple[int, bytes], np.ndarray] = {}

    def fun(x: np.ndarray, rows: int = len(t)) -> np.ndarray:
        counts["evaluations"] += 1
        key = (rows, x.tobytes())
        if key not in cache:
            cache.clear()
            r = residuals([x], rows)[0]
            cache[key] = failed[:int(mask[:, :rows].sum())] if r is None else r
        return cache[key]

    def one_sided(x: np.ndarray, sign: float, rows: int = len(t)) -> np.ndarray:
        """Differences of one side (``sign``), each column from the other side where a bound or
        an invalid scenario (μ_K > μ_S next to μ_K = μ_S) is in the way."""
        f0 = fun(x, rows)
        h = np.array([sign * DIFFERENCE_STEP if 0.0 <= x[i] + sign * DIFFERENCE_STEP <= 1.0
                      else -sign * DIFFERENCE_STEP for i in range(len(x))])
        points = [x + h[i] * np.eye(len(x))[i] for i in range(len(x))]
        cols = residuals(points, rows)
        retry = [i for i, c in enumerate(cols) if c is None]
        if retry:
            h[retry] = -h[retry]
            for i, c in zip(retry, residuals([x + h[i] * np.eye(len(x))[i] for i in retry], rows)):
                cols[i] = c
        return np.stack([(failed[:len(f0)] if c is None else c) - f0 for c in cols], axis=1) / h[None, :]

    # Per column, the residual's own samples (for the whiteness of each column), and how small
    # a residual the integration's error tolerances can tell from nothing.
    sizes = mask.sum(axis=1)
    split = np.cumsum(sizes)[:-1]
    floor = NUMERICAL_FLOOR * np.array([run.rtol * float(np.max(np.abs(measured[k][mask[k]]), initial=0.0))
                                        + run.atol for k in range(len(chosen))])

    def diagnose(r: np.ndarray) -> tuple[bool, dict[str, float], dict[str, float]]:
        """Whether the weighted residual ``r`` (the whole record) is white in every column (the
        measurement noise), its lag-1 autocorrelation and the noise level of its differences,
        per column."""
        rho, noise, white = {}, {}, True
        for k, (c, part) in enumerate(zip(chosen, np.split(r, split))):
            part = part / scale[k, 0]
            ss = float(part @ part)
            rho[c] = float(part[1:] @ part[:-1]) / ss if ss > 0 and part.size > 1 else 0.0
            noise[c] = float(np.sqrt(np.sum(np.diff(part) ** 2) / (2 * (part.size - 1)))) if part.size > 1 else 0.0
            rms = math.sqrt(ss / part.size) if part.size else 0.0
            if rms > floor[k] and rho[c] > max(WHITENESS_LIMIT, 4.0 / math.sqrt(max(part.size, 1))):
                white = False
        return white, rho, noise

    # The starts: the initial guess and, unless search=0, the points of a scrambled Sobol
    # sequence the scenario allows (the invalid ones skipped for further points), simulated in
    # parallel batches of the engine, with their sums of squares over the whole record and over
    # its first half (from the same runs).
    half = max(int(np.searchsorted(t, 0.5 * (t[0] + t[-1]), side="right")), min(len(t), 2 * len(paths) + 2))
    in_half = np.broadcast_to(np.arange(len(t))[None, :] < half, mask.shape)[mask]
    starts: list[tuple[float, float, np.ndarray]] = []

    def add_starts(points: list[np.ndarray], jsons: list[str | None] | None = None) -> None:
        for x, rx in zip(points, residuals(points, len(t), jsons)):
            whole = math.inf if rx is None else float(rx @ rx)
            first = math.inf if rx is None else float(rx[in_half] @ rx[in_half])
            starts.append((whole, first, np.asarray(x, dtype=float)))

    add_starts([x0])
    searched = 0
    if n_search > 0:
        from scipy.stats import qmc

        sobol = qmc.Sobol(len(paths), scramble=True, seed=seed)
        drawn = 0
        while searched < n_search and drawn < 64 * n_search:
            batch = max(n_search - searched, 16)
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message=".*balance properties of Sobol")
                points = list(sobol.random(batch))
            drawn += batch
            jsons = [engine_json(x, len(t)) for x in points]
            keep = [(x, j) for x, j in zip(points, jsons) if j is not None][:n_search - searched]
            if keep:
                add_starts([x for x, _ in keep], [j for _, j in keep])
            searched += len(keep)

    # The optimizer works on u = (x − x₀)/FIRST_STEP from u = 0, where its first trust region
    # has radius 1: its first step moves each parameter by at most FIRST_STEP of its range
    # (from a start away from 0 the first region would span the whole box, and a first step
    # onto a plateau — a joint that never breaks away — ends the fit there).
    opts = {"xtol": 1e-12, "ftol": 1e-12, "gtol": 1e-12, "max_nfev": 100, **options}

    def local(start: np.ndarray, rows: int = len(t)) -> Any:
        def jac(u: np.ndarray) -> np.ndarray:
            counts["jacobians"] += 1
            return one_sided(start + FIRST_STEP * u, 1.0, rows) * FIRST_STEP

        sol = least_squares(lambda u: fun(start + FIRST_STEP * u, rows), np.zeros_like(start), jac=jac,
                            bounds=(-start / FIRST_STEP, (1.0 - start) / FIRST_STEP), method="trf", x_scale=1.0,
                            **opts)
        sol.x = start + FIRST_STEP * sol.x
        return sol

    # Local fits, at most LOCAL_FITS, until one's residual is white: from the starts best over
    # the whole record, each away from every start and end tried, and, as the third, a
    # continuation: from the start best over the first half of the record, fitted to the first
    # half (where a wrong coefficient has shifted the swing's phase half as far, so the
    # landscape is smoother), then to the whole record from there.
    by_whole = sorted(range(len(starts)), key=lambda i: starts[i][0])
    by_half = sorted(range(len(starts)), key=lambda i: starts[i][1])
    plan: list[tuple[str, int]] = [("whole", i) for i in by_whole]
    if searched and half < len(t):
        plan.insert(CONTINUATION_AT, ("half", by_half[0]))
    tried: list[np.ndarray] = []
    sol: Any = None
    best = math.inf
    local_fits = 0
    for how, i in plan:
        x = starts[i][2]
        if local_fits == LOCAL_FITS or (local_fits and not math.isfinite(starts[i][0 if how == "whole" else 1])):
            break
        if how == "whole" and any(np.max(np.abs(x - y)) < DISTINCT_START for y in tried):
            continue
        candidate = local(local(x, half).x if how == "half" else x)
        local_fits += 1
        tried += [x, candidate.x]
        rc = fun(candidate.x)
        if sol is None or float(rc @ rc) < best:
            sol, best = candidate, float(rc @ rc)
        if diagnose(fun(sol.x))[0]:
            break
    values = values_of(sol.x)
    # Covariance in the parameters' own units, J_p = J_x / (hi − lo), from central differences.
    # Where the two sides disagree the residual has a kink at the estimate (a joint that sticks
    # or not at a reversal, depending on the parameter): the data do not pin it down there.
    forward, backward = one_sided(sol.x, 1.0), one_sided(sol.x, -1.0)
    counts["jacobians"] += 2
    j_p = 0.5 * (forward + backward) / (hi - lo)[None, :]
    r = fun(sol.x)
    m, n = len(r), len(paths)
    s2 = float(r @ r) / max(m - n, 1)
    unidentifiable: list[tuple[str, ...]] = []
    kinked = [paths[i] for i in range(n)
              if np.linalg.norm(forward[:, i] - backward[:, i])
              > KINK_LIMIT * 0.5 * (np.linalg.norm(forward[:, i]) + np.linalg.norm(backward[:, i]))]
    unidentifiable += [(p,) for p in kinked]
    jtj = j_p.T @ j_p
    with np.errstate(all="ignore"):
        cond = np.linalg.cond(jtj) if n else 1.0
    singular = not np.isfinite(cond) or cond > 1e14
    if singular:
        cov = np.linalg.pinv(jtj) * s2
        null = [p for p, c in zip(paths, np.abs(j_p).sum(0)) if c == 0.0]
        unidentifiable += [(p,) for p in null]
    else:
        cov = np.linalg.inv(jtj) * s2
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    if singular:
        sd = np.where(np.abs(j_p).sum(0) == 0.0, np.inf, sd)
    with np.errstate(all="ignore"):
        corr = cov / np.outer(sd, sd)
    corr = np.where(np.isfinite(corr), corr, np.nan)
    # A correlation's diagonal is 1 by definition; cov/(sd·sd) with sd = √cov can miss it by an
    # ulp (√c·√c ≠ c).
    determined = np.flatnonzero((sd > 0) & np.isfinite(sd))
    corr[determined, determined] = 1.0
    for a in range(n):
        for b in range(a + 1, n):
            if abs(corr[a, b]) > CORRELATION_LIMIT or (singular and not np.isfinite(corr[a, b])):
                unidentifiable.append((paths[a], paths[b]))
    if singular and not unidentifiable:
        unidentifiable.append(tuple(paths))
    # A standard error wider than the bounds: the data hardly see the parameter at all.
    blind = [i for i in range(n) if sd[i] > hi[i] - lo[i]]
    # One whose ±2 standard errors span the bounds: the data hardly narrow them (flagged, the
    # standard error kept).
    blind += [i for i in range(n) if VAGUE_LIMIT * sd[i] > hi[i] - lo[i] and i not in blind]
    sd[[i for i in blind if sd[i] > hi[i] - lo[i]]] = np.inf
    # The linearisation checked where it matters: 3 standard errors to either side the sum of
    # squares must have grown by about 9·s² (more if correlated with another parameter). Much
    # less on a side means a flat valley (a threshold parameter, a joint that sticks or not
    # whatever its value over a range): its standard error is not to be trusted.
    probes, where = [], []
    for i in range(n):
        # (Only where 3 standard errors reach past the numerical noise of a difference step.)
        if np.isfinite(sd[i]) and 3.0 * sd[i] / (hi[i] - lo[i]) > 10 * DIFFERENCE_STEP:
            for side in (-1.0, 1.0):
                x = sol.x.copy()
                x[i] = x[i] + side * 3.0 * sd[i] / (hi[i] - lo[i])
                if 0.0 <= x[i] <= 1.0:  # (a side beyond a bound says nothing of the valley)
                    probes.append(x)
                    where.append(i)
    rise: dict[int, float] = {}
    for i, rp in zip(where, residuals(probes, len(t)) if probes else []):
        grown = math.inf if rp is None else (float(rp @ rp) - float(r @ r)) / s2
        rise[i] = min(rise.get(i, math.inf), grown)
    flat = [i for i, g in rise.items() if g < FLAT_LIMIT]
    named = {p for u in unidentifiable for p in u}
    unidentifiable += [(paths[i],) for i in sorted({*blind, *flat}) if paths[i] not in named]
    converged, rho, noise = diagnose(r)
    fitted = with_parameters(base, values)
    raw = _engine.simulate(fitted.replace(output_times=run.output_times, t_end=run.t_end).to_engine_json())
    counts["simulations"] += 1
    result = _to_result(fitted.replace(output_times=run.output_times, t_end=run.t_end), raw)
    rms = {}
    for k, c in enumerate(chosen):
        diff = (measured[k] - result.table[c].to_numpy())[mask[k]]
        rms[c] = float(np.sqrt(np.mean(diff * diff))) if diff.size else math.nan
    if not converged:
        unit = {c: _unit(base, c) for c in chosen}
        cols = "; ".join(f"{c}: rms {rms[c]:.3g} {unit[c]}, {rms[c] / noise[c]:.3g}× the noise level "
                         f"{noise[c]:.3g} {unit[c]} of its sample-to-sample differences, lag-1 autocorrelation "
                         f"{rho[c]:.3f}" for c in chosen if noise[c] > 0)
        how = (f"search={n_search} points and {local_fits} local fit{'s' if local_fits > 1 else ''}" if searched
               else "one local fit from the initial guess, no search (search=0)")
        bigger = max(2 * n_search, 4 * SEARCH_PER_PARAMETER * len(paths))
        warnings.warn(f"the fit stopped in a local minimum, not at the best fit ({how}): its residual is not the "
                      f"measurement noise ({cols}), so the estimates are wrong and their standard errors mean "
                      f"nothing. Try a larger search (search={bigger}), other bounds or a first guess nearer the "
                      "truth; if no fit reaches the noise, the model lacks an effect the record shows (or the "
                      "noise is not independent from sample to sample)", LocalMinimumWarning, stacklevel=2)
    if unidentifiable:
        listed = "; ".join(" and ".join(u) for u in unidentifiable)
        context = ("" if converged else " at this estimate, a local minimum (see the LocalMinimumWarning: at the best "
                 "fit the data may well determine them)")
        warnings.warn(f"the data cannot determine or separate {listed}{context} (|correlation| > {CORRELATION_LIMIT}, "
                      "a singular Jacobian, ±2 standard errors as wide as the bounds, a residual that is not smooth at "
                      "the estimate, or one that hardly grows 3 standard errors away): their estimates and standard "
                      "errors are not determined by the measurements", CorrelationWarning, stacklevel=2)
    correlation = pl.DataFrame({"parameter": paths, **{p: corr[:, i] for i, p in enumerate(paths)}})
    return FitResult(values=values, std_errors={p: float(sd[i]) for i, p in enumerate(paths)},
                     correlation=correlation, residual_rms=rms, scenario=fitted, result=result, data=frame,
                     initial=initial, bounds={p: (float(lo[i]), float(hi[i])) for i, p in enumerate(paths)},
                     simulations=counts["simulations"], evaluations=counts["evaluations"],
                     jacobians=counts["jacobians"], seconds=time.perf_counter() - started,
                     success=bool(sol.success), message=str(sol.message), unidentifiable=unidentifiable,
                     converged=converged, autocorrelation=rho, noise=noise, searched=searched,
                     local_fits=local_fits)


def _engine_columns(sc: Scenario) -> list[str]:
    return [name for name, _, _ in _engine.columns(sc.to_engine_json())]
