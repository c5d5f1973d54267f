"""Options that do nothing in the combination given are refused with the reason: a walk over
every command's argparse options against the one table of which options apply where
(:mod:`smcvel_pin.cli.applicability`), and the issue's cases on the real command."""

from __future__ import annotations

import argparse
import inspect
import re
from pathlib import Path

import pytest
from badutil import assert_one_line_error, run_cli

from smcvel_pin.cli import build_parser, experiment, main
from smcvel_pin.cli import experiments as cli_experiments
from smcvel_pin.cli.applicability import (
    RULES,
    InapplicableOptionError,
    check_options,
    option_names,
    subparsers,
    typed_options,
)
from smcvel_pin.cli.args import RefusedOption

CLI_SOURCE = "\n".join(p.read_text() for p in Path(cli_experiments.__file__).parent.glob("*.py"))

#: Values for options whose type says nothing of what to give (text options).
TEXT_SAMPLES = {
    "robot": "ur5",
    "tool_frame": "link3",
    "gains": "design.json",
    "study": "paper_robustness",
    "scheduler": "tcp://127.0.0.1:1",
    "controller": "smc",
    "baseline": "id",
    "html": "replay.html",
    "zmq_url": "tcp://127.0.0.1:6000",
    "out": "elsewhere",
    "json": "rows.json",
    "parameter": "delta",
}


def _options(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [
        a
        for a in parser._actions
        if a.option_strings
        and not isinstance(a, argparse._HelpAction | argparse._VersionAction | RefusedOption)
    ]


def _sample(action: argparse.Action) -> list[str]:
    """The option typed with a value other than its default."""
    flag = next(o for o in action.option_strings if o.startswith("--"))
    if action.nargs == 0:
        return [flag]
    if action.choices is not None:
        default = action.default if not isinstance(action.default, list) else action.default[0]
        return [flag, next(str(c) for c in action.choices if c != default)]
    if action.dest in TEXT_SAMPLES:
        return [flag, TEXT_SAMPLES[action.dest]]
    if action.dest == "axes":
        return [flag, "payload", "coulomb"]
    kind = getattr(action.type, "__qualname__", "")
    default = action.default if isinstance(action.default, int | float) else None
    if action.type is None and action.dest not in TEXT_SAMPLES:
        raise AssertionError(f"give option {flag} a sample value in TEXT_SAMPLES")
    if "_span" in kind:
        return [flag, "0:1"]
    if "_surface" in kind:
        return [flag, "30"]
    value = 7 if default in (None, 0, 0.0) else default * 2
    if isinstance(value, float) and value == int(value) and "int" not in repr(action.type):
        value = float(value)
    if action.type is Path:
        return [flag, "some/file"]
    return [flag, str(value)]


def test_the_table_covers_every_command_and_names_real_options() -> None:
    """Every command has an entry (a new command must be declared) and every option a rule
    names exists in its command's parser (a renamed option, --backend to --loop, must be
    renamed in the table too)."""
    commands = subparsers(build_parser())
    assert set(commands) == set(RULES)
    for command, rules in RULES.items():
        dests = set(option_names(commands[command]))
        for rule in rules:
            missing = set(rule.options) - dests
            assert not missing, (command, missing)


def test_every_option_of_every_command_is_read() -> None:
    """An option that the command line never reads has no effect anywhere."""
    for command, parser in subparsers(build_parser()).items():
        for action in _options(parser):
            read = re.search(rf"args\.{action.dest}\b|\"{action.dest}\"", CLI_SOURCE)
            assert read, f"{command}: option {action.option_strings[0]} is never read"


@pytest.mark.parametrize("command", ["paper", "compare", "sweep"])
def test_each_experiment_option_changes_the_experiment_or_is_refused(command: str) -> None:
    """Each option of the paper experiment, typed alone with another value than its
    default: the experiment it describes differs from the default one, or the table
    refuses the option in that combination."""
    parser = build_parser()
    base = [command, "delta"] if command == "sweep" else [command]
    default = experiment(parser.parse_args(base))
    own = {a.dest for a in _options(subparsers(parser)[command])}
    group = [a for a in _options(subparsers(parser)["paper"]) if a.dest in own]
    checked = 0
    for action in group:
        if action.dest in ("gains", "force_gains", "out", "quiet", "no_figures", "no_html", "csv"):
            continue  # not the experiment's: a file's gains (test_bad_origins), the outputs
        argv = [*base, *_sample(action)]
        args = parser.parse_args(argv)
        try:
            check_options(args, typed_options(build_parser, argv), parser)
        except InapplicableOptionError as exc:
            assert action.option_strings[0] in str(exc) or any(
                o in str(exc) for o in action.option_strings
            )
            checked += 1
            continue
        assert experiment(args) != default, f"{command} {action.option_strings[0]} does nothing"
        checked += 1
    assert checked >= 20


def _read_by(function: object) -> set[str]:
    return set(re.findall(r"args\.(\w+)", inspect.getsource(function)))  # type: ignore[arg-type]


def test_compare_study_refuses_every_option_it_does_not_read() -> None:
    """``compare --study FILE``: every option that ``_compare_study`` (and what
    cmd_compare does before it) does not read is refused with the reason."""
    source = inspect.getsource(cli_experiments.cmd_compare)
    before = source[: source.index("if args.study is not None")]
    used = _read_by(cli_experiments._compare_study) | set(re.findall(r"args\.(\w+)", before))
    parser = build_parser()
    refused = 0
    for action in _options(subparsers(parser)["compare"]):
        if action.dest in used or action.dest == "study":
            continue
        argv = ["compare", "--study", "paper_robustness", *_sample(action)]
        args = parser.parse_args(argv)
        with pytest.raises(InapplicableOptionError, match="with --study the study's tables"):
            check_options(args, typed_options(build_parser, argv), parser)
        refused += 1
    assert refused >= 25


#: Per command, argument lists (after the command) that make rules hold.
BASES = {
    "paper": [
        [],
        ["--gains", "d.json"],
        ["--switching", "sign"],
        ["--velocity", "difference"],
        ["--friction", "coulomb"],
    ],
    "compare": [
        ["--study", "paper_robustness"],
        [],
        ["--controllers", "id"],
        ["--controllers", "pi"],
        ["--gains", "d.json"],
        ["--switching", "sign"],
        ["--velocity", "difference"],
        ["--friction", "coulomb"],
    ],
    "sweep": [
        [p]
        for p in ("delta", "step", "payload", "controller_period", "inertia_scale", "voltage_limit")
    ]
    + [
        ["step", "--controllers", "id"],
        ["payload", "--gains", "d.json"],
        ["payload", "--switching", "sign"],
        ["payload", "--velocity", "difference"],
        ["payload", "--friction", "coulomb"],
    ],
    "study run": [["s.toml"], ["s.toml", "--executor", "serial"]],
    "study report": [["results", "--no-figures"]],
    "design": [["--study", "s.toml"], [], ["--bandwidth", "10"]],
    "viz": [["run.npz", "--html", "replay.html"]],
    "info": [],
}


@pytest.mark.parametrize("command", sorted(RULES))
def test_every_rule_refuses_each_of_its_options_on_the_command_line(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Each option of each rule, typed in a combination where the rule holds: the command
    exits with status 2 and one line naming the option and the reason (before any file
    is read: d.json, s.toml, run.npz do not exist)."""
    parser = build_parser()
    actions = {a.dest: a for a in _options(subparsers(parser)[command])}
    head = command.split()
    for rule in RULES[command]:
        for dest in rule.options:
            found = False
            for base in BASES[command]:
                argv = [*head, *base, *_sample(actions[dest])]
                args = parser.parse_args(argv)
                if not rule.when(args):
                    continue
                assert main(argv) == 2, argv
                err = capsys.readouterr().err.strip()
                if rule.reason not in err:
                    continue  # another rule spoke first; try another combination
                assert "\n" not in err and err.startswith("smcvel-pin: error: "), err
                assert actions[dest].option_strings[0] in err or any(
                    o in err for o in actions[dest].option_strings
                ), err
                found = True
                break
            assert found, f"{command}: no combination in BASES shows the rule on {dest}"


@pytest.mark.parametrize(
    ("extra", "flag"),
    [
        (["--controller-period", "1e-4"], "--controller-period"),
        (["--payload", "5"], "--payload"),
        (["--step", "1e-5"], "--step"),  # its default typed: still refused
        (["--duration", "1"], "--duration"),
    ],
)
def test_cli_compare_study_refuses_experiment_options(
    extra: list[str], flag: str, tmp_path: Path
) -> None:
    proc = run_cli("compare", "--study", "paper_robustness", *extra, cwd=tmp_path)
    assert_one_line_error(proc, flag, "no effect", "with --study")
    assert not (tmp_path / "results").exists()


def test_cli_compare_workers_without_study(tmp_path: Path) -> None:
    proc = run_cli("compare", "--workers", "2", cwd=tmp_path)
    assert_one_line_error(proc, "--workers", "it is for --study")
    assert not (tmp_path / "results").exists()


def test_cli_an_option_that_applies_is_not_refused(tmp_path: Path) -> None:
    """The check refuses only in the combination: --seed with noise, --workers with
    --study are taken (seen through the parsed options, no run)."""
    parser = build_parser()
    for argv in (
        ["paper", "--seed", "3", "--position-noise", "1e-6"],
        ["compare", "--study", "paper_robustness", "--workers", "2"],
        ["study", "run", "s.toml", "--timeout", "2"],
        ["design", "--verify", "4", "--workers", "2"],
    ):
        check_options(parser.parse_args(argv), typed_options(build_parser, argv), parser)
