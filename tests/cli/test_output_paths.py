"""A bad output path is refused before any work, with one message and exit 2, and leaves nothing behind."""

from __future__ import annotations

import pytest

from slipguard.cli.main import main
from slipguard.scenario import load_scenario
from slipguard.sim import simulate


@pytest.fixture(scope="module")
def log_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "log.csv"
    simulate(load_scenario("ramp-to-slip").replace(duration=0.3)).to_csv(path)
    return path


def _refused(argv, tmp_path, capsys, bad):
    status = main(argv)
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, lines
    assert f"{bad}: folder {bad.parent} does not exist" in lines[0]
    assert list(tmp_path.iterdir()) == []  # no CSV left behind


def test_simulate_plot_into_missing_folder(tmp_path, capsys):
    out, bad = tmp_path / "run.csv", tmp_path / "figs" / "run.png"
    _refused(["simulate", "ramp-to-slip", "-o", str(out), "--plot", str(bad)], tmp_path, capsys, bad)


def test_detect_plot_into_missing_folder(tmp_path, log_csv, capsys):
    out, bad = tmp_path / "det.csv", tmp_path / "figs" / "det.png"
    argv = ["detect", str(log_csv), "--contact", "ramp-to-slip", "-o", str(out), "--plot", str(bad)]
    _refused(argv, tmp_path, capsys, bad)


def test_detect_output_into_missing_folder(tmp_path, log_csv, capsys):
    bad = tmp_path / "out" / "det.csv"
    _refused(["detect", str(log_csv), "--contact", "ramp-to-slip", "-o", str(bad)], tmp_path, capsys, bad)


@pytest.mark.parametrize(
    "argv",
    [
        ["explore", "explore-fn3", "--json", "{bad}"],
        ["evaluate", "ramp-to-slip", "--json", "{bad}"],
        ["sweep", "ramp-to-slip", "--vary", "mu_s=0.8:0.9:2", "--json", "{bad}"],
        ["bench", "--quick", "--json", "{bad}"],
        ["control", "grip-release", "--mu", "0.8", "-o", "{bad}"],
        ["fit", "{log}", "--contact", "ramp-to-slip", "-o", "{bad}"],
    ],
    ids=lambda a: a[0],
)
def test_every_command_checks_its_outputs_first(tmp_path, log_csv, capsys, argv):
    bad = tmp_path / "missing" / "out.json"
    _refused([a.format(bad=bad, log=log_csv) for a in argv], tmp_path, capsys, bad)
