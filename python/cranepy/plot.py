"""Figures of a run, in one style: the paper's Figs. 5–9, friction moments, reactions and the
stick/slip timeline. Every axis carries its quantity and unit."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .results import Result

STYLE = {
    "figure.figsize": (7.0, 4.2),
    "figure.dpi": 120,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 10,
    "legend.frameon": False,
    "savefig.bbox": "tight",
}

POINTS = (("Omega", "Ω (boom tip)"), ("C1", "C₁ (link)"), ("C2", "C₂ (gripper)"), ("C3", "C₃ (load)"))


def _col(r: "Result", name: str) -> np.ndarray:
    return r.table[name].to_numpy()


def _against_time(r: "Result", series: tuple[tuple[str, str], ...], ylabel: str, title: str) -> "Figure":
    """Columns (name, legend label) against time on one axis."""
    fig, ax = plt.subplots()
    t = _col(r, "t")
    for name, label in series:
        ax.plot(t, _col(r, name), label=label)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    return fig


def fig_drive(r: "Result") -> "Figure":
    """Fig. 5: the kinematic forcing, φ̇ and Φ̇ against time."""
    return _against_time(r, (("dphi", "φ̇ (slewing)"), ("dPhi", "Φ̇ (rotator)")),
                         "angular velocity [rad/s]", "Kinematic forcing (paper Fig. 5)")


def fig_angles(r: "Result") -> "Figure":
    """Fig. 6: the response θ₁, θ₂ against time."""
    return _against_time(r, (("theta1", "θ₁ (joint Ω)"), ("theta2", "θ₂ (joint P)")),
                         "angle [rad]", "Generalized coordinates (paper Fig. 6)")


def _projection(r: "Result", second: str, title: str) -> "Figure":
    fig, ax = plt.subplots(figsize=(6.0, 5.5))
    for key, label in POINTS:
        x, y = _col(r, f"{key}_x"), _col(r, f"{key}_{second}")
        ax.plot(x, y, label=label)
        ax.plot(x[:1], y[:1], "o", color=ax.lines[-1].get_color(), ms=4)
    ax.set_xlabel("X [m]")
    ax.set_ylabel(f"{second.upper()} [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return fig


def fig_oxy(r: "Result") -> "Figure":
    """Fig. 7: OXY projection of the trajectories of C₁, C₂, C₃ and Ω (dots: start)."""
    return _projection(r, "y", "OXY projection of the trajectories (paper Fig. 7)")


def fig_oxz(r: "Result") -> "Figure":
    """Fig. 8: OXZ projection of the trajectories."""
    return _projection(r, "z", "OXZ projection of the trajectories (paper Fig. 8)")


def fig_energy(r: "Result") -> "Figure":
    """Fig. 9: total energy; below it the balance E − E(0) against the works and the residual."""
    fig, (ax, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 6.0), height_ratios=(2, 1))
    t = _col(r, "t")
    e = _col(r, "E")
    wd, wf = _col(r, "W_drive"), _col(r, "W_friction")
    ax.plot(t, e, label="E = E_K + E_P")
    ax.set_ylabel("total energy E [J]")
    ax.set_title("Total energy of the system (paper Fig. 9)")
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.legend()
    ax2.plot(t, e - e[0], label="E − E(0)")
    ax2.plot(t, wd, "--", label="W_drive")
    ax2.plot(t, wf, ":", label="W_friction")
    ax2.plot(t, e - e[0] - wd - wf, label="residual E − E(0) − W_drive − W_friction")
    ax2.set_xlabel("time t [s]")
    ax2.set_ylabel("energy [J]")
    ax2.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def fig_friction(r: "Result") -> "Figure":
    """Friction moments M_f1 (Ω), M_f2 (P) against time."""
    return _against_time(r, (("M_f1", "M_f1 (joint Ω)"), ("M_f2", "M_f2 (joint P)")),
                         "friction moment [N·m]", "Friction moments")


def fig_reactions(r: "Result") -> "Figure":
    """Reaction magnitudes at Ω and P: radial |R⊥| and axial F·e."""
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 5.5))
    t = _col(r, "t")
    for ax, key, name in ((a1, "Omega", "Ω"), (a2, "P", "P")):
        ax.plot(t, _col(r, f"F_{key}_radial"), label=f"radial |R⊥| at {name}")
        ax.plot(t, _col(r, f"F_{key}_axial"), label=f"axial F·e at {name}")
        ax.set_ylabel("force [N]")
        ax.legend(fontsize=8)
    a1.set_title("Joint reactions")
    a2.set_xlabel("time t [s]")
    return fig


def fig_stick_slip(r: "Result") -> "Figure":
    """Stick/slip timeline per joint: bars where each mode holds."""
    fig, ax = plt.subplots(figsize=(7.0, 2.6))
    t = _col(r, "t")
    colors = {"stick": "tab:red", "slip+": "tab:blue", "slip-": "tab:cyan"}
    for row, (col, name) in enumerate((("mode1", "Ω"), ("mode2", "P"))):
        modes = r.table[col].cast(str).to_list()
        start = 0
        for i in range(1, len(modes) + 1):
            if i == len(modes) or modes[i] != modes[start]:
                if modes[start] is not None:
                    end = t[i] if i < len(modes) else t[-1]
                    ax.barh(row, end - t[start], left=t[start], color=colors[modes[start]], height=0.6)
                start = i
    ax.set_yticks([0, 1], ["joint Ω", "joint P"])
    ax.set_xlabel("time t [s]")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colors.values()]
    ax.legend(handles, list(colors), ncol=3, loc="lower right", bbox_to_anchor=(1.0, 1.02), fontsize=8)
    ax.set_title("Stick/slip timeline", loc="left")
    ax.grid(False)
    return fig


FIGURES = {
    "fig5_drive": fig_drive,
    "fig6_angles": fig_angles,
    "fig7_oxy": fig_oxy,
    "fig8_oxz": fig_oxz,
    "fig9_energy": fig_energy,
}
FRICTION_FIGURES = {
    "friction_moments": fig_friction,
    "reactions": fig_reactions,
    "stick_slip": fig_stick_slip,
}


def save_figures(r: "Result", out: Path, names: list[str] | None = None) -> list[Path]:
    """Draw the figures (all by default; friction ones only with friction) as PNG into
    ``out``; returns the paths. Names: fig5_drive, fig6_angles, fig7_oxy, fig8_oxz,
    fig9_energy, reactions, chain_3d (3-D view at chosen instants), friction_moments,
    stick_slip."""
    from .view3d import fig_chain_3d

    out.mkdir(parents=True, exist_ok=True)
    figures = dict(FIGURES)
    figures["reactions"] = fig_reactions
    figures["chain_3d"] = fig_chain_3d
    if r.scenario.friction:
        figures.update(FRICTION_FIGURES)
    if names is not None:
        unknown = set(names) - set(figures)
        if unknown:
            raise ValueError(f"unknown figures {sorted(unknown)}; available: {sorted(figures)}")
        figures = {k: figures[k] for k in names}
    paths = []
    with plt.rc_context(STYLE):
        for name, make in figures.items():
            fig = make(r)
            path = out / f"{name}.png"
            fig.savefig(path)
            plt.close(fig)
            paths.append(path)
    return paths
