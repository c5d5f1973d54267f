"""The command line's value types and progress bars (shared by its subcommands)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any

from .._progress import progress_bar


def _number(convert: Callable[[str], Any], ok: Callable[[Any], bool], rule: str) -> Any:
    """An argparse type: ``convert(text)``, refused with a clear message unless ``ok``."""
    what = "an integer" if convert is int else "a number"

    def parse(text: str) -> Any:
        try:
            x = convert(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from exc
        if not (math.isfinite(x) and ok(x)):
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed: it must be {rule}")
        return x

    return parse


positive = _number(float, lambda x: x > 0, "> 0")


nonnegative = _number(float, lambda x: x >= 0, ">= 0")


positive_int = _number(int, lambda k: k >= 1, ">= 1")


nonnegative_int = _number(int, lambda k: k >= 0, ">= 0")


def _progress(quiet: bool, duration: float) -> Callable[[str], Callable[[float], None] | None]:
    return lambda label: None if quiet else progress_bar(label, duration, "sim s")
