"""Sweeps: many working cycles in one call, in parallel in Rust, or on a Dask cluster.

>>> frame = cranepy.sweep(cranepy.Scenario.paper(),
...                       grid={"slew.peak": [0.1, 0.2, 0.3], "slew.ramp": [0.5, 1.0]})

Parameters are dotted paths into :class:`~cranepy.Scenario` fields: ``t_end``,
``slew.peak``, ``bodies[2].density``, ``initial.theta1``, ``joints.omega.static``. A grid is
the Cartesian product of its lists (the first key varies slowest). The frame has one row per
scenario, in input order: the parameters, the summary metrics of
:meth:`cranepy.Result.summary` and ``error`` (null, or why that scenario failed: the sweep
goes on). Rows are bit-identical whatever the number of workers: every scenario is run start
to end by one thread.
"""

from __future__ import annotations

import dataclasses
import itertools
import re
import sys
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Literal, Protocol, cast, overload

import polars as pl

from . import _engine
from .exceptions import CraneError, Interrupted, ScenarioError
from .results import _to_result, _warn_notes
from .results import metrics as metrics_of
from .scenario import FRICTION_FIELDS, Joint, Scenario, canonical_path

METRICS: tuple[str, ...] = tuple(metrics_of(Scenario())["name"])
"""Summary metrics of the crane (SI units), as the engine names them (any scenario's, with
units and descriptions: :func:`cranepy.metrics`): ``drive_end`` [s] (when the drive inputs
stop changing), ``peak_theta*`` max|θ| [rad], ``residual_theta*`` half the peak-to-peak range
of θ after the drive stops [rad] (null if the run covers less than the chain's longest
small-oscillation period after the drives stop), ``time_to_rest`` [s] (null if the chain may
still move at t_end, or without friction), ``energy_dissipated`` −W_friction [J], largest
radial and |axial| reactions [N], largest |friction moment| [N·m]."""

class ParameterPathError(ScenarioError):
    """A sweep parameter path that does not lead to a Scenario field."""


_TOKEN = re.compile(r"\[(\d+)\]|\.?([A-Za-z_]\w*)")


def _tokens(path: str) -> list[str | int]:
    out: list[str | int] = []
    pos = 0
    while pos < len(path):
        m = _TOKEN.match(path, pos)
        if not m or (pos == 0 and path.startswith(".")):
            raise ParameterPathError(f"bad parameter path {path!r}: use names, dots and [index], "
                                     "e.g. 'bodies[2].density'", field=path)
        out.append(int(m.group(1)) if m.group(1) is not None else m.group(2))
        pos = m.end()
    return out


def _set(obj: Any, tokens: list[str | int], value: Any, path: str) -> Any:
    if not tokens:
        return value
    tok, rest = tokens[0], tokens[1:]
    if isinstance(tok, int):
        if not isinstance(obj, Sequence) or isinstance(obj, str) or not -len(obj) <= tok < len(obj):
            raise ParameterPathError(f"{path}: index [{tok}] does not exist here", field=path)
        items = list(obj)
        items[tok] = _set(items[tok], rest, value, path)
        return tuple(items)
    if isinstance(obj, Mapping):
        if tok not in obj:
            raise ParameterPathError(f"{path}: no key {tok!r}; allowed: {', '.join(map(str, obj))}", field=path)
        d = dict(obj)
        d[tok] = _set(d[tok], rest, value, path)
        return d
    if isinstance(obj, Joint) and not obj.is_free and tok in FRICTION_FIELDS:
        raise ParameterPathError(f"{path}: the joint is driven; friction ({tok}) applies to free joints only",
                                 field=path)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        names = [f.name for f in dataclasses.fields(obj)]
        if tok not in names:
            raise ParameterPathError(f"{path}: {type(obj).__name__} has no field {tok!r}; allowed: {', '.join(names)}",
                                field=path)
        return dataclasses.replace(obj, **{tok: _set(getattr(obj, tok), rest, value, path)})
    raise ParameterPathError(f"{path}: cannot go into {type(obj).__name__} {obj!r} with {tok!r}", field=path)


def parameter(sc: Scenario, path: str) -> Any:
    """The value at the dotted ``path`` of ``sc`` (``joints.P.static``, ``bodies[2].density``)."""
    obj: Any = sc
    for tok in _tokens(canonical_path(path)):
        try:
            obj = obj[tok] if isinstance(tok, int) or isinstance(obj, Mapping) else getattr(obj, tok)
        except (KeyError, IndexError, AttributeError, TypeError):
            raise ParameterPathError(f"{path}: no value there ({tok!r} does not exist)", field=path) from None
    return obj


def with_parameters(base: Scenario, params: Mapping[str, Any]) -> Scenario:
    """``base`` with each dotted path in ``params`` set to its value."""
    sc: Any = base
    for path, value in params.items():
        sc = _set(sc, _tokens(canonical_path(path)), value, path)
    return sc


def check_workers(who: str, workers: object) -> None:
    """``workers`` of a call that runs simulations in the engine's pool (``sweep``, ``fit``): None
    (every core) or a whole number ≥ 1; else a :class:`ScenarioError` naming ``who``."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ScenarioError(f"{who}: workers = {workers!r}: must be a whole number ≥ 1 (or None: every core)",
                            field="workers", value=workers)


def _run_chunk(jsons: list[str], workers: int | None, tables: bool) -> list[dict[str, Any]]:
    """Run a chunk of scenarios in this process (used locally and on Dask workers)."""
    return _engine.sweep(jsons, workers, tables)


class SweepFunction(Protocol):
    """The type of :func:`sweep`: the function, with the crane's :data:`METRICS` on it (the
    function stands where the module would: ``cranepy.sweep.METRICS``)."""

    METRICS: tuple[str, ...]

    @overload
    def __call__(self, base: Scenario, grid: Mapping[str, Iterable[Any]] | None = ...,
                 scenarios: Sequence[Scenario | Mapping[str, Any]] | None = ..., metrics: Sequence[str] | None = ...,
                 workers: int | None = ..., progress: bool | None = ..., client: Any = ...,
                 chunk_size: int | None = ..., tables: Literal[False] = ...) -> pl.DataFrame: ...

    @overload
    def __call__(self, base: Scenario, grid: Mapping[str, Iterable[Any]] | None = ...,
                 scenarios: Sequence[Scenario | Mapping[str, Any]] | None = ..., metrics: Sequence[str] | None = ...,
                 workers: int | None = ..., progress: bool | None = ..., client: Any = ...,
                 chunk_size: int | None = ..., *, tables: Literal[True]) -> tuple[pl.DataFrame, list[Any]]: ...


def _sweep(
    base: Scenario,
    grid: Mapping[str, Iterable[Any]] | None = None,
    scenarios: Sequence[Scenario | Mapping[str, Any]] | None = None,
    metrics: Sequence[str] | None = None,
    workers: int | None = None,
    progress: bool | None = None,
    client: Any = None,
    chunk_size: int | None = None,
    tables: bool = False,
) -> pl.DataFrame | tuple[pl.DataFrame, list[Any]]:
    """Run many variants of ``base`` and return one row of parameters and metrics each.

    - ``grid``: ``{"slew.peak": [...], "bodies[2].density": [...]}``, the Cartesian product.
    - ``scenarios``: an explicit list, of Scenarios or of ``{path: value}`` changes to ``base``.
    - ``metrics``: which metrics (:func:`cranepy.metrics`; the crane's are :data:`METRICS`) to
      keep (default: every metric of any variant; a variant without an element, say no brake,
      has null for its metrics, e.g. ``energy_brake``).
    - ``workers``: threads of the Rust engine (default: all cores; per Dask worker with
      ``client``).
    - ``progress``: a tqdm bar with scenarios per second (default: only on a terminal).
    - ``client``: a ``dask.distributed.Client``: chunks of ``chunk_size`` scenarios (default
      about 4 chunks per Dask worker thread) go to the cluster and come back in order.
    - ``tables``: also return the full :class:`~cranepy.Result` of each scenario (None where
      it failed) as the second element of a tuple; without it, workers keep summaries only.

    A scenario that is invalid or fails part-way gives a row with its ``error`` and null
    metrics; the sweep goes on. A metric a run does not determine is null (see
    :meth:`cranepy.Result.summary`); kept metrics left null for a reason the user can act on (a
    residual swing's window too short) give one :class:`cranepy.MetricWarning` for the sweep.

    Ctrl-C stops the sweep at once (locally or on Dask) with :class:`cranepy.Interrupted`,
    whose ``partial`` is the frame of the rows finished (run to their end, or failed), in input
    order, as the whole sweep would have given them; with ``tables`` the pair (frame, Results).
    """
    if (grid is None) == (scenarios is None):
        raise ValueError("sweep: give exactly one of grid= or scenarios=")
    check_workers("sweep", workers)

    param_rows: list[dict[str, Any]] = []
    built: list[Scenario | ScenarioError] = []
    if grid is not None:
        keys = list(grid)
        for k in keys:
            _tokens(k)
        for values in itertools.product(*(list(grid[k]) for k in keys)):
            params = dict(zip(keys, values))
            param_rows.append(params)
            built.append(_build(base, params))
    else:
        for i, item in enumerate(scenarios or []):
            if isinstance(item, Scenario):
                param_rows.append({"scenario": i})
                built.append(item)
            elif isinstance(item, Mapping):
                for k in item:
                    _tokens(k)
                param_rows.append({"scenario": i, **item})
                built.append(_build(base, item))
            else:
                raise TypeError(f"sweep: scenarios[{i}] is a {type(item).__name__}: a Scenario or a mapping expected")

    jsons: list[str] = []
    index: list[int] = []
    prepared: list[dict[str, Any] | None] = []
    for i, sc in enumerate(built):
        if isinstance(sc, ScenarioError):
            prepared.append({"error": str(sc), "error_type": "ScenarioError"})
            continue
        try:
            jsons.append(sc.to_engine_json())
            index.append(i)
            prepared.append(None)
        except CraneError as e:
            prepared.append({"error": str(e), "error_type": type(e).__name__})

    # The metrics of every variant (a variant with a brake or a damper has metrics its base has
    # not): the base's first, then any other in the order met; checked before anything runs.
    available = list(metrics_of(base)["name"])
    for j in jsons:
        try:
            available += [m for m, _, _ in _engine.summary_metrics(j) if m not in available]
        except CraneError:
            pass  # an invalid variant: its row records the error when it is run
    keep = list(available if metrics is None else metrics)
    unknown = [m for m in keep if m not in available]
    if unknown:
        raise ValueError(f"sweep: unknown metrics {unknown}; available: {', '.join(available)}")
    if progress is None:
        progress = sys.stderr.isatty()
    try:
        raw = _dispatch(jsons, workers, tables, progress, client, chunk_size)
    except Interrupted as e:
        # The rows finished go with the exception; a scenario not run to its end has none.
        if isinstance(e.partial_data, list) and len(e.partial_data) == len(jsons):
            for i, r in zip(index, e.partial_data):
                prepared[i] = None if r.get("interrupted") else r
            finished = [i for i, r in enumerate(prepared) if r is not None]
            e.partial = _frame([param_rows[i] for i in finished], [built[i] for i in finished],
                               [prepared[i] for i in finished], keep, tables, warn=False)
        raise
    for i, r in zip(index, raw):
        prepared[i] = r
    return _frame(param_rows, built, prepared, keep, tables, warn=True)


def _frame(param_rows: list[dict[str, Any]], built: Sequence[Scenario | ScenarioError],
           prepared: Sequence[dict[str, Any] | None], keep: list[str], tables: bool,
           warn: bool) -> pl.DataFrame | tuple[pl.DataFrame, list[Any]]:
    """The sweep's frame (and Results, with ``tables``) of these rows, their parameters, the
    scenarios built and the engine's answers; ``warn``: once per reason for null metrics."""
    cols: dict[str, list[Any]] = {}
    for row in param_rows:
        for k in row:
            cols.setdefault(k, [])
    for k in cols:
        cols[k] = [row.get(k) for row in param_rows]
    done = cast("list[dict[str, Any]]", prepared)  # every entry is filled by now
    for m in keep:
        cols[m] = [None if "summary" not in r else r["summary"].get(m) for r in done]
    cols["error"] = [r.get("error") for r in done]
    frame = pl.DataFrame(cols, schema_overrides={m: pl.Float64 for m in keep} | {"error": pl.String},
                         strict=False)
    if warn:
        _warn_null_metrics(done, keep)
    if not tables:
        return frame
    results = [
        _to_result(sc, {**r["data"], "summary": r.get("summary", {}), "summary_notes": r.get("summary_notes", [])})
        if isinstance(sc, Scenario) and r is not None and "data" in r else None
        for sc, r in zip(built, prepared)
    ]
    return frame, results


def _warn_null_metrics(rows: list[dict[str, Any]], keep: list[str]) -> None:
    """One :class:`~cranepy.MetricWarning` per kind of reason the engine gave for kept metrics
    left null (a residual swing's window too short), with how many rows and the first reason."""
    first: dict[tuple[str, ...], tuple[int, str]] = {}
    counts: dict[tuple[str, ...], int] = {}
    for i, r in enumerate(rows):
        notes = {m: why for m, why in r.get("summary_notes", []) if m in keep}
        if notes:
            names = tuple(notes)
            counts[names] = counts.get(names, 0) + 1
            first.setdefault(names, (i, next(iter(notes.values()))))
    for names, n in counts.items():
        i, why = first[names]
        _warn_notes({m: why for m in names}, stacklevel=5,
                    rows=f" in {n} of {len(rows)} rows (row {i}" + (", the first of them)" if n > 1 else ")"))


def _build(base: Scenario, params: Mapping[str, Any]) -> Scenario | ScenarioError:
    """The scenario, or the error its values give (recorded); a bad path raises."""
    try:
        return with_parameters(base, params)
    except ParameterPathError:
        raise
    except ScenarioError as e:
        return e


def _dispatch(jsons: list[str], workers: int | None, tables: bool, progress: bool, client: Any,
              chunk_size: int | None) -> list[dict[str, Any]]:
    if not jsons:
        return []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jsons), unit="scenario", desc="sweep", smoothing=0.1)
    try:
        if client is None:
            def report(n: int) -> None:
                if bar is not None:
                    bar.update(n - bar.n)

            out = _engine.sweep(jsons, workers, tables, report if bar is not None else None)
        else:
            out = _dispatch_dask(jsons, workers, tables, client, chunk_size, bar)
        if bar is not None:
            bar.update(len(jsons) - bar.n)
        return out
    finally:
        if bar is not None:
            bar.close()


def _dispatch_dask(jsons: list[str], workers: int | None, tables: bool, client: Any, chunk_size: int | None,
                   bar: Any) -> list[dict[str, Any]]:
    from dask.distributed import as_completed

    if chunk_size is None:
        threads = sum(client.nthreads().values()) or 1
        chunk_size = max(1, -(-len(jsons) // (4 * threads)))
    chunks = [jsons[i:i + chunk_size] for i in range(0, len(jsons), chunk_size)]
    # Positional: `workers=` is a keyword of client.map itself (where to run).
    futures = client.map(_run_chunk, chunks, [workers] * len(chunks), [tables] * len(chunks), pure=False)
    try:
        if bar is not None:
            for fut in as_completed(futures):
                bar.update(len(chunks[futures.index(fut)]))
        parts = client.gather(futures)
    except KeyboardInterrupt:
        # Ctrl-C: the cluster drops the chunks not finished (a chunk being run finishes); the
        # finished ones' rows go with the exception, as a local sweep's do.
        client.cancel([f for f in futures if f.status != "finished"])
        rows: list[dict[str, Any]] = []
        for chunk, fut in zip(chunks, futures):
            part = None
            if fut.status == "finished":
                try:
                    part = fut.result(timeout=5)
                except Exception:  # noqa: BLE001 - a chunk that cannot be fetched is not finished
                    part = None
            rows += part if part is not None else [{"interrupted": True}] * len(chunk)
        client.cancel(futures)
        raise Interrupted("sweep interrupted", partial_data=rows) from None
    return [r for part in parts for r in part]


sweep = cast(SweepFunction, _sweep)
sweep.__name__ = sweep.__qualname__ = "sweep"  # type: ignore[attr-defined]
sweep.METRICS = METRICS
