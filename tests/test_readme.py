"""The README's claims and examples, and those of the docs pages its long material moved to
(docs/guide.md, docs/studies.md, docs/settings.md) and of Getting started, checked against a run of this state of the
code: the README's table of results, every Python block of those pages, each on its own in a
fresh folder, the README's blocks in order as a reader meets them, every `cranepy ...` command
line, and the accuracies the pages quote (the largest error over the whole output grid)."""

import re
import shlex
import shutil
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np
import polars as pl
import pytest

import cranepy
from cranepy.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
PAGES = {name: (ROOT / name).read_text(encoding="utf-8")
         for name in ("README.md", "docs/index.md", "docs/guide.md", "docs/studies.md", "docs/settings.md")}
GUIDE = PAGES["docs/guide.md"]
SETTINGS = PAGES["docs/settings.md"]
FENCE = re.compile(r"```(\w*)\n(.*?)```", flags=re.S)


def _blocks(lang: str, text: str = README) -> list[str]:
    return [body for kind, body in FENCE.findall(text) if kind == lang]


def _is_script(block: str) -> bool:
    """A block meant to be saved and run as a script (a `__main__` guard: Dask's workers import
    it again), run as one by its own test."""
    return '__name__ == "__main__"' in block


SNIPPETS = [pytest.param(page, i, block, id=f"{page}[{i}]")
            for page, text in PAGES.items() for i, block in enumerate(_blocks("python", text))
            if not _is_script(block)]


@pytest.fixture(scope="module")
def paper():
    return cranepy.simulate(cranepy.Scenario.paper())


def _row(label: str) -> tuple[float, float]:
    line = next(line for line in README.splitlines() if line.startswith(f"| {label}"))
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


def test_the_pages_have_python_snippets():
    pages = {p.values[0] for p in SNIPPETS}
    assert pages >= {"README.md", "docs/guide.md", "docs/settings.md"}, pages
    assert len(SNIPPETS) >= 10


@pytest.mark.parametrize(("page", "index", "block"), SNIPPETS)
def test_python_snippet_runs_on_its_own(page, index, block, tmp_path, monkeypatch):
    """Each block alone, in a fresh empty folder and a fresh namespace: its imports are its
    own, and it needs nothing another block wrote (no out/ made beforehand)."""
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        # A snippet's fit must find its minimum: a page shows no fit that warns it did not.
        warnings.simplefilter("error", cranepy.LocalMinimumWarning)
        exec(compile(block, f"{page} python block {index}", "exec"), {"__name__": "__snippet__"})


def test_readme_quick_start_writes_what_it_says(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    block = next(b for b in _blocks("python") if "r.plot(" in b)
    exec(compile(block, "README quick start", "exec"), {})
    assert (tmp_path / "out" / "python" / "figures" / "fig6_angles.png").exists()
    assert cranepy.Scenario.from_toml(tmp_path / "out" / "python" / "my_cycle.toml") == cranepy.Scenario.paper()


def _clone_after_make_run(tmp_path: Path) -> Path:
    """A folder laid out like a clone after `make run`: examples/, out/paper (what `make run`
    left), .venv holding the package."""
    folder = tmp_path / "clone"
    folder.mkdir()
    shutil.copytree(ROOT / "examples", folder / "examples")
    (folder / ".venv").symlink_to(Path(sys.prefix))
    (folder / "out" / "paper").mkdir(parents=True)
    (folder / "out" / "paper" / "table.parquet").write_bytes(b"")
    return folder


def test_readme_in_order_as_a_reader_meets_it(tmp_path, monkeypatch):
    """Every Python and shell block of the README, in the README's order, in one folder laid out
    like a clone after `make run`: no block trips over what an earlier one wrote (the Python
    quick start's figures and the command line's outputs once shared out/figures)."""
    folder = _clone_after_make_run(tmp_path)
    monkeypatch.chdir(folder)
    steps = [(kind, body) for kind, body in FENCE.findall(README) if kind in ("python", "sh")]
    assert [k for k, _ in steps].count("sh") >= 2
    for i, (kind, body) in enumerate(steps):
        if kind == "python":
            exec(compile(body, f"README block {i}", "exec"), {"__name__": "__snippet__"})
        elif any(line.startswith("cranepy ") for line in body.splitlines()):  # not `make run`
            r = subprocess.run(["bash", "-c", "set -e\n" + body], cwd=folder, capture_output=True, text=True,
                               timeout=600)
            assert r.returncode == 0, (i, r.stdout[-2000:], r.stderr[-2000:])
    assert (folder / "out" / "cli" / "figures" / "animation.gif").exists()
    assert (folder / "out" / "python" / "figures" / "fig6_angles.png").exists()


def test_readme_command_line_block_runs_twice(tmp_path):
    """A reader who runs the command-line quick start again is not stopped by its own outputs."""
    folder = _clone_after_make_run(tmp_path)
    block = next(b for b in _blocks("sh") if "cranepy run paper" in b)
    for attempt in (1, 2):
        r = subprocess.run(["bash", "-c", "set -e\n" + block.replace("--animate gif ", "")], cwd=folder,
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, (attempt, r.stdout[-2000:], r.stderr[-2000:])


def test_readme_command_lines_run(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    lines = [line.split("#")[0].strip() for b in _blocks("sh") for line in b.splitlines()]
    commands = [shlex.split(line)[1:] for line in lines if line.startswith("cranepy ")]
    assert len(commands) >= 5
    for argv in commands:
        argv = [str(tmp_path / a) if a.startswith("out/") else a for a in argv]
        assert main(argv) == 0, argv


def test_guide_toml_block_is_a_valid_scenario(tmp_path):
    text = _blocks("toml", GUIDE)[0]
    tomllib.loads(text)
    path = tmp_path / "readme.toml"
    path.write_text(text)
    sc = cranepy.Scenario.from_toml(path)
    assert sc.slew == cranepy.Trapezoid(start=3.0, end=7.0, peak=0.25, ramp=1.0)


def test_readme_run_figures_are_what_the_run_gives(paper):
    steps = f"{paper.stats['steps']:,}".replace(",", " ")
    assert f"({steps} steps, {paper.events.height} events)" in README


def test_guide_dask_snippet_runs_as_a_script(tmp_path):
    block = next(b for b in _blocks("python", GUIDE) if "LocalCluster" in b)
    assert _is_script(block)
    script = tmp_path / "sweep_on_dask.py"
    script.write_text(block)
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "residual_theta2" in r.stdout and "shape: (3," in r.stdout, r.stdout


def test_sweep_metrics_as_the_guide_writes_them():
    assert cranepy.sweep.METRICS == tuple(cranepy.metrics(cranepy.Scenario())["name"])
    assert "cranepy.sweep.METRICS" in GUIDE


# The quoted accuracies: the largest error of θ₁, θ₂ over the whole output grid against a tight
# run of another method (RK4 against DOP853 and back), not the error at the final time.


def _grid_error(sc: cranepy.Scenario) -> float:
    other = "dop853" if sc.method == "rk4" else "rk4"
    ref = sc.replace(method=other, rtol=1e-13, atol=1e-15, max_step=0.01, error_estimate=None)
    a, b = cranepy.simulate(sc).table, cranepy.simulate(ref).table
    assert a.height == b.height and np.allclose(a["t"].to_numpy(), b["t"].to_numpy(), rtol=0.0, atol=1e-9)
    return max(float(np.abs(a[c].to_numpy() - b[c].to_numpy()).max()) for c in ("theta1", "theta2"))


def _sci(x: float) -> str:
    """Two figures as the pages write them: 2.3e-8, 1.4e-11."""
    return re.sub(r"e-0*(\d+)", r"e-\1", f"{x:.1e}")


def test_settings_snippets_quote_the_grid_wide_error():
    quoted = {}
    for block in _blocks("python", SETTINGS):
        namespace: dict = {}
        exec(compile(block, "docs/settings.md", "exec"), namespace)
        for m in re.finditer(r"^(\w+) = cranepy\.Scenario[\w.]*\((?:[^#]|\n)*?# ([0-9.]+e-\d+) rad on the grid$", block,
                             flags=re.M):
            quoted[m.group(1)] = (namespace[m.group(1)], float(m.group(2)))
    assert set(quoted) >= {"fast", "smooth"}, quoted
    for name, (sc, value) in quoted.items():
        err = _grid_error(sc)
        # Quoted to two figures: within the rounding.
        assert err == pytest.approx(value, rel=0.05), (name, err, value)


def test_smooth_settings_final_error_is_not_the_grid_error():
    """The issue's case: the final time's error (6e-9) is four times below the grid's."""
    sc = cranepy.Scenario(friction=False, initial={"theta1": 0.1, "theta2": 0.2},
                          method="dop853", rtol=1e-7, atol=1e-10, max_step=1.0)
    ref = sc.replace(method="rk4", rtol=1e-13, atol=1e-15, max_step=0.01)
    a, b = cranepy.simulate(sc).table, cranepy.simulate(ref).table
    final = max(abs(a[c][-1] - b[c][-1]) for c in ("theta1", "theta2"))
    assert _grid_error(sc) > 3 * final
    assert f"{_sci(_grid_error(sc))} rad on the grid" in SETTINGS


def test_default_accuracy_in_the_readme_table_is_the_grid_wide_one():
    err = _grid_error(cranepy.Scenario.paper())
    assert f"defaults ({_sci(err)} rad on the grid)" in README
    assert f"{_sci(err)} rad on the grid, 88 events" in SETTINGS
