"""Which options apply in which combination: one declared table, checked in one place.

An option that has no effect in the combination given (``compare --study FILE
--payload 5``: the study sets the plant; ``compare --workers 2`` without ``--study``) is
refused with its reason before any work starts, rather than silently ignored. Each
:class:`Rule` names the options (argparse ``dest``) it is about, the combination in which
they do nothing (a predicate of the parsed arguments) and why; :data:`RULES` holds them
per command ("paper", "study run"...). :func:`check_options` runs the rules of a command
on the options the user actually typed (:func:`typed_options`: given on the command line,
also when equal to their default).

A new option (``--loop``, ``--robot``, ``--locked-joints``...) needs no code here when it
applies everywhere; where it does not, add a :class:`Rule`. ``tests/bad_input`` walks every
command's parser and checks each option against this table.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from ..exceptions import InapplicableOptionError


@dataclass(frozen=True)
class Rule:
    """``options`` (argparse dests) have no effect when ``when(args)`` holds, because of
    ``reason`` (a clause: "--study sets the plant and the settings")."""

    options: tuple[str, ...]
    when: Callable[[argparse.Namespace], bool]
    reason: str


#: The options of the paper experiment (``cli.experiments.add_experiment_options``).
EXPERIMENT_OPTIONS = (
    "robot",
    "tool_frame",
    "payload",
    "inertia_scale",
    "delta",
    "law",
    "switching",
    "drive",
    "voltage_limit",
    "step",
    "controller_period",
    "duration",
    "integrator",
    "initial_current",
    "log_rate",
    "seed",
    "loop",
    "viscous",
    "coulomb",
    "static",
    "friction",
    "stick_velocity",
    "actuators",
    "encoder_counts",
    "velocity",
    "position_noise",
    "velocity_noise",
    "delay",
    "gains",
    "force_gains",
)


def _no_noise(args: argparse.Namespace) -> bool:
    return not (args.position_noise > 0 or args.velocity_noise > 0)


def _experiment_rules(*, gains_set_law: bool = True) -> list[Rule]:
    """The rules of every command that runs the paper experiment."""
    overridden = ("delta", "law", "switching") if gains_set_law else ("delta", "switching")
    return [
        Rule(
            overridden,
            lambda a: a.gains is not None,
            "--gains sets the sliding-mode gains (the design's delta, law and switching)",
        ),
        Rule(("force_gains",), lambda a: a.gains is None, "it is for --gains"),
        Rule(
            ("delta",),
            lambda a: a.switching == "sign" and a.gains is None,
            "the sign switching function has no boundary layer",
        ),
        Rule(
            ("seed",),
            _no_noise,
            "it seeds the sensors' noise, and there is none (give --position-noise or "
            "--velocity-noise)",
        ),
        Rule(
            ("static", "stick_velocity"),
            lambda a: a.friction == "coulomb",
            "it is a constant of Karnopp's stick-slip law, and --friction coulomb has no stiction",
        ),
        Rule(
            ("velocity_noise",),
            lambda a: a.velocity == "difference",
            "it is noise on the measured velocity; with --velocity difference the velocity "
            "is differenced from the measured positions (use --position-noise)",
        ),
    ]


def _compare_rules() -> list[Rule]:
    return [
        Rule(
            EXPERIMENT_OPTIONS,
            lambda a: a.study is not None,
            "with --study the study's tables set the robot, plants, sensing and settings, and "
            "its first smc controller the gains",
        ),
        *(
            Rule(r.options, lambda a, r=r: a.study is None and r.when(a), r.reason)
            for r in _experiment_rules()
        ),
        Rule(
            ("workers",),
            lambda a: a.study is None,
            "it is for --study (the single plant's runs run in this process)",
        ),
        Rule(
            ("delta", "law", "switching"),
            lambda a: a.study is None and "smc" not in a.controllers,
            "it is a setting of smc, which --controllers leaves out",
        ),
        Rule(
            ("layer_bandwidth",),
            lambda a: "bl-smc" not in a.controllers,
            "it tunes bl-smc, which --controllers leaves out",
        ),
        Rule(
            ("bound",),
            lambda a: not {"bl-smc", "st-smc"} & set(a.controllers),
            "it tunes bl-smc and st-smc, which --controllers leaves out",
        ),
    ]


def _sweep_rules() -> list[Rule]:
    def swept(dest: str) -> Callable[[argparse.Namespace], bool]:
        return lambda a: a.parameter.replace("-", "_") == dest

    return [
        *_experiment_rules(gains_set_law=False),  # the sweep runs each of --laws
        *(
            Rule((dest,), swept(dest), "the sweep sets it to each of --values")
            for dest in ("delta", "controller_period", "step", "payload", "inertia_scale")
        ),
        Rule(
            ("voltage_limit",),
            swept("voltage_limit"),
            "the sweep sets it to each of --values",
        ),
        Rule(
            ("delta", "law", "switching"),
            lambda a: "smc" not in a.controllers,
            "it is a setting of smc, which --controllers leaves out",
        ),
    ]


RULES: dict[str, list[Rule]] = {
    "paper": _experiment_rules(),
    "compare": _compare_rules(),
    "sweep": _sweep_rules(),
    "study run": [
        Rule(("force_gains",), lambda a: a.gains is None, "it is for --gains"),
        Rule(
            ("timeout",),
            lambda a: a.executor != "dask",
            "it is how long to wait for a Dask scheduler and its first worker (--executor dask)",
        ),
    ],
    "study report": [
        Rule(
            ("axes",),
            lambda a: a.no_figures,
            "it picks the heatmaps' axes, and --no-figures draws none",
        ),
    ],
    "design": [
        Rule(
            (
                "inertia_scale",
                "payload",
                "motor_spread",
                "viscous",
                "coulomb",
                "robot",
                "step",
                "duration",
            ),
            lambda a: a.study is not None,
            "--study sets the uncertainty, the robot and the settings (its [uncertainty], "
            "[study] and [settings] tables)",
        ),
        Rule(
            ("executor", "workers", "initial_current", "quiet"),
            lambda a: a.verify is None,
            "it is for the verification (--verify N)",
        ),
        Rule(
            ("surface",),
            lambda a: a.bandwidth is not None,
            "--bandwidth w sets C = 2w",
        ),
    ],
    "viz": [
        Rule(
            ("speed", "wait", "zmq_url"),
            lambda a: a.html is not None,
            "for the live viewer, not --html (its page has its own play controls; "
            "--once plays it once)",
        ),
    ],
    "info": [],
}


def command_of(args: argparse.Namespace) -> str:
    """The command's name in :data:`RULES` ("study run", "paper"...)."""
    sub = getattr(args, "study_command", None)
    return f"{args.command} {sub}" if sub else str(args.command)


def subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """Every command's parser by its name in :data:`RULES`."""
    found: dict[str, argparse.ArgumentParser] = {}

    def walk(p: argparse.ArgumentParser, prefix: str) -> None:
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, child in action.choices.items():
                    full = f"{prefix} {name}".strip()
                    inner = any(isinstance(a, argparse._SubParsersAction) for a in child._actions)
                    if not inner:
                        found[full] = child
                    walk(child, full)

    walk(parser, "")
    return found


def option_names(parser: argparse.ArgumentParser) -> dict[str, str]:
    """dest → the option as typed (its first long form; a positional's dest)."""
    names: dict[str, str] = {}
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction | argparse._VersionAction):
            continue
        if action.option_strings:
            longs = [o for o in action.option_strings if o.startswith("--")]
            names.setdefault(action.dest, (longs or action.option_strings)[0])
        else:
            names.setdefault(action.dest, action.dest)
    return names


def typed_options(build: Callable[[], argparse.ArgumentParser], argv: Sequence[str]) -> set[str]:
    """The dests the user typed in ``argv`` (also those equal to their default): ``argv``
    parsed again by a parser whose defaults are all suppressed."""
    parser = build()
    for p in [parser, *_inner(parser)]:
        p._defaults.clear()
        for action in p._actions:
            if not isinstance(action, argparse._SubParsersAction):
                action.default = argparse.SUPPRESS
    ns = parser.parse_args(list(argv))
    return set(vars(ns)) - {"command", "study_command"}


def _inner(parser: argparse.ArgumentParser) -> Iterable[argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                yield child
                yield from _inner(child)


def check_options(
    args: argparse.Namespace, typed: set[str], parser: argparse.ArgumentParser
) -> None:
    """Refuse the first typed option that a rule of the command says does nothing here
    (:class:`InapplicableOptionError` naming it and the reason)."""
    command = command_of(args)
    names = option_names(subparsers(parser).get(command, parser))
    for rule in RULES.get(command, []):
        hit = [o for o in rule.options if o in typed]
        if hit and rule.when(args):
            shown = ", ".join(names.get(o, o) for o in hit)
            raise InapplicableOptionError(
                f"{shown}: {rule.reason}; no effect in this combination: drop {shown}"
            )


__all__ = [
    "EXPERIMENT_OPTIONS",
    "RULES",
    "InapplicableOptionError",
    "Rule",
    "check_options",
    "command_of",
    "option_names",
    "subparsers",
    "typed_options",
]
