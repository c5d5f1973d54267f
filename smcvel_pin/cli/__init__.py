"""Command line: ``smcvel-pin paper | compare | sweep | study | design | viz | info``.

Every argparse parser of the project is in this package (one module per group of
subcommands: :mod:`.experiments`, :mod:`.studies`, :mod:`.tools`); the library takes typed
arguments only.
A user's error prints one line, ``smcvel-pin: error: ...``, and exits with status 2; a
run that diverged exits with status 1.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

from .._version import __version__
from ..exceptions import SmcvelError, SmcvelWarning, Terminated
from . import experiments, studies, tools
from .applicability import check_options, typed_options
from .args import negative_values, with_default
from .experiments import add_experiment_options, experiment


class _Parser(argparse.ArgumentParser):
    """argparse with the project's one-line errors: ``smcvel-pin: error: ...``, status 2,
    for every subcommand (its subparsers are of this class too), and each option's default
    stated once in its help (:func:`~.args.with_default`; groups: :class:`~.args.OptionGroup`),
    through argparse's public methods only."""

    def add_argument(self, *flags: Any, **kwargs: Any) -> argparse.Action:
        return super().add_argument(*flags, **with_default(flags, kwargs))

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{_error_line(message)} (see {self.prog} --help)\n")


def _error_line(message: object) -> str:
    """``smcvel-pin: error: <message>`` on one line."""
    text = "; ".join(line.strip() for line in str(message).splitlines() if line.strip())
    return f"smcvel-pin: error: {text}"


def _os_error_text(exc: OSError) -> str:
    if exc.filename is not None and exc.strerror:
        return f"{str(exc.filename)!r}: {exc.strerror}"
    return str(exc)


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """The project's warnings as one line, ``smcvel-pin: warning: ...``; others as Python
    shows them."""
    if issubclass(category, SmcvelWarning):
        text = "; ".join(x.strip() for x in str(message).splitlines() if x.strip())
        print(f"smcvel-pin: warning: {text}", file=sys.stderr if file is None else file)
    else:
        _python_show_warning(message, category, filename, lineno, file, line)


_python_show_warning = warnings.showwarning


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="smcvel-pin",
        description="Inverse-dynamics velocity control with sliding-mode compensation "
        "(Barai, Dey, Rudra) on Pinocchio.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    defaults = argparse.HelpFormatter  # each option's default once: see _Parser

    experiments.add_parsers(sub, defaults)
    studies.add_study_parser(sub, defaults)
    studies.add_design_parser(sub, defaults)
    tools.add_parsers(sub, defaults)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = negative_values(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    warnings.showwarning = _show_warning
    try:
        check_options(args, typed_options(build_parser, argv), parser)
        return int(args.func(args))
    except SmcvelError as exc:
        print(_error_line(exc), file=sys.stderr)
        return 2
    except BrokenPipeError:  # `smcvel-pin paper | head`: the reader left, not an error
        # Python's own advice: point stdout at devnull so that its flush at exit is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # an output or input the OS refused: the user's to fix
        print(_error_line(_os_error_text(exc)), file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        if isinstance(exc, Terminated):
            print("smcvel-pin: terminated", file=sys.stderr)
            return 143
        print("smcvel-pin: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())


__all__ = ["add_experiment_options", "build_parser", "experiment", "main"]
