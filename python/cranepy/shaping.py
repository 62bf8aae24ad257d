"""Input shapers (Singer and Seering; Singhose; docs/model.md): trains of impulses that, convolved
with a velocity command, leave a mode of the chain without residual vibration.

For a mode of natural frequency ω_n [rad/s] and damping ratio ζ: ``ω_d = ω_n·√(1 − ζ²)``,
``K = exp(−ζπ/√(1 − ζ²))``, half period ``t₂ = π/ω_d``; impulse amplitudes A_i at times t_i:

- ZV: A = (1, K)/(1 + K), t = (0, t₂)
- ZVD: A = (1, 2K, K²)/(1 + K)², t = (0, t₂, 2t₂)
- EI (tolerable residual V, default 0.05; the undamped form): A = ((1 + V)/4, (1 − V)/2,
  (1 + V)/4), t = (0, t₂, 2t₂)

Several modes: convolve their shapers (:meth:`Shaper.convolve`). The shaped command
``u_s(t) = Σ_i A_i·u(t − t_i)`` of a velocity trapezoid is piecewise linear with corners at every
shifted corner: :meth:`Shaper.apply` returns it exactly as a :class:`cranepy.Linear` profile,
whose corners the integrator lands on; the amplitudes sum to 1, so the shaped move ends at the
same position. :meth:`Shaper.sensitivity` is the residual vibration of an undamped mode of
frequency ω, ``V(ω) = |Σ_i A_i·e^{iωt_i}|``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import polars as pl

from .exceptions import ScenarioError
from .scenario import Constant, Linear, Profile, Trapezoid


@dataclass(frozen=True)
class Shaper:
    """Impulses of amplitudes ``amplitudes`` (summing to 1) at ``times`` [s] (from 0)."""

    times: tuple[float, ...]
    amplitudes: tuple[float, ...]

    @property
    def duration(self) -> float:
        """How much longer a shaped move takes [s]: the last impulse's time."""
        return float(self.times[-1])

    def convolve(self, other: Shaper) -> Shaper:
        """The shaper of both (a multi-mode shaper): every pair of impulses, times added,
        amplitudes multiplied; coincident times merged."""
        merged: dict[float, float] = {}
        for ta, aa in zip(self.times, self.amplitudes):
            for tb, ab in zip(other.times, other.amplitudes):
                key = round(ta + tb, 12)
                merged[key] = merged.get(key, 0.0) + aa * ab
        times = sorted(merged)
        return Shaper(tuple(times), tuple(merged[t] for t in times))

    def sensitivity(self, frequencies: np.ndarray | list[float]) -> np.ndarray:
        """Residual vibration V(ω) of an undamped mode at each angular frequency ω [rad/s]
        (1: as unshaped, 0: none)."""
        w = np.asarray(frequencies, dtype=float)[..., None]
        return np.abs((np.asarray(self.amplitudes) * np.exp(1j * w * np.asarray(self.times))).sum(-1))

    def apply(self, profile: Profile) -> Linear | Constant:
        """The shaped profile ``Σ_i A_i·u(t − t_i)``, exactly (a :class:`Trapezoid` or
        :class:`Linear` becomes a :class:`Linear` with a corner at every shifted corner; a
        :class:`Constant` stays as it is)."""
        if isinstance(profile, Constant):
            return profile
        if isinstance(profile, Trapezoid):
            ts, te, v, r = (float(profile.start), float(profile.end), float(profile.peak), float(profile.ramp))
            corners, values = [ts, ts + r, te - r, te], [0.0, v, v, 0.0]
        elif isinstance(profile, Linear):
            corners, values = [float(t) for t in profile.times], [float(x) for x in profile.values]
        else:
            raise ScenarioError(f"shaping: a Trapezoid, Linear or Constant profile expected, got "
                                f"{type(profile).__name__}", field="profile")
        times = sorted({round(c + ti, 12) for c in corners for ti in self.times})
        shaped = [sum(a * float(np.interp(t - ti, corners, values)) for ti, a in zip(self.times, self.amplitudes))
                  for t in times]
        return Linear(times=tuple(times), values=tuple(shaped))


#: A mode as :func:`cranepy.modes` gives it: a row (a mapping with ``frequency`` [Hz] and
#: ``damping_ratio``) or a frame of rows (one shaper per row, convolved: a multi-mode shaper).
ModeSpec = float | Mapping[str, Any] | pl.DataFrame


def _design(frequency: ModeSpec, damping_ratio: float | None, one: Callable[[float, float], Shaper]) -> Shaper:
    """The shaper ``one(f, ζ)`` of a frequency, a row of :func:`cranepy.modes`, or every row of
    its frame convolved (a row's own damping ratio unless ``damping_ratio`` is given)."""
    if isinstance(frequency, pl.DataFrame):
        if frequency.height == 0:
            raise ScenarioError("modes: a frame with at least one mode expected", field="frequency")
        rows = frequency.iter_rows(named=True)
        shaper = _design(next(rows), damping_ratio, one)
        for row in rows:
            shaper = shaper.convolve(_design(row, damping_ratio, one))
        return shaper
    if isinstance(frequency, Mapping):
        if "frequency" not in frequency:
            raise ScenarioError(f"mode row {dict(frequency)!r}: a 'frequency' [Hz] expected (a row of "
                                "cranepy.modes)", field="frequency")
        zeta = frequency.get("damping_ratio", 0.0) if damping_ratio is None else damping_ratio
        return one(float(frequency["frequency"]), float(zeta))
    return one(frequency, 0.0 if damping_ratio is None else damping_ratio)


def _mode(frequency: float, damping_ratio: float) -> tuple[float, float]:
    if isinstance(frequency, bool) or not isinstance(frequency, (int, float)):
        raise ScenarioError(f"frequency = {frequency!r}: a natural frequency > 0 Hz, a row of cranepy.modes or "
                            "its frame expected", field="frequency", value=frequency)
    if not (math.isfinite(frequency) and frequency > 0):
        raise ScenarioError(f"frequency = {frequency!r}: a natural frequency > 0 Hz expected", field="frequency",
                            value=frequency)
    if not (math.isfinite(damping_ratio) and 0 <= damping_ratio < 1):
        raise ScenarioError(f"damping_ratio = {damping_ratio!r}: 0 ≤ ζ < 1 expected", field="damping_ratio",
                            value=damping_ratio)
    root = math.sqrt(1.0 - damping_ratio**2)
    t2 = math.pi / (2.0 * math.pi * frequency * root)
    return t2, math.exp(-damping_ratio * math.pi / root)


def _zv(frequency: float, damping_ratio: float) -> Shaper:
    t2, k = _mode(frequency, damping_ratio)
    return Shaper((0.0, t2), (1.0 / (1.0 + k), k / (1.0 + k)))


def _zvd(frequency: float, damping_ratio: float) -> Shaper:
    t2, k = _mode(frequency, damping_ratio)
    d = (1.0 + k) ** 2
    return Shaper((0.0, t2, 2.0 * t2), (1.0 / d, 2.0 * k / d, k * k / d))


def zv(frequency: ModeSpec, damping_ratio: float | None = None) -> Shaper:
    """Zero vibration: two impulses, for a mode of ``frequency`` [Hz] and ``damping_ratio``
    (default 0), or for a row of :func:`cranepy.modes` (its frequency and damping ratio), or
    for every row of its frame (convolved)."""
    return _design(frequency, damping_ratio, _zv)


def zvd(frequency: ModeSpec, damping_ratio: float | None = None) -> Shaper:
    """Zero vibration and derivative: three impulses, robust to an error in the frequency
    (arguments as :func:`zv`)."""
    return _design(frequency, damping_ratio, _zvd)


def ei(frequency: ModeSpec, damping_ratio: float | None = None, residual: float = 0.05) -> Shaper:
    """Extra insensitive (the undamped form): three impulses, residual vibration ≤ ``residual``
    at the design frequency, over a wider band than ZVD (arguments as :func:`zv`)."""
    if not 0 <= residual < 1:
        raise ScenarioError(f"residual = {residual!r}: 0 ≤ V < 1 expected", field="residual", value=residual)
    v = residual

    def one(f: float, zeta: float) -> Shaper:
        t2, _ = _mode(f, zeta)
        return Shaper((0.0, t2, 2.0 * t2), ((1.0 + v) / 4.0, (1.0 - v) / 2.0, (1.0 + v) / 4.0))

    return _design(frequency, damping_ratio, one)
