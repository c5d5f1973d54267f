"""Reading a URDF into a Pinocchio model: the file's own checks first
(:func:`~smcvel_pin.model.checks.check_urdf_inertials`), then Pinocchio's parser, whose
reason for refusing a file (urdfdom writes it on the process' stderr, not in the
exception) is put into the :class:`~smcvel_pin.exceptions.ModelError`."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator

import pinocchio as pin

from ..exceptions import ModelError
from .checks import check_urdf_inertials


def parse_urdf(path: str, locked: tuple[str, ...] = ()) -> pin.Model:
    """The model of the URDF at ``path`` (``locked``: joints that will be locked, so a
    mimic joint among them is allowed); a :class:`ModelError` naming the file and the
    reason otherwise."""
    check_urdf_inertials(path, locked)
    error: Exception | None = None
    with _captured_stderr() as said:
        try:
            model = pin.buildModelFromUrdf(path)
        except (RuntimeError, ValueError) as exc:
            error = exc
    if error is None:
        if said():  # what the parser said on a success (warnings) is shown as it was
            sys.stderr.write("\n".join(said()) + "\n")
        return model
    # urdfdom writes its reason on the process' stderr (file descriptor 2), not in exc
    reason = "; ".join(x.strip() for x in said() if x.strip() and not x.strip().startswith("at "))
    raise ModelError(
        f"URDF file {path!r} could not be parsed: {error}" + (f" ({reason})" if reason else "")
    ) from error


@contextlib.contextmanager
def _captured_stderr() -> Iterator[Callable[[], list[str]]]:
    """What C++ code writes on file descriptor 2 during the block (given back as lines
    after it, and not shown)."""
    import tempfile

    lines: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no usable descriptor 2: nothing to capture
        yield lambda: lines
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read().decode("utf-8", "replace").splitlines())


__all__ = ["parse_urdf"]
