"""The project's exceptions: one tree rooted at :class:`SmcvelError`.

Every error raised on purpose by smcvel-pin derives from :class:`SmcvelError`, so a
caller can catch them all at once. Input errors also derive from :class:`ValueError`
(or :class:`LookupError`, :class:`TypeError` for a misspelt keyword, :class:`OSError` for an
output that cannot be written, :class:`FileNotFoundError`), so generic handlers keep working.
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


class UnknownKeywordError(UnknownNameError, TypeError):
    """A keyword argument that the function or class does not take (a misspelt ``delt=``);
    the message lists the valid names. Also a :class:`TypeError`, what Python raises."""


class ModelError(InvalidInputError):
    """A robot model is not physical (a link's mass or inertia) or not supported (a floating
    base, a joint with more than one degree of freedom); the message names the link or joint."""


class OutputPathError(InvalidInputError, OSError):
    """A file or folder to write cannot be written: a folder where a file name is expected,
    a file where a folder is, a read-only folder (raised before any work starts), or the
    system refused a write (disk full...). Also an :class:`OSError`."""


class ForeignFileError(InvalidInputError):
    """A file given to a command belongs to something else: a design made for another robot
    or uncertainty set, a study part of another study, a log of another robot. The message
    names the file, what it belongs to and the way out (the right file, or a flag)."""


class DamagedFileError(InvalidInputError):
    """A file cannot be read whole (truncated, not of its format); the message names it and
    what is wrong."""


class LogTooLargeError(InvalidInputError):
    """A run's log would not fit in the memory available; the message gives the estimate."""


class LogFormatError(SmcvelError, ValueError):
    """A saved simulation log could not be read back."""


class Terminated(KeyboardInterrupt):
    """SIGTERM (``kill``, a batch scheduler, a container stop) during a study, raised where
    Ctrl-C raises :class:`KeyboardInterrupt` and handled the same way (finished rows saved,
    workers stopped); the command line then exits with status 143 (128 + 15)."""


class SmcvelWarning(UserWarning):
    """Root of the warnings of smcvel-pin (the command line prints them as one line)."""


class DamagedFileWarning(SmcvelWarning):
    """A damaged file was set aside (a study part moved to ``rows/damaged/``)."""


class ModelWarning(SmcvelWarning):
    """A robot model loads, but with something the user should know (a moving link without
    ``<inertial>``, taken as massless); the message names the link."""


class JitUnavailableWarning(SmcvelWarning):
    """numba is not installed: a compiled law (:class:`~smcvel_pin.control.CompiledLaw`)
    runs on the Python (or hybrid) loop."""


class CompiledLawError(InvalidInputError):
    """A law cannot be wrapped or compiled (its signature, sizes, fastmath, a numba typing
    error), or it returned a nonzero code or something that is not a code."""


class StudyError(InvalidInputError):
    """A robustness study is not valid: its file, a parameter, a range, a distribution, a
    controller, its output folder or its scheduler (see :mod:`smcvel_pin.studies`)."""


class ForeignPartError(StudyError, ForeignFileError):
    """A file in a study's ``rows/`` is not one of its parts (another study's fingerprint,
    other columns)."""


class DamagedStudyFileError(StudyError, DamagedFileError):
    """A file of a study's folder cannot be read: its study.json, or a part when the rows
    are read for a report (a resume sets damaged parts aside)."""


class SchedulerUnavailableError(StudyError):
    """A Dask scheduler address did not answer (or is not a scheduler address)."""


class DesignFileError(InvalidInputError):
    """A file given as a design is not one (not JSON, another format, fields missing)."""


class DamagedDesignError(DesignFileError, DamagedFileError):
    """A design file that cannot be read whole (truncated, edited into invalid JSON)."""


class ForeignDesignError(DesignFileError, ForeignFileError):
    """A design file made for another robot or uncertainty set than the run given it."""


class InapplicableOptionError(InvalidInputError):
    """A command-line option was given in a combination where it has no effect; the message
    names it and the reason."""


class InfeasibleDesignError(InvalidInputError):
    """No boundary layer meets the margins at this controller period (the message says
    which margin fails, by how much, and what would satisfy it)."""


class CommandShapeError(DimensionError):
    """A :class:`~smcvel_pin.control.Controller`'s ``compute`` returned a command of the
    wrong shape (the loop reports it as what the controller returned, not as something it
    raised)."""


class CommandValueError(InvalidInputError):
    """A :class:`~smcvel_pin.control.Controller`'s ``compute`` returned something that is not
    numbers (strings, booleans, objects); the loop reports it as what the controller
    returned."""


class ServerTimeoutError(SmcvelError, TimeoutError):
    """The meshcat server did not answer in time."""


class NativeUnavailableError(SmcvelError):
    """The native loop was asked for a run it cannot take (``loop="native"``): the extension
    is not built (no C++ compiler at install time) or a part of the run (a user's controller,
    a plant subclass...) has no native form; the message names the part and the reason."""


class SimulationStoppedError(SmcvelError, RuntimeError):
    """A run stopped before its end; the base of the errors below, which carry when and what
    had been recorded.

    Attributes:
        time: simulated time of the failure in [s].
        step: index of the integration step there (time = step × h).
        result: what had been recorded up to the failure (a ``SimulationResult``), so the
            run can still be inspected and plotted; None when it failed before the first step.
    """

    def __init__(self, message: str, *, time: float, step: int, result: Any = None) -> None:
        super().__init__(message)
        self.time = time
        self.step = step
        self.result = result

    def __reduce__(self) -> tuple[Any, ...]:
        # keyword-only attributes: pickled as state (a sweep's worker processes send them)
        return (_rebuild, (type(self), self.args, self.__dict__))


def _rebuild(cls: type[BaseException], args: tuple[Any, ...], state: dict[str, Any]) -> Any:
    error = cls.__new__(cls)
    error.args = args
    error.__dict__.update(state)
    return error


class ControllerFailedError(SimulationStoppedError):
    """The controller raised an exception (chained as ``__cause__``) or returned a command of
    the wrong size during a run."""


class CommandSizeError(ControllerFailedError, DimensionError):
    """The controller returned a command of the wrong size (or raised a
    :class:`DimensionError`) during a run; also a :class:`DimensionError`."""


class ReferenceFailedError(SimulationStoppedError):
    """The reference raised an exception (chained as ``__cause__``), gave a table of the
    wrong shape or a value that is not finite (NaN, inf) during a run."""


class SimulationDivergedError(SimulationStoppedError):
    """The closed loop blew up: a state became non-finite or ran away (beyond the limits of
    ``SimulationSettings``: max_speed, max_position, max_current, max_voltage).

    Attributes:
        time: simulated time of the first bad step in [s].
        step: index of that step.
        joint: index of the first offending joint (0-based).
        joint_name: that joint's name in the model.
        quantity: which record went bad ("velocity", "position", "current", "voltage",
            "command").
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
        step: int = -1,
    ) -> None:
        super().__init__(message, time=time, step=step, result=result)
        self.joint = joint
        self.joint_name = joint_name
        self.quantity = quantity
        self.value = value


__all__ = [
    "CommandShapeError",
    "CommandSizeError",
    "CompiledLawError",
    "ControllerFailedError",
    "CommandValueError",
    "DamagedDesignError",
    "DamagedFileError",
    "DamagedFileWarning",
    "DamagedStudyFileError",
    "DesignFileError",
    "DimensionError",
    "ForeignDesignError",
    "ForeignFileError",
    "ForeignPartError",
    "InapplicableOptionError",
    "InfeasibleDesignError",
    "InvalidInputError",
    "JitUnavailableWarning",
    "LogFormatError",
    "LogTooLargeError",
    "ModelError",
    "ModelNotFoundError",
    "ModelWarning",
    "NativeUnavailableError",
    "OutputPathError",
    "ReferenceFailedError",
    "SchedulerUnavailableError",
    "ServerTimeoutError",
    "SimulationDivergedError",
    "SimulationStoppedError",
    "SmcvelError",
    "SmcvelWarning",
    "StudyError",
    "Terminated",
    "UnknownKeywordError",
    "UnknownNameError",
]
