"""3-D views: the geometry rebuilt from the table's angles against the engine's own points, the
figure, and the animation files."""

from __future__ import annotations

import io

import numpy as np
import pytest
from matplotlib import animation
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from PIL import Image

import cranepy
from cranepy import view3d
from cranepy.scenario import PAPER_BODIES


@pytest.fixture(scope="module")
def paper12() -> cranepy.Result:
    return cranepy.simulate(cranepy.Scenario.paper(t_end=12.0))


@pytest.fixture(scope="module")
def tilted() -> cranepy.Result:
    """Nonzero initial angles and rates, φ(0) and Φ(0), slewing and rotating: every rotation
    of the chain is far from the identity."""
    sc = cranepy.Scenario.paper(t_end=4.0, phi0=0.7, Phi0=-1.1,
                                initial={"theta1": 0.3, "theta2": -0.4, "dtheta1": 0.5, "dtheta2": -0.2},
                                slew=cranepy.Trapezoid(start=0.5, end=3.0, peak=0.4, ramp=0.5),
                                rotation=cranepy.Trapezoid(start=1.0, end=3.5, peak=-0.6, ramp=0.5))
    return cranepy.simulate(sc)


@pytest.fixture(scope="module")
def short() -> cranepy.Result:
    return cranepy.simulate(cranepy.Scenario.paper(t_end=2.0, output_step=0.05))


def _point(r: cranepy.Result, key: str, row: int) -> np.ndarray:
    return np.array([r.table[f"{key}_{a}"][row] for a in "xyz"])


@pytest.mark.parametrize("name", ["paper12", "tilted"])
def test_boxes_match_engine_points(name: str, request: pytest.FixtureRequest) -> None:
    r = request.getfixturevalue(name)
    t_end = r.table["t"][-1]
    assert np.ptp(r.table["theta1"].to_numpy()) > 0.01 and np.ptp(r.table["theta2"].to_numpy()) > 0.01
    for t in np.linspace(0.0, t_end, 25):
        boxes = view3d.chain_boxes(r, t)
        row = view3d.nearest_row(r, t)
        assert len(boxes) == 3 and all(b.shape == (8, 3) for b in boxes)
        for i, key in enumerate(("C1", "C2", "C3")):
            np.testing.assert_allclose(boxes[i].mean(axis=0), _point(r, key, row), rtol=0, atol=1e-9)
        omega, p, q = (_point(r, k, row) for k in ("Omega", "P", "Q"))
        # joint faces: bottom of body I and top of body II at P; bottom of II and top of III at Q
        np.testing.assert_allclose(boxes[0][4:].mean(axis=0), omega, rtol=0, atol=1e-9)
        np.testing.assert_allclose(boxes[0][:4].mean(axis=0), p, rtol=0, atol=1e-9)
        np.testing.assert_allclose(boxes[1][4:].mean(axis=0), p, rtol=0, atol=1e-9)
        np.testing.assert_allclose(boxes[1][:4].mean(axis=0), q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(boxes[2][4:].mean(axis=0), q, rtol=0, atol=1e-9)


def test_boxes_are_rigid_with_the_dims(tilted: cranepy.Result) -> None:
    """Edges of each box have the body's dimensions, at right angles (a rotation, not a skew)."""
    for t in (0.0, 1.7, 4.0):
        for body, box in zip(PAPER_BODIES, view3d.chain_boxes(tilted, t)):
            ex, ey, ez = box[1] - box[0], box[3] - box[0], box[4] - box[0]
            np.testing.assert_allclose([np.linalg.norm(ex), np.linalg.norm(ey), np.linalg.norm(ez)], body.dims, atol=1e-12)
            assert abs(ex @ ey) < 1e-12 and abs(ex @ ez) < 1e-12 and abs(ey @ ez) < 1e-12
            assert np.linalg.det(np.stack([ex, ey, ez])) > 0  # right-handed


def test_log_rotation_against_an_off_axis_centre() -> None:
    """The centre of a cuboid lies on the rotator axis, so it cannot see Φ; a log given by mass
    properties with its centre off that axis does: R₃ = R₂Rz(Φ) must put it where the engine
    does. Custom joint offsets check P and Q."""
    log = cranepy.Body(mass=600.0, centre=(0.4, 0.1, -0.3),
                       inertia=((20.0, 0.0, 0.0), (0.0, 480.0, 0.0), (0.0, 0.0, 480.0)), length=0.6)
    sc = cranepy.Scenario.paper(t_end=10.0, bodies=(PAPER_BODIES[0], PAPER_BODIES[1], log),
                                joint_p=(0.02, 0.01, -1.0), joint_q=(0.0, 0.03, -0.9), phi0=0.3, Phi0=0.5,
                                initial={"theta1": 0.2, "theta2": 0.1})
    r = cranepy.simulate(sc)
    origins, rots = view3d.chain_frames(r, slice(None))
    table = lambda k: np.stack([r.table[f"{k}_{a}"].to_numpy() for a in "xyz"], -1)  # noqa: E731
    np.testing.assert_allclose(origins[:, 1], table("P"), rtol=0, atol=1e-9)
    np.testing.assert_allclose(origins[:, 2], table("Q"), rtol=0, atol=1e-9)
    c3 = origins[:, 2] + np.einsum("nij,j->ni", rots[:, 2], np.array(log.centre))
    np.testing.assert_allclose(c3, table("C3"), rtol=0, atol=1e-9)
    # a body given by mass properties is drawn as a thin 0.1 × 0.1 × length box
    box = view3d.chain_boxes(r, 5.0)[2]
    np.testing.assert_allclose([np.linalg.norm(box[1] - box[0]), np.linalg.norm(box[3] - box[0]),
                                np.linalg.norm(box[4] - box[0])], [0.1, 0.1, 0.6], atol=1e-12)


def test_nearest_row_and_range(paper12: cranepy.Result) -> None:
    assert view3d.nearest_row(paper12, 5.004) == 500
    assert view3d.nearest_row(paper12, 12.0) == paper12.table.height - 1
    with pytest.raises(ValueError, match="outside the run"):
        view3d.chain_boxes(paper12, 20.0)
    with pytest.raises(ValueError, match="outside the run"):
        view3d.chain_boxes(paper12, float("nan"))


def test_fig_chain_3d_draws_every_body_at_every_instant(paper12: cranepy.Result) -> None:
    times = (0.0, 5.0, 8.5, 12.0)
    fig = view3d.fig_chain_3d(paper12, times=times)
    ax = fig.axes[0]
    polys = [c for c in ax.collections if isinstance(c, Poly3DCollection)]
    assert len(polys) == 3 * len(times)
    assert sorted(p.get_gid() for p in polys) == sorted((i, t) for i in range(3) for t in times)
    fig.canvas.draw()  # projects the 3-D faces
    assert all(len(p.get_paths()) == 6 for p in polys)  # six faces each
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("X [m]", "Y [m]", "Z [m]")
    assert ax.get_title()
    # equal scale: the box aspect is proportional to the axis ranges
    ranges = np.array([np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()), np.ptp(ax.get_zlim())])
    aspect = np.asarray(ax.get_box_aspect())
    np.testing.assert_allclose(aspect / aspect[0], ranges / ranges[0], rtol=1e-6)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "chain at t = 8.50 s" in labels and any("C₃" in s for s in labels)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    assert buf.tell() > 10_000


def test_fig_chain_3d_default_instants(paper12: cranepy.Result, tilted: cranepy.Result) -> None:
    # start, mid slew (5 s), mid rotation (8.5 s), end
    assert view3d._default_times(paper12) == (0.0, 5.0, 8.5, 12.0)
    fig = view3d.fig_chain_3d(tilted)
    assert len([c for c in fig.axes[0].collections if isinstance(c, Poly3DCollection)]) == 3 * 4


def test_animate_writes_a_gif(short: cranepy.Result, tmp_path) -> None:
    path = view3d.animate(short, tmp_path / "run.gif", fps=10, every=4)
    assert path == tmp_path / "run.gif" and path.stat().st_size > 1000
    with Image.open(path) as im:
        assert im.n_frames == len(range(0, short.table.height, 4))  # the last row is one of them
        assert im.size == (576, 504)
        first = np.asarray(im.convert("RGB")).copy()
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"))
        assert (first != last).any()  # the time label and the traces change


def test_animate_frame_count_from_duration(short: cranepy.Result, tmp_path) -> None:
    path = view3d.animate(short, tmp_path / "run.gif", fps=5, duration=1.0, dpi=40)
    with Image.open(path) as im:
        assert im.n_frames == 5


@pytest.mark.skipif(animation.writers.is_available("ffmpeg"), reason="ffmpeg is installed")
def test_mp4_without_ffmpeg_is_a_clear_error(short: cranepy.Result, tmp_path) -> None:
    with pytest.raises(RuntimeError, match=r"ffmpeg.*\.gif"):
        view3d.animate(short, tmp_path / "run.mp4")
    assert not (tmp_path / "run.mp4").exists()


def test_mp4_writer_pipes_whole_frames(short: cranepy.Result) -> None:
    """The MP4 path, without ffmpeg: each grabbed frame is the canvas, width × height × RGBA."""
    rows = np.array([0, 10, 20])
    anim = view3d._Animator(short, rows, fps=10, dpi=40)
    try:
        writer = view3d._Mp4Writer(fps=10)
        writer.fig = anim.fig

        class Sink:
            stdin = io.BytesIO()

        writer._proc = Sink()
        anim.render(1)
        writer.grab_frame()
        w, h = anim.fig.canvas.get_width_height()
        assert Sink.stdin.tell() == w * h * 4
    finally:
        anim.close()


def test_save_frames(short: cranepy.Result, tmp_path) -> None:
    paths = view3d.save_frames(short, tmp_path, [0.0, 1.0, 2.0], dpi=50)
    assert [p.name for p in paths] == ["frame_000.00.png", "frame_001.00.png", "frame_002.00.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
