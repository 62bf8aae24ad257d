"""The example study runs (coarse grid) and finds the dips at whole periods."""

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _example(name: str):
    """The module of examples/<name>.py, imported as the examples import each other."""
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        return __import__(name)
    finally:
        sys.path.pop(0)


def test_residual_sway_study(tmp_path, monkeypatch):
    rs = _example("residual_sway")
    path = rs.main(["--out", str(tmp_path), "--quick"])
    assert path.exists() and path.stat().st_size > 20_000
    # The dip: a ramp of one sway period T₂ leaves far less residual θ₂ than its neighbours.
    base, _, grid = rs.study(np.array([1.6, 2.1976, 2.8]), np.array([0.02]))
    assert grid[0, 1] < 0.05 * min(grid[0, 0], grid[0, 2])


def test_sway_damping_example(tmp_path):
    sd = _example("sway_damping")
    numbers = sd.main(["--out", str(tmp_path), "--quick"])
    assert (tmp_path / "sway_damping.png").stat().st_size > 20_000
    # At 100 Hz as at 1 kHz the feedback leaves a small fraction of the open loop's sway, and
    # the slew ends near the operator's angle.
    for case in ("friction", "frictionless"):
        open_loop = numbers[f"{case}, open loop: max|θ₂| after 10 s [rad]"]
        feedback = numbers[f"{case}, feedback: max|θ₂| after 10 s [rad]"]
        assert feedback < 0.1 * open_loop, case
        assert abs(numbers[f"{case}, feedback: φ at 30 s [rad]"] - 0.75) < 0.01


def test_fmu_cosim_example(tmp_path):
    fc = _example("fmu_cosim")
    numbers = fc.main(["--out", str(tmp_path), "--quick"])
    assert (tmp_path / "crane.fmu").exists() and (tmp_path / "fmu_cosim.png").stat().st_size > 20_000
    # The loop through the FMU's C API is the in-process controller loop's, and it damps the sway.
    for name in ("theta1", "theta2", "phi"):
        assert numbers[f"FMU vs in-process, max |Δ{name}|"] <= 1e-9
    assert numbers["closed loop: max|θ₂| after 10 s [rad]"] < 0.1 * numbers["open loop: max|θ₂| after 10 s [rad]"]


def test_examples_write_into_out_by_default(tmp_path, monkeypatch):
    """Without --out the examples write under out/ of the working folder, never into the
    tracked docs/ (which only `--out docs` regenerates)."""
    monkeypatch.chdir(tmp_path)
    docs_before = {p.name: p.stat().st_mtime_ns for p in (ROOT / "docs").iterdir() if p.is_file()}
    _example("residual_sway").main(["--quick"])
    _example("sway_damping").main(["--quick"])
    assert (tmp_path / "out" / "residual_sway" / "residual_sway.png").exists()
    assert (tmp_path / "out" / "sway_damping" / "sway_damping.png").exists()
    assert {p.name: p.stat().st_mtime_ns for p in (ROOT / "docs").iterdir() if p.is_file()} == docs_before


def test_every_example_takes_out_with_a_default_under_out():
    """The longer studies (brake_study, input_shaping) by their argument parsers' --out
    defaults; identify_friction is left to its own tests."""
    import ast

    for path in sorted((ROOT / "examples").glob("*.py")):
        if path.name == "identify_friction.py":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        defaults = [kw.value.value for node in ast.walk(tree) if isinstance(node, ast.Call)
                    and getattr(node.func, "attr", None) == "add_argument"
                    and node.args and getattr(node.args[0], "value", None) == "--out"
                    for kw in node.keywords if kw.arg == "default"]
        assert defaults == [f"out/{path.stem}"], (path.name, defaults)
