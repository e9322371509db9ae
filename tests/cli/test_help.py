"""Every command's ``--help``: plain text (no reST), an example, a help for every option.

The examples of the epilogs are run by hand (some take minutes); here the
test checks what a reader sees: that ``--help`` works, carries no reST
markup (double backticks, ``:role:`` references), shows an ``example:``
section whose lines are ``slipguard`` commands of this parser, and that no
option or argument is left without a help string, and that every option states
its default (or that it is required); the top-level help has an example too.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import shlex

import pytest

from slipguard.cli.main import COMMANDS, build_parser, main

#: a reST role or cross-reference, e.g. :func:`x` or :data:`HELP`
ROLE = re.compile(r":[a-z]+:`")


def _sub_parser(name: str) -> argparse.ArgumentParser:
    parser = build_parser(name, every=False)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]  # type: ignore[no-any-return]


def _help(*argv: str) -> str:
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as exc:
        main([*argv, "--help"])
    assert exc.value.code == 0
    return out.getvalue()


@pytest.mark.parametrize("name", COMMANDS)
def test_help_is_plain_text_with_an_example(name: str) -> None:
    text = _help(name)
    assert "``" not in text
    assert not ROLE.search(text), ROLE.search(text)
    assert "\nexample:\n" in text
    assert text.startswith(f"usage: slipguard {name}")


@pytest.mark.parametrize("name", COMMANDS)
def test_every_option_has_a_help(name: str) -> None:
    parser = _sub_parser(name)
    bare = [a.option_strings or [a.dest] for a in parser._actions if not (a.help and a.help.strip())]
    assert not bare, f"slipguard {name}: no help for {bare}"


@pytest.mark.parametrize("name", COMMANDS)
def test_every_example_parses(name: str) -> None:
    parser = build_parser(name, every=False)
    epilog = _sub_parser(name).epilog or ""
    lines = [line.strip() for line in epilog.split("example:", 1)[1].splitlines() if line.strip()]
    assert lines
    for line in lines:
        words = shlex.split(line.split(">")[0])  # a redirection is the shell's, not ours
        assert words[0] == "slipguard", line
        if words[1] != name:  # a preparatory command (e.g. simulate a log first)
            parser = build_parser(words[1], every=False)
        args = parser.parse_args(words[1:])  # exits 2 on a wrong flag
        assert args.command == words[1]
        parser = build_parser(name, every=False)


def test_the_top_level_help_lists_every_command() -> None:
    text = _help()
    for name in COMMANDS:
        assert name in text


def test_detect_says_what_happens_without_mu() -> None:
    mu = next(a for a in _sub_parser("detect")._actions if "--mu" in a.option_strings)
    assert mu.help is not None and "left out" in mu.help and "force only" in mu.help


@pytest.mark.parametrize("name", COMMANDS)
def test_every_option_states_its_default(name: str) -> None:
    """Each option says what it is when left out ("default ...") or that it is required."""
    parser = _sub_parser(name)
    silent = [
        a.option_strings[0]
        for a in parser._actions
        if a.option_strings
        and not isinstance(a, (argparse._HelpAction, argparse._VersionAction))
        and not re.search(r"\b(default|required|left out)\b", a.help or "", re.I)
    ]
    assert not silent, f"slipguard {name}: no default stated for {silent}"


def test_the_top_level_help_has_an_example() -> None:
    text = _help()
    assert "\nexample:\n" in text and "``" not in text and not ROLE.search(text)
    lines = [line.strip() for line in text.split("\nexample:\n", 1)[1].splitlines() if line.strip()]
    assert lines
    for line in lines:
        words = shlex.split(line)
        assert words[0] == "slipguard", line
        build_parser(words[1], every=False).parse_args(words[1:])
