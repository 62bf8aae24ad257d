"""Exceptions of cranepy. Every error the engine reports is one of these (mapped from the Rust
error enums in ``rust/src/python/errors.rs``)."""

from __future__ import annotations

from typing import Any


class CraneError(Exception):
    """Base class of every cranepy error."""


class ScenarioError(CraneError, ValueError):
    """A scenario field is invalid. ``field`` is its path (``bodies[2].density``), ``value``
    the value given (None when the problem is not one number)."""

    def __init__(self, message: str, field: str | None = None, value: Any = None) -> None:
        super().__init__(message)
        self.field = field
        self.value = value


class IntegrationError(CraneError, RuntimeError):
    """A run failed part-way. ``time`` is where [s], ``cause`` a short code
    (``step_size_too_small``, ``friction_loop``, ``non_finite``, ``singular_mass_matrix``,
    ``event_storm``, ``step_limit``), and ``partial`` the :class:`cranepy.Result` up to there
    (its table, events, stats and summary)."""

    def __init__(self, message: str, time: float | None = None, cause: str | None = None,
                 state: dict[str, float] | None = None, partial_data: Any = None) -> None:
        super().__init__(message)
        self.time = time
        self.cause = cause
        #: The last accepted state before the failure: ``t`` [s], ``theta1``, ``theta2`` [rad],
        #: ``dtheta1``, ``dtheta2`` [rad/s].
        self.state = dict(state or {})
        self.partial_data = partial_data
        self.partial: Any = None


class CraneWarning(UserWarning):
    """Base class of every cranepy warning."""


class MetricWarning(CraneWarning):
    """A summary metric is null because the run does not determine it, for a reason the user
    can act on: a residual swing whose run ends before, or too soon after, the drives stop (the
    message names the metrics, the window and the t_end that determines them)."""


class InternalError(CraneError, RuntimeError):
    """The engine hit an internal error (a bug, not bad input): please report it with the
    scenario. No Rust panic reaches Python as anything else."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped a run or a sweep. A ``KeyboardInterrupt``, so that
    ``except KeyboardInterrupt`` and the interpreter treat it as one; ``time`` is where the run
    was [s] (None for a sweep) and ``partial`` the results so far: for a run the
    :class:`cranepy.Result` up to there (its table, events, stats and summary); for a sweep its
    frame of the rows finished (run to their end or failed), in input order, as the whole sweep
    would have given them (with ``tables=True`` the pair of that frame and its Results)."""

    def __init__(self, message: str = "interrupted", time: float | None = None, cause: str | None = None,
                 state: dict[str, float] | None = None, partial_data: Any = None) -> None:
        super().__init__(message)
        self.time = time
        self.partial_data = partial_data
        self.partial: Any = None


class CorrelationWarning(CraneWarning):
    """:func:`cranepy.fit`: the data cannot separate some of the fitted parameters: their
    estimates are correlated beyond ``cranepy.fit.CORRELATION_LIMIT``, or the Jacobian is
    singular (a parameter the data do not see at all), or the sum of squares is flat or kinked
    at the estimate. A property of the record (what it can tell), not of the fit."""


class LocalMinimumWarning(CraneWarning):
    """:func:`cranepy.fit` stopped in a local minimum: its residual is not the measurement
    noise (not white: its sample-to-sample differences show a noise level well below its rms).
    ``FitResult.converged`` is False; the estimates are not the best fit. A property of the
    fit, not of the record: a larger ``search=``, other bounds or a better first guess may find
    the right basin (or the model lacks an effect the record shows)."""


__all__ = ["CorrelationWarning", "CraneError", "CraneWarning", "IntegrationError", "InternalError", "Interrupted",
           "LocalMinimumWarning", "MetricWarning", "ScenarioError"]
