"""The command line's value types, help formatter and progress bars (shared by its
subcommands)."""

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


class HelpFormatter(argparse.HelpFormatter):
    """argparse's help with each option's default stated once, as "(default: X)".

    argparse's ``ArgumentDefaultsHelpFormatter`` appends "(default: %(default)s)" to every
    option, also where the help already says it and where the default is None ("not
    given") or a flag's False. This one appends it only when the help does not mention
    "default" itself (a hand-written "(default: ...)" says what None means) and the default
    is a value: not None, not a bool, not suppressed. A list shows as its items.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "default" in text
            or default is None
            or default is argparse.SUPPRESS
            or isinstance(default, bool)
            or not (
                action.option_strings or action.nargs in (argparse.OPTIONAL, argparse.ZERO_OR_MORE)
            )
        ):
            return text
        shown = " ".join(map(str, default)) if isinstance(default, (list, tuple)) else default
        return f"{text} (default: {str(shown).replace('%', '%%')})"


def _progress(quiet: bool, duration: float) -> Callable[[str], Callable[[float], None] | None]:
    return lambda label: None if quiet else progress_bar(label, duration, "sim s")
