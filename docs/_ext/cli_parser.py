"""The CLI's parser for sphinx-argparse, its help texts readable as reST.

``build_parser()`` is ``smcvel_pin.cli.build_parser()`` with every description and help
string walked (subcommands included) and its ``|`` escaped: the help writes ``|V|`` for an
absolute value, which reST would read as a substitution. Nothing else changes: the page
lists exactly the parser's commands, options, defaults and choices.
"""

from __future__ import annotations

import argparse

from smcvel_pin.cli import build_parser as _build


def _escape(text: str | None) -> str | None:
    return None if text is None else text.replace("|", r"\|")


def _walk(parser: argparse.ArgumentParser) -> None:
    parser.description = _escape(parser.description)
    parser.epilog = _escape(parser.epilog)
    for action in parser._actions:
        if action.help not in (None, argparse.SUPPRESS):
            action.help = _escape(action.help)
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                choice.help = _escape(choice.help)
            for sub in action.choices.values():
                _walk(sub)


def build_parser() -> argparse.ArgumentParser:
    parser = _build()
    _walk(parser)
    return parser
