"""The command line."""

import subprocess
import sys

import polars as pl

from cranepy.cli import main


def test_run_paper_writes_table_events_and_figures(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["run", "paper", "--out", str(out)]) == 0
    table = pl.read_parquet(out / "table.parquet")
    assert table.height == 3001 and table["t"][-1] == 30.0
    assert pl.read_parquet(out / "events.parquet").height > 0
    for name in ("fig5_drive", "fig6_angles", "fig7_oxy", "fig8_oxz", "fig9_energy",
                 "friction_moments", "reactions", "stick_slip"):
        assert (out / f"{name}.png").stat().st_size > 10_000, name
    assert not list(out.glob("*.tmp"))
    # No silent overwrite.
    assert main(["run", "paper", "--out", str(out), "--no-plots"]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["run", "paper", "--out", str(out), "--no-plots", "--force", "--format", "csv"]) == 0
    assert pl.read_csv(out / "table.csv").height == 3001


def test_python_dash_m_and_help():
    r = subprocess.run([sys.executable, "-m", "cranepy", "run", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--out" in r.stdout
    r = subprocess.run([sys.executable, "-m", "cranepy", "run", "nosuch", "--out", "x"], capture_output=True, text=True)
    assert r.returncode != 0 and "unknown scenario" in r.stderr
