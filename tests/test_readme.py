"""The README's claims and examples, checked against a run of this state of the code: its
table of results, every Python block and every `cranepy ...` command line."""

import re
import shlex
import sys
import tomllib
from pathlib import Path

import polars as pl
import pytest

import cranepy
from cranepy.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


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


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    # In order, in one namespace, as a reader would type them into one session.
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out").mkdir()
    namespace: dict = {}
    for i, block in enumerate(_blocks("python")):
        exec(compile(block, f"README python block {i}", "exec"), namespace)


def test_readme_quick_start_writes_what_it_says(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out").mkdir()
    exec(compile(_blocks("python")[0], "README quick start", "exec"), {})
    assert (tmp_path / "out" / "figures" / "fig6_angles.png").exists()
    assert cranepy.Scenario.from_toml(tmp_path / "out" / "my_cycle.toml") == cranepy.Scenario.paper()


def test_readme_command_lines_run(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    lines = [l.split("#")[0].strip() for b in _blocks("sh") for l in b.splitlines()]
    commands = [shlex.split(l)[1:] for l in lines if l.startswith("cranepy ")]
    assert len(commands) >= 5
    for argv in commands:
        argv = [str(tmp_path / a) if a.startswith("out/") else a for a in argv]
        assert main(argv) == 0, argv


def test_readme_toml_block_is_a_valid_scenario(tmp_path):
    text = _blocks("toml")[0]
    tomllib.loads(text)
    path = tmp_path / "readme.toml"
    path.write_text(text)
    sc = cranepy.Scenario.from_toml(path)
    assert sc.slew == cranepy.Trapezoid(start=3.0, end=7.0, peak=0.25, ramp=1.0)


def test_readme_run_figures_are_what_the_run_gives(paper):
    steps = f"{paper.stats['steps']:,}".replace(",", " ")
    assert f"({steps} steps, {paper.events.height} events)" in README


def test_readme_command_line_quick_start_runs_line_by_line_after_make_run(tmp_path):
    """The shell block, in order, in a folder laid out like a clone after `make run` (out/paper
    exists, .venv holds the package): every line succeeds, as a reader would type them."""
    import shutil
    import subprocess

    block = next(b for b in _blocks("sh") if "cranepy run paper" in b)
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    venv = Path(sys.prefix)
    (tmp_path / ".venv").symlink_to(venv)
    (tmp_path / "out" / "paper").mkdir(parents=True)
    (tmp_path / "out" / "paper" / "table.parquet").write_bytes(b"")  # what `make run` left
    script = "set -e\n" + block
    r = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, (r.stdout[-2000:], r.stderr[-2000:])
    assert (tmp_path / "out" / "figures" / "animation.gif").exists()


def test_readme_dask_snippet_runs_as_a_script(tmp_path):
    import subprocess

    block = next(b for b in _blocks("python") if "LocalCluster" in b)
    script = tmp_path / "sweep_on_dask.py"
    script.write_text(block)
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "residual_theta2" in r.stdout and "shape: (3," in r.stdout, r.stdout


def test_sweep_metrics_as_the_readme_writes_them():
    assert cranepy.sweep.METRICS == tuple(cranepy.metrics(cranepy.Scenario())["name"])
    assert "cranepy.sweep.METRICS" in README
