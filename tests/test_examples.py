"""The example study runs (coarse grid) and finds the dips at whole periods."""

import runpy
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def test_residual_sway_study(tmp_path, monkeypatch):
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import residual_sway as rs
    finally:
        sys.path.pop(0)
    path = rs.main(["--out", str(tmp_path), "--quick"])
    assert path.exists() and path.stat().st_size > 20_000
    # The dip: a ramp of one sway period T₂ leaves far less residual θ₂ than its neighbours.
    base, _, grid = rs.study(np.array([1.6, 2.1976, 2.8]), np.array([0.02]))
    assert grid[0, 1] < 0.05 * min(grid[0, 0], grid[0, 2])
