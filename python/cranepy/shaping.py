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
from dataclasses import dataclass

import numpy as np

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


def _mode(frequency: float, damping_ratio: float) -> tuple[float, float]:
    if not (math.isfinite(frequency) and frequency > 0):
        raise ScenarioError(f"frequency = {frequency!r}: a natural frequency > 0 Hz expected", field="frequency",
                            value=frequency)
    if not (math.isfinite(damping_ratio) and 0 <= damping_ratio < 1):
        raise ScenarioError(f"damping_ratio = {damping_ratio!r}: 0 ≤ ζ < 1 expected", field="damping_ratio",
                            value=damping_ratio)
    root = math.sqrt(1.0 - damping_ratio**2)
    t2 = math.pi / (2.0 * math.pi * frequency * root)
    return t2, math.exp(-damping_ratio * math.pi / root)


def zv(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero vibration: two impulses, for a mode of ``frequency`` [Hz] and ``damping_ratio``."""
    t2, k = _mode(frequency, damping_ratio)
    return Shaper((0.0, t2), (1.0 / (1.0 + k), k / (1.0 + k)))


def zvd(frequency: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero vibration and derivative: three impulses, robust to an error in the frequency."""
    t2, k = _mode(frequency, damping_ratio)
    d = (1.0 + k) ** 2
    return Shaper((0.0, t2, 2.0 * t2), (1.0 / d, 2.0 * k / d, k * k / d))


def ei(frequency: float, damping_ratio: float = 0.0, residual: float = 0.05) -> Shaper:
    """Extra insensitive (the undamped form): three impulses, residual vibration ≤ ``residual``
    at the design frequency, over a wider band than ZVD."""
    t2, _ = _mode(frequency, damping_ratio)
    if not 0 <= residual < 1:
        raise ScenarioError(f"residual = {residual!r}: 0 ≤ V < 1 expected", field="residual", value=residual)
    v = residual
    return Shaper((0.0, t2, 2.0 * t2), ((1.0 + v) / 4.0, (1.0 - v) / 2.0, (1.0 + v) / 4.0))
