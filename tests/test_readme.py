"""The README's examples run as written.

The convention (stated in the README too): every line starting with ``$ `` in
a fenced ``console`` block of README.md is a command a user types after
installing slipguard, and the lines run as written, top to bottom, in one
empty folder.  A trailing ``# ...`` is a comment; a comment saying ``exit
status N`` documents a line that fails, and it must fail with status N.  The
``bash`` blocks of "Two commands" are run from a clone of the repository
(.ci/run runs the second one verbatim) and are not run here.

- Fast lane: every ``$`` line is a ``slipguard`` command that its parser
  accepts (a renamed or removed flag fails here), and the lines documented to
  fail do fail with their status (they are quick).  ``slipguard`` lines in the
  docs' code blocks are parsed too.
- Slow: every line is run through the shell in a fresh folder, in order, and
  must exit 0 (or its documented status).  Only :data:`SHORTER` changes what
  is run: ``slipguard bench`` as written measures for minutes, so the test
  appends ``--quick`` (its smoke test).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from slipguard.cli.main import COMMANDS, build_parser

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: a fenced console block of Markdown
CONSOLE = re.compile(r"^```console\n(.*?)^```", re.S | re.M)
#: a comment documenting a failing line
STATUS = re.compile(r"exit status (\d+)")
#: what the slow test appends to a line starting with the key (and why: see the module docstring)
SHORTER = {"slipguard bench": " --quick"}


@dataclass(frozen=True)
class ConsoleLine:
    """One ``$`` line of the README."""

    number: int  #: its line number in README.md
    text: str  #: the command as written, without the prompt
    status: int  #: the exit status it must end with

    @property
    def words(self) -> list[str]:
        """The command's words, the comment left out."""
        return shlex.split(self.text, comments=True)

    @property
    def run(self) -> str:
        """What the slow test runs: the line, shortened by :data:`SHORTER` if it says so."""
        command = self.text.split(" #", 1)[0].rstrip()
        extra = next((tail for head, tail in SHORTER.items() if command.startswith(head)), "")
        return command + extra


def console_lines(text: str) -> list[ConsoleLine]:
    """The ``$`` lines of the console blocks of a Markdown text, in order."""
    lines = []
    for block in CONSOLE.finditer(text):
        first = text.count("\n", 0, block.start(1)) + 1
        for i, raw in enumerate(block.group(1).splitlines()):
            if raw.startswith("$ "):
                command = raw[2:]
                comment = command.split(" #", 1)[1] if " #" in command else ""
                status = STATUS.search(comment)
                lines.append(ConsoleLine(first + i, command, int(status.group(1)) if status else 0))
    return lines


LINES = console_lines(README.read_text(encoding="utf-8"))


def _environment() -> dict[str, str]:
    """The test's environment, with this interpreter's ``slipguard`` first on PATH and no display."""
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PATH"] = os.pathsep.join((str(Path(sys.executable).parent), env.get("PATH", "")))
    return env


def _parse(words: list[str], where: str) -> None:
    """Parse one slipguard command line as ``main`` would; fail the test naming the line if argparse refuses."""
    assert words[0] == "slipguard", f"{where}: not a slipguard command: {shlex.join(words)}"
    assert words[1] in COMMANDS, f"{where}: no command {words[1]!r}"
    try:
        build_parser(words[1], every=False).parse_args(words[1:])
    except SystemExit as exc:  # argparse's exit 2 on a wrong flag
        pytest.fail(f"{where}: argparse refuses {shlex.join(words)} (exit {exc.code})")


def test_the_readme_has_console_lines() -> None:
    assert len(LINES) >= 10
    assert all(line.status in (0, 2) for line in LINES)
    assert any(line.status == 2 for line in LINES), "the README shows no refused input"


@pytest.mark.parametrize("line", LINES, ids=lambda line: f"README.md:{line.number}")
def test_every_readme_line_parses(line: ConsoleLine) -> None:
    """Each line is one plain slipguard command (no shell operators) that argparse accepts."""
    assert not {"&&", "||", "|", ";", ">", "<"} & set(line.words), f"README.md:{line.number}: keep it one command"
    _parse(line.words, f"README.md:{line.number}")


def _segments(line: str) -> list[list[str]]:
    """The commands of a shell line: split at ``&&``, ``||``, ``|`` and ``;``, each cut at a redirection."""
    lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
    lexer.whitespace_split = True
    lexer.commenters = "#"
    segments: list[list[str]] = [[]]
    cut = False
    for word in lexer:
        if word in ("&&", "||", "|", ";"):
            segments.append([])
            cut = False
        elif word in (">", ">>", "<", "2>"):
            cut = True  # the rest of this command is the shell's
        elif not cut:
            segments[-1].append(word)
    return segments


def _doc_commands() -> list[tuple[str, list[str]]]:
    """Every slipguard command in the code blocks of docs/*.md: (where, words)."""
    found = []
    for path in sorted((ROOT / "docs").glob("*.md")):
        text = path.read_text(encoding="utf-8")
        for block in re.finditer(r"^```[a-z]*\n(.*?)^```", text, re.S | re.M):
            first = text.count("\n", 0, block.start(1)) + 1
            for i, raw in enumerate(block.group(1).splitlines()):
                line = raw.removeprefix("$ ")
                if line.startswith("slipguard "):
                    found += [
                        (f"docs/{path.name}:{first + i}", words)
                        for words in _segments(line)
                        if len(words) > 1 and words[0] == "slipguard" and words[1] in COMMANDS
                    ]
    return found


def test_every_docs_command_parses() -> None:
    commands = _doc_commands()
    assert len(commands) >= 10
    for where, words in commands:
        _parse(words, where)


def _run(line: ConsoleLine, folder: Path) -> tuple[subprocess.CompletedProcess[str], float]:
    start = time.perf_counter()
    done = subprocess.run(
        ["bash", "-c", line.run], cwd=folder, env=_environment(), capture_output=True, text=True, check=False
    )
    return done, time.perf_counter() - start


def _check(line: ConsoleLine, done: subprocess.CompletedProcess[str]) -> None:
    assert done.returncode == line.status, (
        f"README.md:{line.number}: `{line.run}` exited {done.returncode}, expected {line.status}\n"
        f"stdout:\n{done.stdout[-3000:]}\nstderr:\n{done.stderr[-3000:]}"
    )
    if line.status:  # a refused input: one message, no traceback
        assert "Traceback" not in done.stderr and done.stderr.count("error:") == 1, done.stderr


@pytest.mark.parametrize("line", [ln for ln in LINES if ln.status], ids=lambda line: f"README.md:{line.number}")
def test_readme_lines_documented_to_fail_fail_so(line: ConsoleLine, tmp_path: Path) -> None:
    done, _ = _run(line, tmp_path)
    _check(line, done)
    assert not list(tmp_path.iterdir()), "a refused command left a file"


@pytest.mark.slow
def test_readme_console_lines_run_in_order(tmp_path: Path) -> None:
    """Every ``$`` line, top to bottom, in one empty folder (minutes: evaluate, sweep, MuJoCo)."""
    for line in LINES:
        done, seconds = _run(line, tmp_path)
        print(f"--- {seconds:6.1f} s  README.md:{line.number}: {line.run}\n{done.stdout}")  # shown with -rP
        _check(line, done)


@pytest.mark.slow
def test_readme_python_example_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "the README has no Python example"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace: dict[str, object] = {}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    assert (tmp_path / "run.csv").is_file() and (tmp_path / "run.png").is_file()
    closed = namespace["closed"]
    assert closed.gross_slip[-1] < 0.5e-3  # type: ignore[attr-defined]
