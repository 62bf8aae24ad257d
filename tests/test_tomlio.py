"""Scenario files (TOML) and the command line around them."""

from pathlib import Path

import polars as pl
import pytest

import cranepy
from cranepy import Body, Constant, ScenarioError, Tabulated, Trapezoid
from cranepy.cli import chain_info, main

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "paper.toml"


@pytest.mark.parametrize("sc", [
    cranepy.Scenario.paper(),
    cranepy.Scenario(friction=False, t_end=7.5, rtol=3.3e-10, initial={"theta1": 0.1, "dtheta2": -0.25}),
    cranepy.Scenario.paper(
        boom_radius=Tabulated((0.0, 2.0, 5.0), (2.898, 3.5, 3.1)),
        rotation=Constant(0.1), phi0=0.2, Phi0=-1.0, joint_p=(0.0, 0.01, -1.0),
        bodies=(cranepy.Scenario().bodies[0],
                Body(mass=100.0, centre=(0.0, 0.0, -0.45), inertia=((7.0, 0, 0), (0, 7.2, 0), (0, 0, 0.3)), length=0.9),
                Body(dims=(2.5, 0.35, 0.55), density=850.0)),
        joints={"omega": cranepy.Friction(0.25, 0.15, 0.05, 0.07, 2e-6, ring=False),
                "P": cranepy.Friction(0.3, 0.2, 0.04, 0.05, friction_circle=False)}),
])
def test_round_trip_is_exact(sc, tmp_path):
    path = tmp_path / "s.toml"
    sc.to_toml(path)
    back = cranepy.Scenario.from_toml(path)
    assert back == sc
    assert back.to_engine_json() == sc.to_engine_json()


def test_example_file_is_the_paper():
    assert cranepy.Scenario.from_toml(EXAMPLE) == cranepy.Scenario.paper()


def test_cli_run_example_equals_run_paper(tmp_path):
    assert main(["run", str(EXAMPLE), "--out", str(tmp_path / "a"), "--no-plots"]) == 0
    assert main(["run", "paper", "--out", str(tmp_path / "b"), "--no-plots"]) == 0
    a = pl.read_parquet(tmp_path / "a" / "table.parquet")
    b = pl.read_parquet(tmp_path / "b" / "table.parquet")
    assert a.equals(b)
    assert cranepy.Scenario.from_toml(tmp_path / "a" / "scenario.toml") == cranepy.Scenario.paper()


def _write(tmp_path, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


def test_unknown_key_names_file_key_and_line(tmp_path):
    text = EXAMPLE.read_text().replace("ramp = 1.0", "ramp = 1.0\nramps = 2.0")
    p = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as e:
        cranepy.Scenario.from_toml(p)
    line = text.splitlines().index("ramps = 2.0") + 1
    assert f"{p}:{line}" in str(e.value) and "slew.ramps" in str(e.value) and "allowed" in str(e.value)


def test_bad_value_names_file_key_and_line(tmp_path):
    text = EXAMPLE.read_text().replace("density = 900.0", "density = -900.0")
    p = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as e:
        cranepy.Scenario.from_toml(p)
    line = text.splitlines().index("density = -900.0") + 1
    assert f"{p}:{line}" in str(e.value) and "bodies[2].density" in str(e.value) and "> 0" in str(e.value)
    assert e.value.field == "bodies[2].density"


@pytest.mark.parametrize("text, needle", [
    ("t_end = = 3", "not valid TOML"),
    ("t_ende = 3.0", "unknown key 't_ende'"),
    ("[slew]\nkind = \"ramp\"\n", "kind must be one of"),
    ("[slew]\nkind = \"trapezoid\"\nstart = 1.0\n", "missing end, peak, ramp"),
    ("[initial]\ntheta3 = 1.0\n", "initial.theta3"),
    ("boom_radius = 2.0\n[slew]\nkind = \"trapezoid\"\nstart = 1.0\nend = 2.0\npeak = 1.0\nramp = 0.9\n", "slew.ramp"),
])
def test_bad_files(tmp_path, text, needle):
    with pytest.raises(ScenarioError, match=None) as e:
        cranepy.Scenario.from_toml(_write(tmp_path, text))
    assert needle in str(e.value) and "bad.toml" in str(e.value)


def test_cli_validate_and_info(tmp_path, capsys):
    assert main(["validate", str(EXAMPLE)]) == 0
    assert "valid" in capsys.readouterr().out
    bad = _write(tmp_path, "t_end = -1.0\n")
    assert main(["validate", str(bad)]) == 2  # refused input: 2, as a usage error
    assert "t_end" in capsys.readouterr().err
    assert main(["info", "paper"]) == 0
    out = capsys.readouterr().out
    assert "mode 1" in out and "T = 3.10157 s" in out


def test_info_periods_match_compound_pendulums():
    # At rest the modes decouple into compound pendulums about Ω (y) and P (x) (MODEL.md §2).
    sc = cranepy.Scenario()
    info = chain_info(sc)
    b = info["bodies"]
    depth = [0.5, 1.45, 2.2]
    num = sum(bi["mass"] * 9.81 * d for bi, d in zip(b, depth))
    den = sum(bi["inertia"][1][1] + bi["mass"] * d * d for bi, d in zip(b, depth))
    depth2 = [0.45, 1.2]
    num2 = sum(bi["mass"] * 9.81 * d for bi, d in zip(b[1:], depth2))
    den2 = sum(bi["inertia"][0][0] + bi["mass"] * d * d for bi, d in zip(b[1:], depth2))
    periods = sorted([6.283185307179586 * (den / num) ** 0.5, 6.283185307179586 * (den2 / num2) ** 0.5], reverse=True)
    got = sorted([m["period"] for m in info["modes"]], reverse=True)
    assert got == pytest.approx(periods, rel=1e-6)


def test_cli_plot_from_results(tmp_path):
    assert main(["run", "paper", "--out", str(tmp_path / "r"), "--no-plots"]) == 0
    assert main(["plot", str(tmp_path / "r"), "--out", str(tmp_path / "f")]) == 0
    assert (tmp_path / "f" / "fig9_energy.png").exists() and (tmp_path / "f" / "stick_slip.png").exists()
    assert main(["plot", str(tmp_path / "r"), "--out", str(tmp_path / "f")]) == 2  # no silent overwrite
    assert main(["plot", str(tmp_path / "r"), "--out", str(tmp_path / "f"), "--force"]) == 0
    assert main(["plot", str(tmp_path / "nothing"), "--out", str(tmp_path / "g")]) == 2


def test_summary():
    s = cranepy.simulate(cranepy.Scenario.paper()).summary()
    assert s["drive_end"] == 10.0
    assert 0 < s["residual_theta2"] <= s["peak_theta2"]
    assert 19.0 < s["time_to_rest"] < 30.0
    assert s["energy_dissipated"] > 0
    assert s["max_F_Omega_radial"] > 867 * 9.81 * 0.99
