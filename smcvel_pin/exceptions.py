"""The project's exceptions: one tree rooted at :class:`SmcvelError`.

Every error raised on purpose by smcvel-pin derives from :class:`SmcvelError`, so a
caller can catch them all at once. Input errors also derive from :class:`ValueError`
(or :class:`LookupError` / :class:`FileNotFoundError`), so generic handlers keep working.
Messages name the offending value and what is allowed, e.g.
``q has 2 entries, the model has nq = 3``.
"""

from __future__ import annotations

from typing import Any


class SmcvelError(Exception):
    """Root of every error raised by smcvel-pin."""


class InvalidInputError(SmcvelError, ValueError):
    """A value given by the caller is not allowed (wrong sign, not finite, unknown name...)."""


class DimensionError(InvalidInputError):
    """An array has the wrong number of entries for the model or the controller."""


class ModelNotFoundError(SmcvelError, FileNotFoundError):
    """A URDF file, or a robot shipped by example-robot-data, could not be found."""


class UnknownNameError(InvalidInputError, LookupError):
    """A name (robot, law, switching function, drive, integrator...) is not a known one."""


class LogFormatError(SmcvelError, ValueError):
    """A saved simulation log could not be read back."""


class StudyError(InvalidInputError):
    """A robustness study is not valid: its file, a parameter, a range, a distribution, a
    controller, its output folder or its scheduler (see :mod:`smcvel_pin.studies`)."""


class SchedulerUnavailableError(StudyError):
    """A Dask scheduler address did not answer (or is not a scheduler address)."""


class SimulationDivergedError(SmcvelError, RuntimeError):
    """The closed loop blew up: a state became non-finite or ran away.

    Attributes:
        time: simulated time of the first bad step in [s].
        joint: index of the first offending joint (0-based).
        joint_name: that joint's name in the model.
        quantity: which state went bad ("velocity", "position", "current").
        value: the offending value.
        result: what had been recorded up to the failure (a ``SimulationResult``), so the
            run can still be inspected and plotted.
    """

    def __init__(
        self,
        message: str,
        *,
        time: float,
        joint: int,
        joint_name: str,
        quantity: str,
        value: float,
        result: Any = None,
    ) -> None:
        super().__init__(message)
        self.time = time
        self.joint = joint
        self.joint_name = joint_name
        self.quantity = quantity
        self.value = value
        self.result = result


__all__ = [
    "DimensionError",
    "InvalidInputError",
    "LogFormatError",
    "ModelNotFoundError",
    "SchedulerUnavailableError",
    "SimulationDivergedError",
    "SmcvelError",
    "StudyError",
    "UnknownNameError",
]
