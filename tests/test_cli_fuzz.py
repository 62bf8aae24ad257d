"""The command line never shows a traceback: malformed scenario files (wrong types, wrong shapes,
tables where numbers belong, NaN and infinities, negative and huge values) and bad paths end in
exit status 2 with one line on stderr naming the field or the path, and nothing is written.

The cases are made from a real scenario file (the paper's cycle with wind, a tabulated boom
radius and a servo rotator, written by ``Scenario.to_toml``): one field at a time is replaced.
Every field gets a value of the wrong type (an exhaustive pass); Hypothesis draws the rest.
The CLI runs in-process (``cranepy.cli.main``), and a few cases as real subprocesses."""

from __future__ import annotations

import contextlib
import importlib
import io
import json
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

import cranepy
from cranepy import Servo, Tabulated, Trapezoid, Wind, tomlio
from cranepy.cli import main
from cranepy.scenario import ALIASES

BASE = cranepy.Scenario.paper(
    boom_radius=Tabulated((0.0, 2.0, 5.0), (2.898, 3.5, 3.1)),
    rotation=Servo(accel=1.0, lag=0.05, times=(7.0, 9.0), commands=(0.5, 0.0)),
    wind=Wind(x=2.0, y=Trapezoid(start=2.0, end=8.0, peak=10.0, ramp=1.5), air_density=1.2),
    t_end=12.0)
DATA = tomllib.loads(tomlio.dumps(BASE))

#: Fields that must be > 0 (or ≥ 0 and a negative is refused): a negative value is invalid.
POSITIVE = {"t_end", "output_step", "rtol", "atol", "max_step", "min_step", "event_tolerance", "max_rows",
            "max_steps", "density", "dims", "ramp", "journal_radius", "ring_outer_radius", "stick_band", "static",
            "kinetic", "air_density", "drag_coefficient", "accel", "lag"}
#: Fields whose huge value is refused (rows or steps beyond the limits, counts beyond 1e15).
HUGE = {"t_end": 1e300, "max_rows": 10**20, "max_steps": 10**20}


def _toml(v: Any) -> str:
    """A TOML value (inline tables and arrays), for the cases' files."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def _document(data: dict[str, Any]) -> str:
    return "".join(f"{json.dumps(k)} = {_toml(v)}\n" for k, v in data.items())


def _leaves(v: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path to a value of the file: tables, arrays and their elements, scalars."""
    out = [path] if path else []
    if isinstance(v, dict):
        for k, x in v.items():
            out += _leaves(x, (*path, k))
    elif isinstance(v, list) and v and isinstance(v[0], (dict, list)):
        for i, x in enumerate(v):
            out += _leaves(x, (*path, i))
    return out


PATHS = _leaves(DATA)


def _get(data: Any, path: tuple[Any, ...]) -> Any:
    for k in path:
        data = data[k]
    return data


def _replaced(path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    data = json.loads(json.dumps(DATA))  # a deep copy (no NaN in the base)
    parent = _get(data, path[:-1])
    parent[path[-1]] = value
    return data


def _name(path: tuple[Any, ...]) -> str:
    """The last key of a path (what the message must name)."""
    return next(str(k) for k in reversed(path) if isinstance(k, str))


def _wrong_types(original: Any) -> list[Any]:
    """Values of another type than ``original`` (none of which the field can take)."""
    table = {"a": 1.0}
    nested = {"a": {"b": [1.0, "x"]}}
    if isinstance(original, bool):
        return [1.0, "yes", table, [True]]
    if isinstance(original, (int, float)):
        return ["big", True, table, nested, ["x"], [[1.0]], {}]
    if isinstance(original, str):
        return [3.0, False, table, ["x", "y", "z"]]
    if isinstance(original, list):
        flat = [x for x in original if not isinstance(x, (list, dict))]
        return ["big", 1.0, table, ["x"] * max(1, len(original)), [original], *([[1.0] * 7] if flat else [])]
    return ["big", [1.0, 2.0, 3.0], True]  # a table (some take a number instead: boom_radius, wind.x)


def _run(argv: list[str]) -> tuple[int, str]:
    """``cranepy argv`` in-process: exit status and stderr."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    return code, err.getvalue()


def _check_refused(tmp_path: Path, data: dict[str, Any], path: tuple[Any, ...]) -> None:
    case = tmp_path / "case"
    case.mkdir(exist_ok=True)
    file = case / "s.toml"
    file.write_text(_document(data), encoding="utf-8")
    out = case / "out"
    for argv in (["validate", str(file)], ["run", str(file), "--out", str(out), "--no-plots"],
                 ["info", str(file)]):
        code, err = _run(argv)
        lines = err.strip().splitlines()
        assert code == 2, (argv, path, err)
        assert len(lines) == 1 and "Traceback" not in err and "internal error" not in err, (path, err)
        dotted = ".".join(map(str, path))
        aliases = [a for a, target in ALIASES.items() if dotted.startswith(target)]  # rotation: joints.Q.drive
        assert _name(path) in err or any(a in err for a in aliases), (path, err)
    assert not out.exists(), path
    assert sorted(p.name for p in case.iterdir()) == ["s.toml"]


@pytest.mark.parametrize("path", PATHS, ids=lambda p: ".".join(map(str, p)))
def test_every_field_of_the_wrong_type_is_refused(path, tmp_path):
    for value in _wrong_types(_get(DATA, path)):
        _check_refused(tmp_path, _replaced(path, value), path)


NUMERIC = [p for p in PATHS if isinstance(_get(DATA, p), (int, float)) and not isinstance(_get(DATA, p), bool)]


def _bad_number(path: tuple[Any, ...]) -> st.SearchStrategy[Any]:
    """A number the field at ``path`` cannot take."""
    name = _name(path)
    options: list[st.SearchStrategy[Any]] = [st.sampled_from([math.nan, math.inf, -math.inf]),
                                             st.integers(min_value=10**309, max_value=10**400)]
    if name in POSITIVE:
        options.append(st.floats(max_value=-1e-300, allow_nan=False, allow_infinity=False))
    if name in HUGE:
        options.append(st.just(HUGE[name]))
    return st.one_of(options)


@given(data=st.data())
def test_fuzz_malformed_values(data, tmp_path_factory):
    """Random fields, each given a value of the wrong type or a number it cannot take."""
    tmp_path = tmp_path_factory.mktemp("fuzz")
    if data.draw(st.booleans(), label="numeric"):
        path = data.draw(st.sampled_from(NUMERIC), label="path")
        value = data.draw(_bad_number(path), label="value")
    else:
        path = data.draw(st.sampled_from(PATHS), label="path")
        value = data.draw(st.sampled_from(_wrong_types(_get(DATA, path))), label="value")
    _check_refused(tmp_path, _replaced(path, value), path)


def test_positive_and_huge_fields_exist():
    # The lists above name fields of the file: a renamed field would make the cases vacuous.
    names = {_name(p) for p in NUMERIC} | {_name(p) for p in PATHS}
    assert POSITIVE <= names and set(HUGE) <= names


# --- paths ------------------------------------------------------------------------------------


def _bad_out(tmp_path: Path) -> list[Path]:
    afile = tmp_path / "afile"
    afile.write_text("not a folder")
    return [afile, afile / "sub", Path("/proc/cranepy-no/x"), Path("/proc/x")]


def _forbid_work(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("the command ran before refusing its output path")

    monkeypatch.setattr(importlib.import_module("cranepy.results"), "simulate", refuse)
    monkeypatch.setattr(importlib.import_module("cranepy.fit"), "fit", refuse)
    monkeypatch.setattr(importlib.import_module("cranepy.fmu"), "export_fmu", refuse)


def test_bad_output_paths_are_refused_before_any_work(tmp_path, capsys, monkeypatch):
    _forbid_work(monkeypatch)
    data = tmp_path / "data.csv"
    data.write_text("t,theta1\n0.0,0.0\n0.1,0.0\n")
    for out in _bad_out(tmp_path):
        for argv in (["run", "paper", "--out", str(out)], ["run", "paper", "--out", str(out), "--no-plots"],
                     ["fit", "paper", str(data), "--param", "joints.P.static=0.1:0.5", "--out", str(out),
                      "--no-plots"], ["fmu", "paper", "-o", str(out / "crane.fmu")]):
            code = main(argv)
            err = capsys.readouterr().err
            assert code == 2 and len(err.strip().splitlines()) == 1 and str(out) in err, (argv, err)
    # An FMU's path that names a folder, with or without --force.
    folder = tmp_path / "crane.fmu"
    folder.mkdir()
    for argv in (["fmu", "paper", "-o", str(folder)], ["fmu", "paper", "-o", str(folder), "--force"]):
        code = main(argv)
        err = capsys.readouterr().err
        assert code == 2 and len(err.strip().splitlines()) == 1 and str(folder) in err, (argv, err)
    folder.rmdir()
    assert (tmp_path / "afile").read_text() == "not a folder"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "data.csv"]


def test_bad_input_paths_and_options(tmp_path, capsys):
    folder = tmp_path / "x.toml"
    folder.mkdir()
    binary = tmp_path / "b.toml"
    binary.write_bytes(b"\xff\xfe\x00t_end = 1\n")
    data = tmp_path / "data.csv"
    data.write_text("t,theta1\n0.0,0.0\n0.1,0.0\n")
    garbage = tmp_path / "g.parquet"
    garbage.write_bytes(b"\x00\x01 not parquet")
    ragged = tmp_path / "r.csv"
    ragged.write_text("t,theta1\n0.0,0.0\n1,2,3,4\n")
    results = tmp_path / "results"
    results.mkdir()
    (results / "table.parquet").write_bytes(b"\x00\x01 not parquet")
    out = tmp_path / "out"
    cases = [
        (["fit", "paper", str(garbage), "--param", "joints.P.static=0.1:0.5", "--out", str(out)], "g.parquet"),
        (["fit", "paper", str(ragged), "--param", "joints.P.static=0.1:0.5", "--out", str(out), "--no-plots"],
         "r.csv"),
        (["plot", str(results), "--out", str(out)], "table.parquet"),
        (["validate", str(tmp_path / "none.toml")], "none.toml"),
        (["validate", str(folder)], "x.toml"),
        (["validate", str(binary)], "b.toml"),
        (["run", "nosuch", "--out", str(out)], "nosuch"),
        (["plot", str(tmp_path / "none"), "--out", str(out)], "none"),
        (["plot", str(data), "--out", str(out)], "data.csv"),
        (["fit", "paper", str(tmp_path / "none.csv"), "--param", "joints.P.static=0.1:0.5", "--out", str(out)],
         "none.csv"),
        (["fit", "paper", str(folder), "--param", "joints.P.static=0.1:0.5", "--out", str(out)], "x.toml"),
        (["fit", "paper", str(data), "--param", "joints.P.static=0.1:0.5", "--out", str(out), "--workers", "0"],
         "--workers"),
        (["fit", "paper", str(data), "--param", "joints.P.static=0.1:0.5", "--out", str(out), "--workers", "two"],
         "--workers"),
        (["fit", "paper", str(data), "--param", "joints.P.static=0.1:0.5", "--out", str(out), "--search", "-1"],
         "--search"),
        (["fit", "paper", str(data), "--param", "joints.P.static", "--out", str(out)], "--param"),
        (["info", "paper", "--t", "-3"], "--t"),
        (["info", "paper", "--t", "nan"], "--t"),
        (["info", "paper", "--locked", "Q"], "Q"),
        (["run", "paper", "--out", str(out), "--format", "xlsx"], "--format"),
    ]
    for argv, needle in cases:
        code = main(argv)
        err = capsys.readouterr().err
        assert code == 2, (argv, err)
        assert len(err.strip().splitlines()) == 1 and needle in err and "Traceback" not in err, (argv, err)
    assert not out.exists()


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "CRANEPY_TRACEBACK"}
    return subprocess.run([sys.executable, "-m", "cranepy", *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=120)


@pytest.mark.parametrize("text, field", [
    ("[[bodies]]\ninertia = [1.0, 1.0, 0.1]\nmass = 1.0\ncentre = [0.0, 0.0, -0.5]\n", "bodies[0].inertia"),
    ("bodies = 3\n", "bodies"),
    ('[[bodies]]\ninertia = "big"\n', "bodies[0].inertia"),
])
def test_subprocess_validate_one_line(text, field, tmp_path):
    (tmp_path / "s.toml").write_text(text)
    r = _cli("validate", "s.toml", cwd=tmp_path)
    assert r.returncode == 2 and r.stdout == "", r
    assert r.stderr.count("\n") == 1 and field in r.stderr and "expected" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and "('b',)" not in r.stderr


def test_subprocess_bad_paths_before_the_run(tmp_path):
    (tmp_path / "afile").write_text("x")
    for args, needle in ((("run", "paper", "--out", "afile"), "afile"),
                         (("run", "paper", "--out", "/proc/x"), "/proc/x"),
                         (("fit", "paper", "afile", "--param", "joints.P.static=0.1:0.5", "--out", "o",
                           "--workers", "0"), "--workers")):
        r = _cli(*args, cwd=tmp_path)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and needle in r.stderr, r
        assert "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
