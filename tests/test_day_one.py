"""What a new user hit on day one, each held by a test: overwritten figures, a missing ffmpeg
found after the run, `cranepy.sweep.METRICS`, figure labels, partial joint tables, messages,
the initial event, `cranepy --version`. (Ctrl-C: tests/test_interrupt.py; the README's
snippets and quick start: tests/test_readme.py.)"""

from __future__ import annotations

import shutil

import matplotlib.pyplot as plt
import pytest

import cranepy
from cranepy import Friction, Scenario, ScenarioError
from cranepy.cli import main
from cranepy.plot import fig_drive

PAPER = Scenario.paper()


@pytest.fixture(scope="module")
def short_run() -> cranepy.Result:
    return cranepy.simulate(Scenario.paper(t_end=4.0))


def test_run_does_not_overwrite_figures_of_an_earlier_plot(tmp_path, capsys):
    res, figs = tmp_path / "res", tmp_path / "figs"
    assert main(["run", "paper", "--out", str(res), "--no-plots"]) == 0
    assert main(["plot", str(res), "--out", str(figs)]) == 0
    before = (figs / "fig6_angles.png").stat().st_mtime_ns
    assert main(["run", "paper", "--out", str(figs)]) == 2
    assert "fig" in capsys.readouterr().err and (figs / "fig6_angles.png").stat().st_mtime_ns == before
    assert not (figs / "table.parquet").exists(), "refused before the run, nothing written"


@pytest.mark.skipif(shutil.which("ffmpeg") is not None, reason="ffmpeg installed: MP4 can be written")
def test_mp4_without_ffmpeg_is_refused_before_the_run(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "paper", "--out", str(out), "--animate", "mp4"]) == 1
    assert "ffmpeg" in capsys.readouterr().err
    assert not out.exists(), "nothing written: the run did not start"


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"cranepy {cranepy.__version__}"


def test_sweep_metrics_on_the_function():
    assert "residual_theta2" in cranepy.sweep.METRICS and "peak_theta1" in cranepy.sweep.METRICS


def test_drive_legend_names_velocities_in_mathtext(short_run):
    fig = fig_drive(short_run)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    plt.close(fig)
    assert labels == [r"$\dot\varphi$ (slewing)", r"$\dot\Phi$ (rotator)"]


def test_a_partial_joint_table_keeps_the_other_fields(tmp_path):
    p = tmp_path / "partial.toml"
    p.write_text("[joints.P]\nstatic = 0.4\nkinetic = 0.25\n")
    sc = Scenario.from_toml(p)
    assert (sc.joints["P"].static, sc.joints["P"].kinetic) == (0.4, 0.25)
    assert sc.joints["P"].journal_radius == PAPER.joints["P"].journal_radius == 0.04
    assert sc.joints["omega"] == PAPER.joints["omega"]


def test_replace_with_friction_of_one_joint_keeps_the_others():
    sc = PAPER.replace(joints={"P": Friction(static=0.4, kinetic=0.25, journal_radius=0.04, ring_outer_radius=0.05)})
    assert sc.joints["P"].static == 0.4 and sc.joints["omega"] == PAPER.joints["omega"]
    assert list(sc.joints) == ["omega", "P", "Q"] and sc.rotation == PAPER.rotation


def test_one_body_file_message_reads_well(tmp_path):
    p = tmp_path / "one.toml"
    p.write_text("[[bodies]]\ndims = [0.1, 0.15, 1.0]\ndensity = 7700.0\n")
    with pytest.raises(ScenarioError) as e:
        Scenario.from_toml(p)
    msg = str(e.value)
    assert msg.count("bodies:") == 1 and "cranepy." not in msg, msg
    assert f"{p}:1: bodies: one joint per body expected: 1 body, 3 joints" in msg, msg


def test_too_many_rows_names_t_end_output_step_and_max_rows():
    with pytest.raises(ScenarioError) as e:
        Scenario(t_end=1e9).validate()
    msg = str(e.value)
    assert all(w in msg for w in ("t_end = 1000000000 s", "output_step", "max_rows")), msg


def test_initial_event_is_from_the_mode_it_decides(short_run):
    initial = short_run.events.filter(short_run.events["kind"] == "initial")
    assert initial.height == 2
    assert initial["from"].to_list() == initial["to"].to_list() == ["stick", "stick"]


def test_time_to_rest_is_null_while_the_chain_moves():
    still_moving = cranepy.simulate(Scenario.paper(t_end=8.0)).summary()
    assert still_moving["time_to_rest"] is None
    described = cranepy.metrics(PAPER).filter(cranepy.metrics(PAPER)["name"] == "time_to_rest")["description"][0]
    assert "null" in described
