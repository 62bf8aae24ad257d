"""The command line."""

import subprocess
import sys
from pathlib import Path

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


def test_info_names_the_bodies_and_says_when_no_mode_is_left(capsys):
    assert main(["info", "paper"]) == 0
    out = capsys.readouterr().out
    lines = [line.split() for line in out.splitlines() if " on " in line and "mass" in line]
    assert [(w[0], w[2]) for w in lines] == [("link", "omega"), ("gripper", "P"), ("load", "Q")], out
    assert "mode 1:" in out and "mode 2:" in out
    assert main(["info", "paper", "--locked", "omega", "--locked", "P"]) == 0
    out = capsys.readouterr().out
    assert "small oscillations: none (every free joint is locked" in out and "mode 1" not in out
    assert main(["info", str(Path(__file__).resolve().parents[1] / "examples" / "four_body.toml")]) == 0
    out = capsys.readouterr().out
    assert "body 1" in out and "link" not in out


def test_info_refuses_a_negative_or_non_finite_time(capsys):
    for t in ("-3", "nan", "inf", "soon"):
        assert main(["info", "paper", "--t", t]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--t" in err and t in err and "≥ 0" in err, err


def test_a_failed_run_is_status_1_and_leaves_nothing(tmp_path, capsys):
    # 150 steps of max_step would do, but the events need more: the run stops part-way.
    sc = tmp_path / "short.toml"
    from cranepy import Scenario

    Scenario.paper(max_steps=200).to_toml(sc)
    out = tmp_path / "a" / "b"
    assert main(["run", str(sc), "--out", str(out), "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "step limit" in err and "Traceback" not in err, err
    assert not (tmp_path / "a").exists()


def test_an_internal_error_is_one_line_unless_asked(tmp_path, capsys, monkeypatch):
    import cranepy.cli

    def broken(args):
        raise TypeError("something the project did not foresee")

    monkeypatch.setattr(cranepy.cli, "_cmd_validate", broken)
    assert main(["validate", "paper"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: TypeError: something" in err and "report" in err
    monkeypatch.setenv("CRANEPY_TRACEBACK", "1")
    try:
        main(["validate", "paper"])
    except TypeError:
        pass
    else:
        raise AssertionError("CRANEPY_TRACEBACK=1 should let the exception through")
