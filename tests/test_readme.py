"""The README's claims and examples, checked against a run of this state of the code."""

import re
from pathlib import Path

import polars as pl
import pytest

import cranepy

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def paper():
    return cranepy.simulate(cranepy.Scenario.paper())


def _row(label: str) -> tuple[float, float]:
    line = next(l for l in README.splitlines() if l.startswith(f"| {label}"))
    nums = re.findall(r"(\d+\.\d+)", line)
    return float(nums[0]), float(nums[1])


def test_readme_paper_table(paper):
    ev = paper.events
    tab = paper.table
    got = {}
    for key, joint, col in (("Ω", "omega", "theta1"), ("P", "P", "theta2")):
        e = ev.filter(pl.col("joint") == joint)
        got[key] = {
            "breakaway": e.filter(pl.col("kind") == "breakaway")["t"].min(),
            "swing": tab[col].abs().max(),
            "rest": e.filter(pl.col("kind") == "stick")["t"].max(),
            "final": tab[col][-1],
        }
    for label, key in (("stuck from", "breakaway"), ("largest swing", "swing"),
                       ("comes to rest", "rest"), ("final angle", "final")):
        omega, p = _row(label)
        assert got["Ω"][key] == pytest.approx(omega, rel=2e-4), label
        assert got["P"][key] == pytest.approx(p, rel=2e-4), label
    assert "88 events" in README and paper.events.height == 88
    wd, wf = tab["W_drive"][-1], tab["W_friction"][-1]
    assert f"{wd:.2f} J of work" in README
    assert f"dissipates {-wf:.2f} J" in README


def test_readme_quick_start_runs(tmp_path, monkeypatch):
    block = README.split("## Quick start", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(block, "README quick start", "exec"), namespace)
    assert (tmp_path / "out" / "figures" / "fig6_angles.png").exists()
    assert isinstance(namespace["r"], cranepy.Result)
