"""Fitting a scenario to measurements: friction coefficients, brake moments, damping, the log's
mass — whatever a dotted path names — from logged joint angles (or any output column).

>>> fitted = cranepy.fit(cranepy.Scenario.paper(), "record.csv",
...                      {"joints.omega.static": (0.05, 0.6), "joints.P.static": (0.05, 0.6)})
>>> fitted.values, fitted.std_errors

The engine reports at the data's own times (``Scenario.output_times``: the dense output at each,
no interpolation in Python). Least squares by SciPy's bounded trust-region reflective method
(``scipy.optimize.least_squares``, ``method="trf"``) on the parameters scaled to [0, 1] by their
bounds; the Jacobian by forward differences, its columns simulated in parallel in the engine
(the sweep machinery, the GIL released). Standard errors from the Jacobian at the optimum and
the residual variance, ``cov = s²·(JᵀJ)⁻¹`` with ``s² = Σr²/(m − n)``: they assume independent
errors of equal variance after weighting (weights scale columns: ``1/σ_c`` for columns of
different noise).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from . import _engine
from .exceptions import ScenarioError
from .results import Result, _to_result, columns
from .scenario import Scenario
from .sweep import _tokens, parameter, with_parameters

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
#: Largest first step of the optimizer, as a fraction of each parameter's range.
FIRST_STEP = 0.02
#: Residual of a simulation that failed: large, so the optimizer steps back.
FAILED_RESIDUAL = 1e6


class CorrelationWarning(UserWarning):
    """The data cannot separate some of the fitted parameters: their estimates are correlated
    beyond :data:`CORRELATION_LIMIT`, or the Jacobian is singular (a parameter the data do not
    see at all)."""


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
                fig, (ax, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 5.5), height_ratios=(2, 1))
                measured = self.data[name].to_numpy()
                fitted = self.result.table[name].to_numpy()
                ax.plot(t, measured, ".", ms=2, color="0.5", label="measured")
                ax.plot(t, fitted, "-", lw=1.2, label="fitted")
                unit = _unit(self.scenario, name)
                ax.set_ylabel(f"{name} [{unit}]")
                ax.set_title(f"Fit of {name}: rms residual {self.residual_rms[name]:.3g} {unit}")
                ax.legend()
                ax2.plot(t, measured - fitted, ".", ms=2)
                ax2.set_ylabel(f"measured − fitted [{unit}]")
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
        workers: int | None = None, search: int = 0, seed: int = 0, **options: Any) -> FitResult:
    """Fit the parameters ``params`` of ``base`` to the measurements ``data``.

    - ``base``: the scenario; its values at the parameter paths are the initial guess.
    - ``data``: a polars DataFrame, or a CSV or Parquet file, with a column ``t`` [s] (any
      increasing times, not necessarily regular) and measured columns named like the output
      columns (``theta1``, ``theta2``, any subset); missing values (null or NaN) are skipped.
    - ``params``: ``{path: (lower, upper)}``, dotted paths as for :func:`cranepy.sweep`
      (``"joints.P.static": (0.05, 0.6)``, ``"bodies[2].density": (500, 1200)``).
    - ``columns``: which measured columns to fit (default: all that are output columns).
    - ``weights``: per column, multiplying its residuals (default 1; e.g. ``1/σ``).
    - ``workers``: engine threads for the Jacobian's simulations (default: all cores).
    - ``search``: before the local fit, simulate this many points spread over the bounds (a
      scrambled Sobol sequence, ``seed``), in parallel, and start from the best of them and the
      initial guess. Stick–slip makes the least-squares landscape of friction parameters rough,
      with local minima a few per cent away from the truth: a search of 64–256 points costs as
      many simulations as a few iterations and finds the right basin (default 0: start from
      the initial guess).
    - ``options``: passed to ``scipy.optimize.least_squares`` (``xtol``, ``ftol``, ``gtol``,
      ``max_nfev``, ``verbose``); defaults ``xtol=ftol=gtol=1e-12``, ``max_nfev=100``.

    A drive known only from a log (a measured φ(t)) enters as a :class:`cranepy.Tabulated`
    rate profile of the scenario (the log's rate, e.g. differentiated and smoothed), before
    fitting. Warns with :class:`CorrelationWarning` when the data cannot separate parameters.
    """
    from scipy.optimize import least_squares

    started = time.perf_counter()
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
    run = base.replace(output_times=tuple(float(x) for x in t), t_end=max(float(t[-1]), 0.0) or base.output_step)
    counts = {"simulations": 0, "evaluations": 0, "jacobians": 0}

    def values_of(x: np.ndarray) -> dict[str, float]:
        return {p: float(lo[i] + np.clip(x[i], 0.0, 1.0) * (hi[i] - lo[i])) for i, p in enumerate(paths)}

    def residuals(xs: list[np.ndarray]) -> list[np.ndarray | None]:
        """The weighted residuals at each point; None where the scenario is invalid there (a
        kinetic coefficient above the static one) or its run fails."""
        jsons = []
        for x in xs:
            try:
                jsons.append(with_parameters(run, values_of(x)).to_engine_json())
            except ScenarioError:
                jsons.append("")
        raw = _engine.sweep([j or "{}" for j in jsons], workers, True)
        counts["simulations"] += len(xs)
        out: list[np.ndarray | None] = []
        for j, r in zip(jsons, raw):
            d = r.get("data") if j else None
            if d is None or d["rows"] != len(t):
                out.append(None)
                continue
            # By name in each run's own columns: a variant that switches a damper or a brake on or
            # off has columns the base has not.
            cap, rows, names = d["capacity"], d["rows"], list(d["names"])
            sim = np.stack([d["data"][k * cap:k * cap + rows] for k in (names.index(c) for c in chosen)])
            out.append(((sim - measured) * scale)[mask])
        return out

    failed = np.full(int(mask.sum()), FAILED_RESIDUAL)

    cache: dict[bytes, np.ndarray] = {}

    def fun(x: np.ndarray) -> np.ndarray:
        counts["evaluations"] += 1
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            r = residuals([x])[0]
            cache[key] = failed if r is None else r
        return cache[key]

    def one_sided(x: np.ndarray, sign: float) -> np.ndarray:
        """Differences of one side (``sign``), each column from the other side where a bound or
        an invalid scenario (μ_K > μ_S next to μ_K = μ_S) is in the way."""
        f0 = fun(x)
        h = np.array([sign * DIFFERENCE_STEP if 0.0 <= x[i] + sign * DIFFERENCE_STEP <= 1.0
                      else -sign * DIFFERENCE_STEP for i in range(len(x))])
        points = [x + h[i] * np.eye(len(x))[i] for i in range(len(x))]
        cols = residuals(points)
        retry = [i for i, c in enumerate(cols) if c is None]
        if retry:
            h[retry] = -h[retry]
            for i, c in zip(retry, residuals([x + h[i] * np.eye(len(x))[i] for i in retry])):
                cols[i] = c
        return np.stack([(failed if c is None else c) - f0 for c in cols], axis=1) / h[None, :]

    def jac(x: np.ndarray) -> np.ndarray:
        counts["jacobians"] += 1
        return one_sided(x, 1.0)

    if search > 0:
        from scipy.stats import qmc

        points = [x0, *qmc.Sobol(len(paths), scramble=True, seed=seed).random(int(search))]
        ssr = [math.inf if r is None else float(r @ r) for r in residuals(points)]
        x0 = np.asarray(points[int(np.argmin(ssr))], dtype=float)
    # The optimizer works on u = (x − x₀)/FIRST_STEP from u = 0, where its first trust region
    # has radius 1: its first step moves each parameter by at most FIRST_STEP of its range
    # (from a start away from 0 the first region would span the whole box, and a first step
    # onto a plateau — a joint that never breaks away — ends the fit there).
    opts = {"xtol": 1e-12, "ftol": 1e-12, "gtol": 1e-12, "max_nfev": 100, **options}
    start = x0.copy()
    sol = least_squares(lambda u: fun(start + FIRST_STEP * u),
                        np.zeros_like(start),
                        jac=lambda u: jac(start + FIRST_STEP * u) * FIRST_STEP,
                        bounds=(-start / FIRST_STEP, (1.0 - start) / FIRST_STEP), method="trf", x_scale=1.0, **opts)
    sol.x = start + FIRST_STEP * sol.x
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
    sd[blind] = np.inf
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
    for i, rp in zip(where, residuals(probes) if probes else []):
        grown = math.inf if rp is None else (float(rp @ rp) - float(r @ r)) / s2
        rise[i] = min(rise.get(i, math.inf), grown)
    flat = [i for i, g in rise.items() if g < FLAT_LIMIT]
    named = {p for u in unidentifiable for p in u}
    unidentifiable += [(paths[i],) for i in sorted({*blind, *flat}) if paths[i] not in named]
    if unidentifiable:
        names = "; ".join(" and ".join(u) for u in unidentifiable)
        warnings.warn(f"the data cannot determine or separate {names} (|correlation| > {CORRELATION_LIMIT}, a "
                      "singular Jacobian, a standard error wider than the bounds, a residual that is not smooth at "
                      "the estimate, or one that hardly grows 3 standard errors away): their estimates and standard "
                      "errors are not determined by the measurements", CorrelationWarning, stacklevel=2)
    fitted = with_parameters(base, values)
    raw = _engine.simulate(fitted.replace(output_times=run.output_times, t_end=run.t_end).to_engine_json())
    counts["simulations"] += 1
    result = _to_result(fitted.replace(output_times=run.output_times, t_end=run.t_end), raw)
    rms = {}
    for k, c in enumerate(chosen):
        diff = (measured[k] - result.table[c].to_numpy())[mask[k]]
        rms[c] = float(np.sqrt(np.mean(diff * diff))) if diff.size else math.nan
    correlation = pl.DataFrame({"parameter": paths, **{p: corr[:, i] for i, p in enumerate(paths)}})
    return FitResult(values=values, std_errors={p: float(sd[i]) for i, p in enumerate(paths)},
                     correlation=correlation, residual_rms=rms, scenario=fitted, result=result, data=frame,
                     initial=initial, bounds={p: (float(lo[i]), float(hi[i])) for i, p in enumerate(paths)},
                     simulations=counts["simulations"], evaluations=counts["evaluations"],
                     jacobians=counts["jacobians"], seconds=time.perf_counter() - started,
                     success=bool(sol.success), message=str(sol.message), unidentifiable=unidentifiable)


def _engine_columns(sc: Scenario) -> list[str]:
    return [name for name, _, _ in _engine.columns(sc.to_engine_json())]
