"""What a notebook shows: Result and Scenario display as HTML/Markdown, Result.plot() without a
folder returns figures, and a user script of the README's API passes `mypy --strict`."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
from matplotlib.figure import Figure

import cranepy

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run() -> cranepy.Result:
    return cranepy.simulate(cranepy.Scenario.paper(t_end=5.0))


def test_result_html_shows_the_run(run):
    html = run._repr_html_()
    assert "501 (t = 0 … 5 s, every 0.01 s)" in html and "completed" in html
    assert f"steps {run.stats['steps']}" in html and f"{run.events.height} (" in html
    assert "residual_theta2" in html and "<img src='data:image/png;base64," in html


def test_scenario_markdown_lists_bodies_and_joints():
    md = cranepy.Scenario.paper()._repr_markdown_()
    assert "| omega | theta1 | y | free | μ_S 0.2, μ_K 0.1 |" in md
    assert "| Q | Phi | z | driven, rate Trapezoid(start=7.0, end=10.0, peak=0.5, ramp=0.5) | — |" in md
    assert "cuboid (3.0, 0.4, 0.6) m, 900.0 kg/m³" in md


def test_plot_without_a_folder_returns_figures(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    figures = run.plot()
    assert set(figures) >= {"fig5_drive", "fig6_angles", "fig9_energy", "stick_slip", "chain_3d"}
    assert all(isinstance(f, Figure) for f in figures.values())
    assert not list(tmp_path.iterdir()), "nothing written"
    for f in figures.values():
        plt.close(f)
    assert set(run.plot(names=["fig6_angles"])) == {"fig6_angles"}


@pytest.mark.skipif(shutil.which("mypy") is None and not (Path(sys.prefix) / "bin" / "mypy").exists(),
                    reason="mypy not installed")
def test_a_user_script_of_the_readme_api_passes_mypy_strict():
    r = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental",
                        str(ROOT / "tests" / "typing" / "readme_api.py")],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
