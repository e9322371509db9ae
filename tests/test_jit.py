"""The kernels' decorator: the interpreter gives the compiled numbers, the cache is used, a first run compiles once.

Nothing here is timed.  The compiled side of each comparison is this test
process's (``SLIPGUARD_JIT=compile``, see conftest); the interpreted side runs
in a fresh interpreter with ``SLIPGUARD_JIT=python``.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import slipguard
from slipguard import _jit

_SRC = Path(slipguard.__file__).resolve().parent

_RUN = """
import json, sys
import numpy as np
from slipguard import _jit
from slipguard.estimation.detector import detect
from slipguard.scenario.loader import load_scenario
from slipguard.sim.simulate import simulate
run = simulate(load_scenario("ramp-to-slip"))
res = detect(run, load_scenario("ramp-to-slip").contact, mu=0.588)
print(json.dumps({"interpreted": len(_jit.interpreted()), "ft": run["ft"].tolist(),
                  "residual": np.nan_to_num(res.residual, nan=1e300).tolist(), "alarm": res.alarm.tolist()}))
"""


def _fresh(code: str, mode: str, cache: Path) -> dict[str, object]:
    env = dict(os.environ, SLIPGUARD_JIT=mode, NUMBA_CACHE_DIR=str(cache))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def test_interpreter_gives_the_compiled_numbers_bit_for_bit(tmp_path: Path) -> None:
    from slipguard.estimation.detector import detect
    from slipguard.scenario.loader import load_scenario
    from slipguard.sim.simulate import simulate

    scenario = load_scenario("ramp-to-slip")
    run = simulate(scenario)
    res = detect(run, scenario.contact, mu=0.588)
    got = _fresh(_RUN, "python", tmp_path)
    assert got["interpreted"] > 20  # every kernel ran in the interpreter
    assert not list(tmp_path.rglob("*.nbi"))  # and nothing was compiled
    assert np.array_equal(np.asarray(got["ft"]), run["ft"])
    assert np.array_equal(np.asarray(got["residual"]), np.nan_to_num(res.residual, nan=1e300))
    assert np.array_equal(np.asarray(got["alarm"]), res.alarm)
    assert res.alarm.any()  # the comparison covers an alarm


def test_require_swaps_compiled_kernels_in_for_interpreted_ones(tmp_path: Path) -> None:
    code = """
import json
import numpy as np
from slipguard import _jit
_jit._started = True  # no background compile: require compiles here
import slipguard.estimation.baselines as b
from slipguard.estimation import baselines
before = [type(b._cone_step).__name__, type(b._run_cone).__name__]
ft = np.linspace(0.0, 1.0, 50); fn = np.ones(50)
out0 = [np.empty(50), np.empty(50), np.zeros(50, dtype=np.bool_)]
b._run_cone(ft, fn, 0.5, 0.01, *out0)
_jit.require()
after = [type(b._cone_step).__name__, type(b._run_cone).__name__]
out1 = [np.empty(50), np.empty(50), np.zeros(50, dtype=np.bool_)]
b._run_cone(ft, fn, 0.5, 0.01, *out1)
same = all(np.array_equal(x, y) for x, y in zip(out0, out1))
print(json.dumps({"before": before, "after": after, "same": same, "left": _jit.interpreted()}))
"""
    got = _fresh(code, "auto", tmp_path)
    assert got["before"] == ["function", "function"]
    assert got["after"] == ["CPUDispatcher", "CPUDispatcher"]
    assert got["same"] is True
    assert got["left"] == []
    assert list(tmp_path.rglob("baselines.*.nbi"))


def test_a_cached_kernel_loads_and_refuses_other_types(tmp_path: Path) -> None:
    code = """
import json
import numpy as np
import slipguard.estimation.baselines as b
from slipguard import _jit
kinds = type(b._cone_step).__name__
try:
    b._cone_step(np.zeros(2), "x", 1.0, 0.5, 0.01)
    refused = False
except TypeError:
    refused = True
print(json.dumps({"kind": kinds, "refused": refused, "left": _jit.interpreted()}))
"""
    _fresh("import slipguard.estimation.baselines; print('{}')", "compile", tmp_path)  # fills the cache
    got = _fresh(code, "auto", tmp_path)
    assert got == {"kind": "CPUDispatcher", "refused": True, "left": []}


def test_mode_refuses_an_unknown_value(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SLIPGUARD_JIT", "fast")
    monkeypatch.setattr(_jit, "_forced", None)
    with pytest.raises(ValueError, match=r"SLIPGUARD_JIT='fast': expected one of auto, compile, python"):
        _jit.mode()


def test_one_background_compile_at_a_time(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr("tempfile.gettempdir", lambda: str(tmp_path))
    started: list[list[str]] = []

    class _Proc:
        pid = os.getppid()  # a live process that is not this one

    def popen(args: list[str], **_: object) -> _Proc:
        started.append(args)
        return _Proc()

    monkeypatch.setattr(subprocess, "Popen", popen)
    monkeypatch.setattr(_jit, "_started", False)
    assert _jit.background_compile() == _Proc.pid
    assert _jit.compile_status() is not None and _jit.compile_status()["pid"] == _Proc.pid  # type: ignore[index]
    monkeypatch.setattr(_jit, "_started", False)  # another process: finds it running
    assert _jit.background_compile() is None
    assert len(started) == 1
    # a dead compile's lock is replaced
    _jit._lock_path().write_text(json.dumps({"pid": 2**22 + 12345}))
    assert _jit.compile_status() is None
    monkeypatch.setattr(_jit, "_started", False)
    assert _jit.background_compile() == _Proc.pid
    assert len(started) == 2


def test_every_kernel_goes_through_the_decorator() -> None:
    offenders = []
    for path in _SRC.rglob("*.py"):
        if path.parts[-2] == "bench" or path.name == "_jit.py":
            continue  # the benchmarks' own floors compile on purpose
        text = path.read_text()
        if re.search(r"@(numba|nb)\.njit\(\(", text):
            offenders.append(path.name)
    assert not offenders, f"kernels with an explicit signature must use slipguard._jit.njit: {offenders}"
