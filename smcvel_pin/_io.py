"""Files are written whole or not at all: into a temporary file beside the target, flushed
and fsync'ed, then renamed over it (``os.replace`` is atomic on POSIX), and the folder is
fsync'ed so that the rename itself survives a crash.

A save killed midway (SIGKILL, power loss) leaves its temporary file,
``.NAME.XXXXXXXX.tmp``, beside the intact target: the next save of NAME removes such
leftovers (:func:`remove_leftovers`). A save in progress holds a lock on its temporary file,
so a leftover is told from another process' save by whether it can be locked.

A new file gets the mode ``0o666 & ~umask`` (what ``open()`` would give it); a file that is
replaced keeps its mode. Where the output goes is checked first, by
:func:`check_output_file` and :func:`check_output_dir`, which the command line and every
writer call before any work starts: a folder where a file name is expected, a file where
a folder is (or in the way of one), a read-only folder, each raises
:class:`~smcvel_pin.exceptions.OutputPathError` naming the path.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import re
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from .exceptions import OutputPathError


def _nearest_existing(path: Path) -> Path:
    """``path`` itself or its nearest ancestor that exists (symbolic links count)."""
    absolute = Path(os.path.abspath(path))
    for candidate in (absolute, *absolute.parents):
        if os.path.lexists(candidate):
            return candidate
    return Path(absolute.anchor)  # pragma: no cover - the root exists


def _check_writable_folder(folder: Path, what: str, path: Path) -> None:
    """``folder`` (an existing folder) must accept new files."""
    try:
        mode = folder.stat().st_mode
    except OSError as exc:
        raise OutputPathError(
            f"{what} {str(path)!r}: folder {str(folder)!r} cannot be read: {exc.strerror or exc}"
        ) from exc
    # no write bit at all is read-only even for root, who would bypass os.access
    if not os.access(folder, os.W_OK | os.X_OK) or not mode & 0o222:
        where = "" if folder == Path(os.path.abspath(path)) else f": folder {str(folder)!r}"
        raise OutputPathError(
            f"{what} {str(path)!r}{where} is read-only (mode {stat.S_IMODE(mode):04o}); "
            "choose a folder you can write to"
        )


def _check_names(path: Path, anchor: Path, what: str) -> None:
    """The names to be created below ``anchor`` fit the file system's limit."""
    try:
        limit = os.pathconf(anchor, "PC_NAME_MAX")
    except (OSError, ValueError):
        return
    below = Path(os.path.abspath(path)).relative_to(anchor)
    for part in below.parts:
        if len(os.fsencode(part)) > limit:
            raise OutputPathError(
                f"{what} {str(path)!r}: the name {part[:20]!r}... is {len(os.fsencode(part))} "
                f"bytes long, the file system allows {limit}"
            )


def _check_parent(path: Path, what: str) -> None:
    """The folder that will hold ``path`` exists and is writable, or can be created."""
    anchor = _nearest_existing(path.parent)
    if not anchor.is_dir():
        raise OutputPathError(
            f"{what} {str(path)!r}: {str(anchor)!r} is a file, not a folder, so nothing can be "
            "written below it"
        )
    _check_writable_folder(anchor, what, path)


def check_output_file(path: str | os.PathLike[str], what: str = "output file") -> Path:
    """Check that a file can be written at ``path`` (replacing what is there); create nothing.

    Args:
        path: the file to write.
        what: how the message names it ("--json", "log file"...).

    Raises:
        OutputPathError: ``path`` is a folder or not a regular file, a parent is a file, or
            the folder is read-only.
    """
    target = Path(os.fspath(path))
    _check_names(target, _nearest_existing(target), what)
    if target.is_dir():
        raise OutputPathError(f"{what} {str(target)!r} is a folder, not a file name")
    if os.path.lexists(target) and not (target.is_file() or target.is_symlink()):
        raise OutputPathError(f"{what} {str(target)!r} exists and is not a regular file")
    _check_parent(target, what)
    return target


def check_output_dir(path: str | os.PathLike[str], what: str = "output folder") -> Path:
    """Check that ``path`` is a folder that files can be written into, or can be created as
    one; create nothing.

    Raises:
        OutputPathError: ``path`` is a file, a parent is a file, or the folder (or the
            nearest existing one above it) is read-only.
    """
    target = Path(os.fspath(path))
    anchor = _nearest_existing(target)
    _check_names(target, anchor, what)
    if os.path.lexists(target) and not target.is_dir():
        raise OutputPathError(f"{what} {str(target)!r} is a file, not a folder")
    if not anchor.is_dir():
        raise OutputPathError(
            f"{what} {str(target)!r}: {str(anchor)!r} is a file, not a folder, so the folder "
            "cannot be created"
        )
    _check_writable_folder(anchor, what, target)
    return target


def _umask() -> int:
    """The process' umask, read without changing it where Linux tells it."""
    with contextlib.suppress(OSError, ValueError):
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    mask = os.umask(0o022)  # elsewhere: read by setting it, and put it back at once
    os.umask(mask)
    return mask


def _fsync_folder(folder: Path) -> None:
    """Make a rename in ``folder`` durable (ignored where folders cannot be fsync'ed)."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _leftover_pattern(name: str) -> re.Pattern[str]:
    """The names of :func:`atomic_open`'s temporary files for a file called ``name``."""
    return re.compile(rf"\.{re.escape(name)}\.[A-Za-z0-9_]{{8}}\.tmp")


def remove_leftovers(target: Path) -> list[Path]:
    """Remove the temporary files of interrupted saves of ``target`` (those no running save
    holds locked); returns the files removed."""
    pattern = _leftover_pattern(target.name)
    removed: list[Path] = []
    try:
        names = os.listdir(target.parent)
    except OSError:
        return removed
    for name in names:
        if not pattern.fullmatch(name):
            continue
        path = target.parent / name
        try:
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # another save's: it holds it
            os.unlink(path)
            removed.append(path)
        except OSError:
            pass
        finally:
            os.close(fd)
    return removed


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike[str], mode: str = "wb", *, what: str = "output file"
) -> Iterator[IO[Any]]:
    """Open a temporary file next to ``path``; on success it replaces ``path``.

    If the body raises, the temporary file is removed and ``path`` is left as it was. The
    place is checked first (:func:`check_output_file`); an OS error while writing (disk
    full...) becomes an :class:`~smcvel_pin.exceptions.OutputPathError` naming the file.
    """
    target = check_output_file(path, what)
    try:
        file_mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        file_mode = 0o666 & ~_umask()
    except OSError as exc:
        raise OutputPathError(f"{what} {str(target)!r}: {exc.strerror or exc}") from exc
    tmp: str | None = None
    hold = -1  # a second descriptor of the temporary file: its lock lasts until the rename
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        remove_leftovers(target)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        fcntl.flock(fd, fcntl.LOCK_EX)  # ours until renamed: not a leftover to remove
        hold = os.dup(fd)
        os.fchmod(fd, file_mode)  # mkstemp makes 0600 files
        handle: IO[Any] = (
            os.fdopen(fd, mode)
            if "b" in mode
            else os.fdopen(fd, mode, encoding="utf-8", newline="\n")
        )
        with handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
        tmp = None
        _fsync_folder(target.parent)
    except OSError as exc:
        raise OutputPathError(
            f"{what} {str(target)!r} could not be written: {exc.strerror or exc}"
        ) from exc
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if hold >= 0:
            os.close(hold)


def atomic_write_with(
    path: str | os.PathLike[str],
    writer: Callable[[IO[Any]], None],
    mode: str = "wb",
    *,
    what: str = "output file",
) -> Path:
    """Call ``writer(handle)`` on a temporary file, then move it to ``path``."""
    with atomic_open(path, mode, what=what) as handle:
        writer(handle)
    return Path(path)


def _finite_or_none(data: Any) -> Any:
    """``data`` with every non-finite float replaced by None (dicts, lists, tuples walked)."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: _finite_or_none(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_finite_or_none(v) for v in data]
    return data


def write_json(
    path: str | os.PathLike[str], data: Any, *, what: str = "JSON file", strict: bool = False
) -> Path:
    """Write JSON (indented, UTF-8) atomically; ``strict``: a NaN or infinite number is
    written as null (strict JSON, what other tools read), else as Python's NaN/Infinity
    (read back as written)."""
    if strict:
        data = _finite_or_none(data)
    text = json.dumps(data, indent=2, sort_keys=False, allow_nan=not strict) + "\n"

    def write(f: IO[Any]) -> None:
        f.write(text)

    return atomic_write_with(path, write, mode="w", what=what)
