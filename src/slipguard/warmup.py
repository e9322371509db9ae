"""Compile the kernels ahead of use: ``slipguard warmup``, and the demo's first step.

slipguard's simulator, detector, baseline detectors and sampled-model table
are compiled with numba (one explicit signature each) and loaded from numba's
cache (see :mod:`slipguard._cache` for where it is).  Until the cache holds
them, a run interprets them while a background process compiles them (see
:mod:`slipguard._jit`).  :func:`warmup` does that work up front, saying what it
is doing, and compiles the groups in parallel worker processes (they write the
cache, this process then loads from it); the background compile is
:func:`warmup` run by :func:`_background`.
"""

from __future__ import annotations

import importlib
import json
import os
import resource
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["KERNELS", "warmup", "is_cached", "last_compile"]

#: the groups of compiled kernels and the module whose import compiles (or loads) each,
#: the longest to compile first
KERNELS = {
    "detector": "slipguard.estimation._kernel",
    "simulator": "slipguard.sim.integrator",
    "baselines": "slipguard.estimation.baselines",
    "sampling": "slipguard.estimation._sampling",
    "sliding": "slipguard.estimation.sliding",
}


def _source(module: str) -> Path:
    """The source file of a module of the package, without importing it."""
    root = Path(__file__).resolve().parent
    return root.joinpath(*module.split(".")[1:]).with_suffix(".py")


def is_cached(group: str) -> bool | None:
    """Whether numba's cache holds compiled code of a kernel group (None: cannot tell).

    Parameters
    ----------
    group : str
        A key of :data:`KERNELS`.

    Returns
    -------
    bool or None
        True when the cache folder numba would use for the group's source
        holds an index for it (the code may still be recompiled if the source
        changed since), False when it holds none.
    """
    try:
        from numba.core import caching, config
    except ImportError:  # pragma: no cover - numba is a dependency
        return None
    source = _source(KERNELS[group])

    def locator(name: str) -> Any:  # numba >= 0.61 dropped the underscore; a private class, so Any
        cls = getattr(caching, name, None) or getattr(caching, f"_{name}")
        return cls(lambda: None, str(source))  # a stand-in function: only its line number is read

    try:
        if getattr(config, "CACHE_DIR", ""):  # set from the environment at import: no static attribute
            found = locator("UserProvidedCacheLocator")
        else:
            found = locator("InTreeCacheLocator")
            try:
                found.ensure_cache_path()
            except OSError:
                found = locator("UserWideCacheLocator")
        folder = Path(found.get_cache_path())
    except Exception:  # noqa: BLE001 - numba's private API: when it changes, say "cannot tell"
        return None
    return any(folder.glob(f"{source.stem}.*.nbi"))


#: seconds between two "still compiling" lines while kernels compile (none when quiet)
TICK = 5.0


def _say(echo: Callable[[str], None] | None, text: str) -> None:
    if echo is not None:
        echo(text)


@contextmanager
def _ticker(echo: Callable[[str], None] | None, what: Callable[[], str]) -> Iterator[None]:
    """Say every :data:`TICK` s what is still going on (``what()``, read at each tick) and for how long.

    A compile gives no output of its own for tens of seconds; this line is
    the user's sign that it goes on.  Nothing is said when ``echo`` is None
    or ``what()`` is empty; nothing after the block ends.
    """
    if echo is None:
        yield
        return
    stop = threading.Event()
    t0 = time.perf_counter()

    def tick() -> None:
        while not stop.wait(TICK):
            text = what()
            if text:
                echo(f"  {text}: {time.perf_counter() - t0:.0f} s so far")

    thread = threading.Thread(target=tick, name="slipguard-warmup-ticker", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


def warmup(
    groups: Sequence[str] | None = None, *, jobs: int = 2, echo: Callable[[str], None] | None = None
) -> dict[str, float]:
    """Compile (or load from the cache) the kernels of the given groups.

    Parameters
    ----------
    groups : sequence of str, optional
        Keys of :data:`KERNELS` (default: all of them).
    jobs : int
        Processes compiling at the same time: this one and ``jobs - 1``
        workers, which take the longest groups not in the cache yet (1: this
        process compiles every group, one after the other).
    echo : callable, optional
        Called with one line of text per stage (e.g. ``print``); None is quiet.

    Returns
    -------
    dict
        Seconds each group took to be ready in this process, s (the workers'
        compile time included).
    """
    from slipguard import _cache, _jit

    _cache.configure()
    with _ticker(echo, lambda: "still waiting for the background compile" if _jit.compile_status() else ""):
        _jit.wait_background("warmup" if echo is not None else None)
    with _ticker(echo if _jit.interpreted() else None, lambda: "still compiling the kernels this process imported"):
        _jit.require()  # compile here (or load), also what this process imported interpreted
    names = list(KERNELS) if groups is None else list(groups)
    for name in names:
        if name not in KERNELS:
            msg = f"unknown kernel group {name!r}; expected one of {', '.join(KERNELS)}"
            raise ValueError(msg)
    cold = [name for name in names if is_cached(name) is not True and KERNELS[name] not in sys.modules]
    if cold:
        where = _cache.cache_dir() or "next to the package's sources (__pycache__)"
        _say(
            echo,
            f"compiling the {', '.join(cold)} kernels: the first run in an environment does this "
            f"(about a minute on 2 cores), later runs load them from the cache in {where}",
        )
    t0 = time.perf_counter()
    # the biggest cold groups compile in worker processes (they write the cache)
    # while this process compiles the others; then this process loads theirs
    background = [name for name in KERNELS if name in cold][: max(jobs - 1, 0)] if len(cold) > 1 else []
    env = dict(os.environ, SLIPGUARD_JIT="compile")
    workers = {
        name: subprocess.Popen(
            [sys.executable, "-c", f"import {KERNELS[name]}"],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for name in background
    }
    done: dict[str, float] = {}

    def compiling() -> str:
        left = [n for n in cold if n not in done]
        return f"still compiling the {', '.join(left)} kernel{'s' if len(left) > 1 else ''}" if left else ""

    with _ticker(echo if cold else None, compiling):
        for name in [*[n for n in names if n not in workers], *workers]:
            if name in workers:
                workers[name].wait()  # a failed worker leaves the compiling (and its error) to this process
            t = time.perf_counter()
            importlib.import_module(KERNELS[name])
            done[name] = time.perf_counter() - (t0 if name in workers else t)
            if name in cold:
                _say(echo, f"  {name}: ready in {done[name]:.1f} s")
    if cold:
        _say(echo, f"kernels ready in {time.perf_counter() - t0:.1f} s")
    return done


def _note(folder: Path | None = None) -> Path:
    """The file where the last background compile (for a cache folder) recorded what it cost."""
    from slipguard import _jit

    return _jit._lock_path(folder).with_suffix(".json")


def last_compile(folder: Path | None = None) -> dict[str, float] | None:
    """What the last background compile of the kernels cost (see :mod:`slipguard._jit`), or None.

    Parameters
    ----------
    folder : Path, optional
        The ``NUMBA_CACHE_DIR`` it compiled into (default: this process's cache folder).

    Returns
    -------
    dict or None
        ``wall`` and ``cpu`` (its processor time, user + system), s, and
        ``finished`` (Unix time, s).
    """
    try:
        data = json.loads(_note(folder).read_text())
        return {key: float(data[key]) for key in ("wall", "cpu", "finished")}
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _background(lock: str) -> int:
    """The background compile: every group in this process, at low priority; removes ``lock`` when done."""
    t0 = time.perf_counter()
    try:
        try:
            os.nice(10)
        except OSError:  # pragma: no cover
            pass
        warmup(jobs=1)
        usage = resource.getrusage(resource.RUSAGE_SELF)
        cpu = usage.ru_utime + usage.ru_stime
        _note().write_text(json.dumps({"wall": time.perf_counter() - t0, "cpu": cpu, "finished": time.time()}))
    finally:
        Path(lock).unlink(missing_ok=True)
    return 0
