"""The command line's value types, option defaults in the help, refused option names and
progress bars (shared by its subcommands)."""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable, Sequence
from typing import Any

from .._progress import progress_bar


def _number(convert: Callable[[str], Any], ok: Callable[[Any], bool], rule: str) -> Any:
    """An argparse type: ``convert(text)``, refused with a clear message unless ``ok``."""
    what = "an integer" if convert is int else "a number"

    def parse(text: str) -> Any:
        text = text.strip()  # a negative number's mark (see negative_values)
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


def joint_names(text: str) -> tuple[str, ...]:
    """An argparse type: "J1,J2" as joint names (``--locked-joints``)."""
    names = tuple(n.strip() for n in text.split(","))
    if not all(names):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a list of joint names: give J1,J2 (no empty names)"
        )
    return names


#: A command-line value that looks like a negative number ("-1e-5", "-.5", "-2:3").
_NEGATIVE = re.compile(r"^-\.?\d")


def negative_values(argv: Sequence[str]) -> list[str]:
    """``argv`` with each negative number marked as a value for argparse.

    argparse reads a word that starts with "-" as an option unless it is a plain negative
    number (-1, -1.5; not -1e-5 or -.5 before Python 3.14), so ``--step -1e-5`` would end
    in "expected one argument" instead of the value's own message ("must be > 0"). A word
    with a leading space is a value to argparse (it holds a space): each word that looks
    like a negative number gets one, and the value types here strip it. No option of this
    command line looks like a negative number.
    """
    return [f" {a}" if _NEGATIVE.match(a) else a for a in argv]


def with_default(flags: Sequence[str], kwargs: dict[str, Any]) -> dict[str, Any]:
    """``add_argument``'s keywords with "(default: X)" appended to the help, once.

    argparse's ``ArgumentDefaultsHelpFormatter`` appends "(default: %(default)s)" to every
    option, also where the help already says it and where the default is None ("not
    given") or a flag's False. This appends it only when the help does not mention
    "default" itself (a hand-written "(default: ...)" says what None means) and the default
    is a value: not None, not a bool, not suppressed; for an option or an optional
    positional. A list shows as its items.
    """
    text, default = kwargs.get("help"), kwargs.get("default")
    optional = any(f.startswith("-") for f in flags) or kwargs.get("nargs") in ("?", "*")
    if (
        not text
        or text is argparse.SUPPRESS
        or "default" in text
        or default is None
        or default is argparse.SUPPRESS
        or isinstance(default, bool)
        or not optional
    ):
        return kwargs
    shown = " ".join(map(str, default)) if isinstance(default, list | tuple) else default
    return {**kwargs, "help": f"{text} (default: {str(shown).replace('%', '%%')})"}


class OptionGroup:
    """An argument group whose options state their default once (:func:`with_default`)."""

    def __init__(self, group: Any) -> None:
        self.group = group

    def add_argument(self, *flags: str, **kwargs: Any) -> argparse.Action:
        return self.group.add_argument(*flags, **with_default(flags, kwargs))


class RefusedOption(argparse.Action):
    """An option name that is gone: using it is refused with a pointer to its successor
    (the ``help`` given, hidden from ``--help``)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        self.pointer = kwargs.pop("pointer")
        super().__init__(option_strings, dest, nargs="?", help=argparse.SUPPRESS)

    def __call__(self, parser: Any, namespace: Any, values: Any, option: Any = None) -> None:
        parser.error(f"{option} is gone: {self.pointer}")


def refuse_backend(parser: Any, pointer: str) -> None:
    """``--backend`` refused, pointing to ``--loop`` / ``--executor``."""
    parser.add_argument("--backend", action=RefusedOption, pointer=pointer)


#: What ``--backend`` became, where it meant the simulation loop or the executor.
LOOP_POINTER = (
    "the simulation loop is --loop (auto, native, hybrid, python); where a study's runs "
    "run is --executor of study run"
)


def _progress(quiet: bool, duration: float) -> Callable[[str], Callable[[float], None] | None]:
    return lambda label: None if quiet else progress_bar(label, duration, "sim s")
