"""The sweep's library errors name sweep()'s arguments; the command line words the same errors with its flags."""

from __future__ import annotations

import pytest

from slipguard.cli.main import main
from slipguard.evaluation import sweep as sw
from slipguard.scenario import load_scenario

FLAGS = {"vary": "--vary", "samples": "--samples", "workers": "--workers", "scheduler": "--scheduler"}


@pytest.mark.parametrize("spec", ["foo=1:2:3", "mu_s=a:1:3", "mu_s=0.5:1", "mu_s", "dropout=0:1:2", "noise_t=0:1:0"])
def test_a_bad_vary_names_the_argument_in_the_library_and_the_flag_on_the_command_line(spec: str) -> None:
    with pytest.raises(sw.SweepArgumentError) as info:
        sw.parse_vary(spec)
    text, worded = str(info.value), info.value.worded(FLAGS)
    assert "--" not in text and text.startswith(f"vary {spec!r}: ")
    assert worded.startswith(f"--vary {spec!r}: ") and worded.replace("--", "") == text


def test_samples_and_workers_are_named_as_sweep_takes_them() -> None:
    scenario = load_scenario("ramp-to-slip").replace(duration=0.2)
    with pytest.raises(sw.SweepArgumentError, match=r"^workers = -1 must be >= 0") as info:
        sw.sweep(scenario, ["mu_s=0.7:0.9:2"], workers=-1, progress=False)
    assert info.value.worded(FLAGS).startswith("--workers = -1")
    with pytest.raises(sw.SweepArgumentError, match=r"^samples = 0 must be") as info:
        sw.sweep(scenario, ["mu_s=0.7:0.9"], samples=0, workers=0, progress=False)
    with pytest.raises(sw.SweepArgumentError, match=r"only with samples\)$"):
        sw.parse_vary("mu_s=0.5:1")


def test_the_command_line_prints_its_flags(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "ramp-to-slip", "--vary", "mu_s=0.5:1", "--workers", "0", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "slipguard sweep: error: --vary 'mu_s=0.5:1': a grid needs the number of values, NAME=LO:HI:N "
        "(LO:HI alone only with --samples)"
    ]
