"""Files are written whole or not at all: into a temporary file beside the target, then
renamed over it (``os.replace`` is atomic on POSIX)."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "wb") -> Iterator[IO[Any]]:
    """Open a temporary file next to ``path``; on success it replaces ``path``.

    If the body raises, the temporary file is removed and ``path`` is left as it was.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        handle: IO[Any] = (
            os.fdopen(fd, mode)
            if "b" in mode
            else os.fdopen(fd, mode, encoding="utf-8", newline="\n")
        )
        with handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_with(
    path: str | Path, writer: Callable[[IO[Any]], None], mode: str = "wb"
) -> Path:
    """Call ``writer(handle)`` on a temporary file, then move it to ``path``."""
    with atomic_open(path, mode) as handle:
        writer(handle)
    return Path(path)


def write_json(path: str | Path, data: Any) -> Path:
    """Write JSON (indented, UTF-8) atomically."""
    text = json.dumps(data, indent=2, sort_keys=False, allow_nan=True) + "\n"

    def write(f: IO[Any]) -> None:
        f.write(text)

    return atomic_write_with(path, write, mode="w")
