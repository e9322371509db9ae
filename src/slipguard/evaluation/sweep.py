"""Parameter sweeps: a grid (or random draws) of scenarios, run on Dask, scored.

A sweep takes one scenario and varies some of its numbers: each ``--vary``
names a parameter and a range.  On a grid, the points are the product of
``numpy.linspace(lo, hi, n)`` over the parameters (the last one varies
fastest); with ``samples=N`` they are ``N`` draws uniform in ``[lo, hi]``
from ``numpy.random.default_rng(seed)`` (whole-number parameters: uniform
integers in ``[lo, hi]``).  Each point is simulated, open loop and scored as
a detection run (as ``slipguard evaluate`` scores it, with the stand-in
friction estimate ``0.98 mu_d``), or, with a controller, closed loop and
scored as a control run.

Parameter names address the scenario: ``contact.mu_s``, ``sensor.noise_t``,
``actuator.tau``, ``truth.utilisation``, ``duration``, or the bare field name
(``mu_s``, ``noise_t``, ``tau``): the names of the four sections do not
collide.  Every range is checked against the rule of the format for its field
before any work starts (one :class:`~slipguard.errors.ScenarioError`).  Rules
between two fields:

- ``mu_d <= mu_s``: when ``mu_s`` is varied and ``mu_d`` is not, a point whose
  ``mu_s`` falls below the scenario's ``mu_d`` runs with ``mu_d`` clamped down to
  ``mu_s`` (the row's ``mu_d`` column says so, and the result's notes); when both
  are varied, a point with ``mu_d > mu_s`` is an error.
- ``fn_min < fn_max`` (actuator): a point that breaks it is an error.

Reproducibility: the points (and random draws) are made up front, in one
process; each point's sensor noise is seeded from ``(seed, index)`` (or left
as the scenario's with ``common_noise=True``); results are ordered by index,
not completion.  The same seed gives the same table with any number of
workers, serially or on a cluster.

Dask is an optional extra (``pip install 'slipguard[sweep]'``).  Without it a
sweep runs serially in this process, with a warning; asking for a scheduler
address without it is an error.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import re
import time
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from slipguard.errors import ScenarioError, SlipguardError
from slipguard.scenario import Actuator, Scenario, load_scenario
from slipguard.scenario.loader import check_simulable

__all__ = ["Vary", "SweepResult", "sweep", "parse_vary", "resolve_name", "sweep_points", "point_scenarios",
           "run_point", "PARAMETERS", "MAX_POINTS", "CONTROL_COLUMNS", "DETECTION_COLUMNS"]  # fmt: skip

#: the largest number of points a sweep may have
MAX_POINTS = 100_000
#: how long to wait for a scheduler or the cluster to start, s
CONNECT_TIMEOUT = 60.0

_SECTIONS = ("contact", "sensor", "actuator", "truth")
_POSITIVE, _NONNEG = (0.0, math.inf, False, True), (0.0, math.inf, True, True)


def _rule(lo: float, hi: float, lo_closed: bool, hi_closed: bool, integer: bool = False) -> dict[str, Any]:
    return {"lo": lo, "hi": hi, "lo_closed": lo_closed, "hi_closed": hi_closed, "integer": integer}


#: every parameter a sweep may vary: dotted name -> its rule of the format (an interval, whole or not)
PARAMETERS: dict[str, dict[str, Any]] = {
    "duration": _rule(*_POSITIVE),
    **{f"contact.{k}": _rule(*_POSITIVE) for k in ("m", "k", "M", "sigma0", "mu_s", "mu_d", "nu0")},
    **{f"contact.{k}": _rule(*_NONNEG) for k in ("beta", "sigma1", "sigma2")},
    "sensor.rate": _rule(*_POSITIVE),
    **{f"sensor.{k}": _rule(*_NONNEG) for k in ("noise_t", "noise_n", "resolution")},
    "sensor.dropout": _rule(0.0, 1.0, True, False),
    "sensor.seed": _rule(0.0, math.inf, True, True, integer=True),
    "sensor.delay": _rule(0.0, math.inf, True, True, integer=True),
    "actuator.tau": _rule(*_NONNEG),
    "actuator.rate_limit": _rule(0.0, math.inf, False, True),
    "actuator.fn_min": _rule(*_NONNEG),
    "actuator.fn_max": _rule(*_POSITIVE),
    "truth.utilisation": _rule(0.0, 1.0, False, True),
    **{f"truth.{k}": _rule(*_NONNEG) for k in ("min_sliding_velocity", "min_event", "merge_gap")},
}

#: the score columns of a detection sweep
DETECTION_COLUMNS = ("events", "detected", "delay_median_ms", "false_alarms", "fa_per_min")
#: the score columns of a control sweep
CONTROL_COLUMNS = ("slip_mm", "fn_mean", "fn_peak", "efficiency", "lost")

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf"


@dataclass(frozen=True)
class Vary:
    """One varied parameter and its range.

    Parameters
    ----------
    name : str
        Dotted name, e.g. ``"contact.mu_s"`` (see :data:`PARAMETERS`).
    lo, hi : float
        The range, in the parameter's unit (SI), ``lo <= hi``.
    n : int
        Grid values, ``numpy.linspace(lo, hi, n)`` (ignored by random draws).
    """

    name: str
    lo: float
    hi: float
    n: int = 1

    def grid(self) -> np.ndarray:
        """The grid values of this parameter."""
        return np.linspace(self.lo, self.hi, self.n)


def resolve_name(name: str, spec: str | None = None) -> str:
    """The dotted name of a parameter given bare (``mu_s``) or dotted (``contact.mu_s``).

    Parameters
    ----------
    name : str
        The name.
    spec : str, optional
        The whole ``--vary`` text, for the message.

    Raises
    ------
    ScenarioError
        When no parameter of the scenario has that name.
    """
    key = name.strip()
    if key in PARAMETERS:
        return key
    matches = [p for p in PARAMETERS if p.split(".")[-1] == key]
    if len(matches) == 1:
        return matches[0]
    names = ", ".join(sorted(p.split(".")[-1] for p in PARAMETERS))
    msg = (f"--vary {spec or name!r}: {key!r} is no such scenario parameter; expected one of {names} "
           "(or dotted, e.g. contact.mu_s)")
    raise ScenarioError(msg)


def _number(text: str, spec: str) -> float:
    if not re.fullmatch(_NUMBER, text.strip()):
        msg = f"--vary {spec!r}: {text.strip()!r} is not a number; expected NAME=LO:HI:N, e.g. mu_s=0.5:1.0:6"
        raise ScenarioError(msg)
    return float(text)


def parse_vary(spec: str, *, samples: bool = False) -> Vary:
    """Parse ``NAME=LO:HI:N`` (grid), ``NAME=LO:HI`` (random draws only) or ``NAME=VALUE``.

    Parameters
    ----------
    spec : str
        The ``--vary`` text.
    samples : bool
        Whether the sweep draws random points (then ``N`` may be left out and is ignored).

    Returns
    -------
    Vary
        Checked against the rule of the format of its parameter.
    """
    name, sep, rng = spec.partition("=")
    if not sep or not name.strip():
        msg = f"--vary {spec!r}: expected NAME=LO:HI:N, e.g. mu_s=0.5:1.0:6"
        raise ScenarioError(msg)
    dotted = resolve_name(name, spec)
    parts = rng.split(":")
    if len(parts) == 1:
        v = _number(parts[0], spec)
        return _checked(Vary(dotted, v, v, 1), spec)
    if len(parts) == 2 and not samples:
        msg = f"--vary {spec!r}: a grid needs the number of values, NAME=LO:HI:N (LO:HI alone only with --samples)"
        raise ScenarioError(msg)
    if len(parts) not in (2, 3):
        msg = f"--vary {spec!r}: expected NAME=LO:HI:N, e.g. mu_s=0.5:1.0:6"
        raise ScenarioError(msg)
    lo, hi = _number(parts[0], spec), _number(parts[1], spec)
    n = 2 if len(parts) == 2 else _count(parts[2], spec)
    return _checked(Vary(dotted, lo, hi, n), spec)


def _count(text: str, spec: str) -> int:
    if not re.fullmatch(r"\s*\d+\s*", text) or int(text) < 1:
        msg = f"--vary {spec!r}: N = {text.strip()!r} must be a whole number >= 1"
        raise ScenarioError(msg)
    return int(text)


def _describe(rule: Mapping[str, Any]) -> str:
    left = "[" if rule["lo_closed"] else "("
    right = "]" if rule["hi_closed"] and math.isfinite(rule["hi"]) else ")"
    hi = "inf" if math.isinf(rule["hi"]) else f"{rule['hi']:g}"
    kind = "a whole number in " if rule["integer"] else ""
    return f"{kind}{left}{rule['lo']:g}, {hi}{right}"


def _inside(value: float, rule: Mapping[str, Any]) -> bool:
    lo_ok = value >= rule["lo"] if rule["lo_closed"] else value > rule["lo"]
    hi_ok = value <= rule["hi"] if rule["hi_closed"] else value < rule["hi"]
    return bool(lo_ok and hi_ok and (not rule["integer"] or float(value).is_integer()))


def _checked(v: Vary, spec: str) -> Vary:
    if not (math.isfinite(v.lo) and math.isfinite(v.hi)):
        msg = f"--vary {spec!r}: the range must be finite"
        raise ScenarioError(msg)
    if v.lo > v.hi:
        msg = f"--vary {spec!r}: LO = {v.lo:g} must be <= HI = {v.hi:g}"
        raise ScenarioError(msg)
    if v.n > 1 and v.lo == v.hi:
        msg = f"--vary {spec!r}: LO = HI gives {v.n} equal values; give one value, NAME={v.lo:g}"
        raise ScenarioError(msg)
    rule = PARAMETERS[v.name]
    for end in (v.lo, v.hi):
        if not _inside(end, rule):
            msg = f"--vary {spec!r}: {v.name} = {end:g} is outside its range; {v.name} must be {_describe(rule)}"
            raise ScenarioError(msg)
    if rule["integer"] and v.n > 1 and not np.all(np.linspace(v.lo, v.hi, v.n) % 1 == 0):
        msg = (f"--vary {spec!r}: {v.name} takes whole numbers, but linspace({v.lo:g}, {v.hi:g}, {v.n}) "
               "does not give whole numbers; choose N so that (HI - LO) / (N - 1) is whole")  # fmt: skip
        raise ScenarioError(msg)
    return v


def _as_vary(items: Mapping[str, Any] | Sequence[Vary | str], samples: bool) -> list[Vary]:
    """Normalise the ``vary`` argument of :func:`sweep`."""
    if isinstance(items, Mapping):
        out = [_from_mapping(name, value, samples) for name, value in items.items()]
    else:
        out = [parse_vary(v, samples=samples) if isinstance(v, str) else _checked(v, v.name) for v in items]
    if not out:
        msg = "a sweep needs at least one --vary NAME=LO:HI:N"
        raise ScenarioError(msg)
    names = [v.name for v in out]
    for name in names:
        if names.count(name) > 1:
            msg = f"--vary: {name} is given twice; give each parameter once"
            raise ScenarioError(msg)
    return out


def _from_mapping(name: str, value: Any, samples: bool) -> Vary:
    dotted = resolve_name(name)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return _checked(Vary(dotted, float(value), float(value), 1), name)
    if isinstance(value, str):
        return parse_vary(f"{name}={value}", samples=samples)
    parts = tuple(value)
    if len(parts) == 2 and samples:
        parts = (*parts, 2)
    if len(parts) != 3:
        msg = f"vary[{name!r}] = {value!r}: expected (lo, hi, n), a number, or 'LO:HI:N'"
        raise ScenarioError(msg)
    return _checked(Vary(dotted, float(parts[0]), float(parts[1]), int(parts[2])), name)


def sweep_points(vary: Sequence[Vary], samples: int | None = None, seed: int = 0) -> list[dict[str, float]]:
    """The points of a sweep: one dict of dotted name -> value per point, in index order.

    Parameters
    ----------
    vary : sequence of Vary
        The varied parameters.
    samples : int, optional
        Random draws instead of the grid (uniform in each range).
    seed : int
        Seed of :func:`numpy.random.default_rng` for the draws.
    """
    if samples is not None:
        if not (isinstance(samples, int) and samples >= 1):
            msg = f"--samples = {samples!r} must be a whole number >= 1"
            raise ScenarioError(msg)
        rng = np.random.default_rng(seed)
        cols = {v.name: _draws(rng, v, samples) for v in vary}
        return [{name: float(col[i]) for name, col in cols.items()} for i in range(samples)]
    size = math.prod(v.n for v in vary)
    if size > MAX_POINTS:
        msg = f"the grid has {size} points; at most {MAX_POINTS} (use fewer values or --samples)"
        raise ScenarioError(msg)
    mesh = np.meshgrid(*(v.grid() for v in vary), indexing="ij")
    flat = [m.ravel() for m in mesh]
    return [{v.name: float(col[i]) for v, col in zip(vary, flat, strict=True)} for i in range(size)]


def _draws(rng: np.random.Generator, v: Vary, n: int) -> np.ndarray:
    if PARAMETERS[v.name]["integer"]:
        return rng.integers(int(v.lo), int(v.hi), size=n, endpoint=True).astype(float)
    return rng.uniform(v.lo, v.hi, size=n)


def _noise_seed(seed: int, index: int) -> int:
    """The sensor seed of point ``index``: independent streams from ``(seed, index)``."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint32)[0])


def _section(scenario: Scenario, name: str) -> Any:
    if name == "actuator":
        return scenario.actuator or Actuator()
    return getattr(scenario, name)


def _apply(scenario: Scenario, values: Mapping[str, float], index: int) -> tuple[Scenario, list[str]]:
    """The scenario of one point, with its notes (clamps)."""
    changes: dict[str, dict[str, Any]] = {s: {} for s in _SECTIONS}
    top: dict[str, Any] = {}
    for name, value in values.items():
        section, _, key = name.rpartition(".")
        target = changes[section] if section else top
        target[key] = int(value) if PARAMETERS[name]["integer"] else float(value)
    for section, ch in changes.items():
        if ch:
            top[section] = replace(_section(scenario, section), **ch)
    out = scenario.replace(**top)
    return _cross_rules(out, values, index)


def _cross_rules(s: Scenario, values: Mapping[str, float], index: int) -> tuple[Scenario, list[str]]:
    notes: list[str] = []
    c = s.contact
    if c.mu_d > c.mu_s:
        if "contact.mu_d" in values:
            msg = (f"sweep point {index} ({_point_text(values)}): contact.mu_d = {c.mu_d:g} must be <= "
                   f"contact.mu_s = {c.mu_s:g}; narrow the ranges")  # fmt: skip
            raise ScenarioError(msg)
        notes.append(f"point {index}: mu_d clamped from {c.mu_d:g} to mu_s = {c.mu_s:g}")
        s = s.replace(contact=c.replace(mu_d=c.mu_s))
    a = s.actuator
    if a is not None and not a.fn_max > a.fn_min:
        msg = (f"sweep point {index} ({_point_text(values)}): actuator.fn_max = {a.fn_max:g} must be > "
               f"actuator.fn_min = {a.fn_min:g}; narrow the ranges")  # fmt: skip
        raise ScenarioError(msg)
    check_simulable(s, f"sweep point {index} ({_point_text(values)})")  # the rules slipguard adds (format.md)
    return s, notes


def _point_text(values: Mapping[str, float]) -> str:
    return ", ".join(f"{k.split('.')[-1]}={v:g}" for k, v in values.items())


def point_scenarios(scenario: Scenario, points: Sequence[Mapping[str, float]], seed: int = 0,
                    common_noise: bool = False) -> tuple[list[Scenario], list[str]]:  # fmt: skip
    """The scenario of every point, in index order, and the notes (clamped values).

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    points : sequence of mapping
        From :func:`sweep_points`.
    seed : int
        Each point's sensor seed is drawn from ``(seed, index)`` (unless
        ``sensor.seed`` is varied, or ``common_noise``).
    common_noise : bool
        Keep the scenario's own sensor seed at every point (the same noise
        realisation everywhere, scaled: common random numbers).
    """
    out: list[Scenario] = []
    notes: list[str] = []
    for i, values in enumerate(points):
        s, n = _apply(scenario, values, i)
        if not common_noise and "sensor.seed" not in values:
            s = s.replace(sensor=replace(s.sensor, seed=_noise_seed(seed, i)))
        out.append(s.replace(name=f"{scenario.label}[{i}]"))
        notes.extend(n)
    return out, notes


# ----------------------------------------------------------------------------
# one point


def _detection_scores(scenario: Scenario, method: str) -> dict[str, Any]:
    from slipguard.estimation.detector import detect
    from slipguard.evaluation.scores import score_detection
    from slipguard.evaluation.suite import MU_FACTOR
    from slipguard.sim import simulate

    run = simulate(scenario)
    log = {"t": run.t, "ft": run.ft, "fn": run.fn, "base": run.base}
    result = detect(log, scenario.contact, mu=MU_FACTOR * scenario.contact.mu_d, method=method)
    score = score_detection(run.t, result.alarm, run.events())
    median = 1e3 * float(np.median(score.delays)) if score.delays else None
    return {"events": score.events, "detected": score.detected, "delay_median_ms": median,
            "false_alarms": score.false_alarms, "fa_per_min": score.false_alarm_rate,
            "minutes": score.minutes}  # fmt: skip


def _control_scores(scenario: Scenario, controller: str, method: str) -> dict[str, Any]:
    from slipguard.evaluation.control_scores import closed_loop_run, control_score
    from slipguard.evaluation.suite import MU_FACTOR

    run = closed_loop_run(scenario, controller, MU_FACTOR * scenario.contact.mu_d, method=method)
    row = control_score(run, controller)
    return {k: row[k] for k in (*CONTROL_COLUMNS, "creep_mm")}


def warm_up(method: str = "kf", controller: str | None = None) -> float:
    """Run one tiny point, so that a process has loaded the compiled kernels; seconds it took.

    Parameters
    ----------
    method : str
        Detection method.
    controller : str, optional
        Grip controller.
    """
    t0 = time.perf_counter()
    s = Scenario(duration=0.05)
    if controller is None:
        _detection_scores(s, method)
    else:
        _control_scores(s, controller, method)
    return time.perf_counter() - t0


def run_point(index: int, scenario: Scenario, method: str = "kf", controller: str | None = None) -> dict[str, Any]:
    """Simulate and score one point (what each Dask task runs).

    Parameters
    ----------
    index : int
        The point's index (returned, to order results).
    scenario : Scenario
        The point's scenario.
    method : str
        Detection method (of the detector, or of the controller's detector).
    controller : str, optional
        Closed loop with this controller; open-loop detection otherwise.

    Returns
    -------
    dict
        ``index`` and the scores (:data:`DETECTION_COLUMNS` or :data:`CONTROL_COLUMNS`).
    """
    if controller is None:
        scores = _detection_scores(scenario, method)
    else:
        scores = _control_scores(scenario, controller, method)
    return {"index": index, **scores}


# ----------------------------------------------------------------------------
# executors


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        return None
    return distributed


def _progress_bar(total: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc="sweep", unit="run", disable=not enabled, leave=False)


def _run_serial(scenarios: Sequence[Scenario], method: str, controller: str | None,
                progress: bool) -> list[dict[str, Any]]:  # fmt: skip
    out = []
    with _progress_bar(len(scenarios), progress) as bar:
        for i, s in enumerate(scenarios):
            out.append(run_point(i, s, method, controller))
            bar.update(1)
    return out


def _gather(client: Any, scenarios: Sequence[Scenario], method: str, controller: str | None,
            progress: bool, timeout: float | None) -> tuple[list[dict[str, Any]], float, float]:  # fmt: skip
    """The scores of every point on a cluster, the seconds the workers took to warm up and to compute."""
    from distributed import as_completed

    t0 = time.perf_counter()
    client.run(warm_up, method, controller)
    t1 = time.perf_counter()
    futures = [client.submit(run_point, i, s, method, controller, pure=False) for i, s in enumerate(scenarios)]
    rows: list[dict[str, Any] | None] = [None] * len(futures)
    try:
        with _progress_bar(len(futures), progress) as bar:
            for fut in as_completed(futures, timeout=timeout):
                row = fut.result()
                rows[row["index"]] = row
                bar.update(1)
    except SlipguardError:
        raise
    except TimeoutError as exc:
        msg = f"the sweep did not finish within {timeout:g} s"
        raise SlipguardError(msg) from exc
    finally:
        client.cancel(futures)
    return [r for r in rows if r is not None], t1 - t0, time.perf_counter() - t1


def _run_dask(scenarios: Sequence[Scenario], method: str, controller: str | None, progress: bool,
              scheduler: Any, workers: int | None,
              timeout: float | None) -> tuple[list[dict[str, Any]], dict[str, Any]]:  # fmt: skip
    distributed = _distributed()
    t0 = time.perf_counter()
    if hasattr(scheduler, "submit"):  # an existing distributed.Client
        rows, *spent = _gather(scheduler, scenarios, method, controller, progress, timeout)
        return rows, _timing(t0, spent, _n_workers(scheduler))
    if scheduler is not None:
        try:
            client_cm = distributed.Client(scheduler, timeout=CONNECT_TIMEOUT)
        except OSError as exc:
            msg = f"cannot connect to the Dask scheduler at {scheduler!r} ({exc})"
            raise SlipguardError(msg) from exc
        with client_cm as client:
            rows, *spent = _gather(client, scenarios, method, controller, progress, timeout)
            return rows, _timing(t0, spent, _n_workers(client))
    n = workers or os.cpu_count() or 1
    with local_cluster(n) as client:
        rows, *spent = _gather(client, scenarios, method, controller, progress, timeout)
        return rows, _timing(t0, spent, n)


def _timing(t0: float, spent: Sequence[float], n: int) -> dict[str, Any]:
    warm, compute = spent
    total = time.perf_counter() - t0
    return {"workers": n, "startup_seconds": total - warm - compute, "warmup_seconds": warm,
            "compute_seconds": compute}  # fmt: skip


@contextlib.contextmanager
def local_cluster(workers: int) -> Iterator[Any]:
    """A Dask client on a local cluster of ``workers`` processes, one thread each; closed on exit.

    Parameters
    ----------
    workers : int
        Worker processes, >= 1.
    """
    distributed = _distributed()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "port in use": harmless, another cluster's dashboard
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=logging.CRITICAL)  # fmt: skip
    with cluster, distributed.Client(cluster, timeout=CONNECT_TIMEOUT) as client:
        client.wait_for_workers(workers, timeout=CONNECT_TIMEOUT)
        yield client


def _n_workers(client: Any) -> int:
    try:
        return len(client.scheduler_info().get("workers", {}))
    except Exception:  # noqa: BLE001 - an informational figure only
        return 0


# ----------------------------------------------------------------------------
# the result


@dataclass
class SweepResult:
    """The scores of every point of a sweep, in index order.

    Parameters
    ----------
    parameters : list of str
        The varied parameters (dotted names), the first columns of each row.
    rows : list of dict
        Per point: ``index``, the parameter values (bare names; ``mu_d`` too
        when it was clamped), then the scores (:data:`DETECTION_COLUMNS` with
        ``minutes``, or :data:`CONTROL_COLUMNS`).
    mode : {"detection", "control"}
        What was scored.
    meta : dict
        The sweep's settings: scenario, method, controller, samples, seed,
        workers, seconds (wall-clock), backend.
    notes : list of str
        What was changed to keep points valid, and fallbacks.
    """

    parameters: list[str]
    rows: list[dict[str, Any]]
    mode: str
    meta: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def columns(self) -> list[str]:
        """The score columns of this sweep's mode."""
        return list(DETECTION_COLUMNS if self.mode == "detection" else CONTROL_COLUMNS)

    def to_json(self, path: str | Path | None = None) -> str:
        """The result as JSON text (``parameters, mode, meta, notes, rows``); also written to ``path``."""
        doc = {"parameters": self.parameters, "mode": self.mode, "meta": self.meta, "notes": self.notes,
               "rows": self.rows}  # fmt: skip
        text = json.dumps(doc, indent=1, default=_json_default) + "\n"
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    def to_pandas(self) -> Any:
        """The rows as a :class:`pandas.DataFrame` indexed by ``index`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as exc:
            msg = "SweepResult.to_pandas needs pandas: pip install pandas"
            raise SlipguardError(msg) from exc
        return pd.DataFrame(self.rows).set_index("index")

    def table(self) -> str:
        """An aligned text table, one line per point."""
        keys = ["index", *_param_keys(self.rows), *self.columns]
        body = [[_cell(r.get(k)) for k in keys] for r in self.rows]
        heads = [_HEADS.get(k, k) for k in keys]
        widths = [max(len(x) for x in col) for col in zip(heads, *body, strict=True)]
        lines = ["  ".join(x.rjust(w) for x, w in zip(line, widths, strict=True)) for line in (heads, *body)]
        lines.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


_HEADS = {"delay_median_ms": "med_ms", "false_alarms": "FA", "fa_per_min": "FA/min", "detected": "found"}
_SCORES = {"index", "minutes", *DETECTION_COLUMNS, *CONTROL_COLUMNS, "creep_mm"}


def _param_keys(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    keys: list[str] = []
    for r in rows:
        keys.extend(k for k in r if k not in _SCORES and k not in keys)
    return keys


def _cell(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def _json_default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    msg = f"not JSON serialisable: {type(x).__name__}"
    raise TypeError(msg)


def _rows(points: Sequence[Mapping[str, float]], scenarios: Sequence[Scenario], scores: Sequence[dict[str, Any]],
          clamped: bool) -> list[dict[str, Any]]:  # fmt: skip
    rows = []
    for values, s, sc in zip(points, scenarios, scores, strict=True):
        row: dict[str, Any] = {"index": sc["index"]}
        row.update({k.split(".")[-1]: v for k, v in values.items()})
        if clamped:
            row["mu_d"] = s.contact.mu_d
        row.update({k: v for k, v in sc.items() if k != "index"})
        rows.append(row)
    return rows


# ----------------------------------------------------------------------------
# the entry point


def _check_mode(scenario: Scenario, method: str, controller: str | None) -> None:
    from slipguard.estimation.detector import METHODS

    if method not in METHODS:
        msg = f"unknown detection method {method!r}; expected one of {', '.join(METHODS)}"
        raise SlipguardError(msg)
    if controller is None:
        return
    from slipguard.control.registry import CONTROLLER_NAMES

    if controller not in CONTROLLER_NAMES:
        msg = f"unknown controller {controller!r}; expected one of {', '.join(CONTROLLER_NAMES)}"
        raise SlipguardError(msg)


def _execute(scenarios: Sequence[Scenario], method: str, controller: str | None, progress: bool, scheduler: Any,
             workers: int | None,
             timeout: float | None) -> tuple[list[dict[str, Any]], dict[str, Any], list[str]]:  # fmt: skip
    notes: list[str] = []
    if workers == 0 and scheduler is None:
        return _run_serial(scenarios, method, controller, progress), {"backend": "serial", "workers": 0}, notes
    if _distributed() is None:
        if scheduler is not None:
            msg = "--scheduler needs Dask: pip install 'slipguard[sweep]'"
            raise SlipguardError(msg)
        note = "Dask is not installed (pip install 'slipguard[sweep]'): the sweep runs serially in this process"
        warnings.warn(note, RuntimeWarning, stacklevel=3)
        notes.append(note)
        return _run_serial(scenarios, method, controller, progress), {"backend": "serial", "workers": 0}, notes
    scores, timing = _run_dask(scenarios, method, controller, progress, scheduler, workers, timeout)
    backend = "dask-local" if scheduler is None else "dask"
    return scores, {"backend": backend, **timing}, notes


def sweep(
    scenario: Scenario | str | Path,
    vary: Mapping[str, Any] | Sequence[Vary | str],
    *,
    samples: int | None = None,
    seed: int = 0,
    controller: str | None = None,
    method: str = "kf",
    scheduler: Any = None,
    workers: int | None = None,
    progress: bool = True,
    common_noise: bool = False,
    timeout: float | None = None,
) -> SweepResult:
    """Run a grid (or random draws) of variations of a scenario and score each run.

    Parameters
    ----------
    scenario : Scenario, str or Path
        The base scenario (a file, a built-in name or a Scenario).
    vary : mapping or sequence
        The varied parameters: ``"NAME=LO:HI:N"`` strings or :class:`Vary`
        objects, or a mapping ``{name: (lo, hi, n) | value | "LO:HI:N"}``.
        Names as in :func:`resolve_name`; values in SI units.
    samples : int, optional
        ``samples`` random draws uniform in each range instead of the grid.
    seed : int
        Seed of the draws and of every point's sensor noise.
    controller : str, optional
        Closed loop with this grip controller (``"kf"``, ``"constant"``,
        ``"increase-only"``, ``"cone"``), scored as control runs; default:
        open-loop detection runs.
    method : {"kf", "cone", "highpass", "innovation"}
        Detection method (of the controller's detector in closed loop).
    scheduler : str or distributed.Client, optional
        Address of a running Dask scheduler (``"tcp://host:8786"``) or a
        Client; default: a local cluster of ``workers`` processes.
    workers : int, optional
        Worker processes of the local cluster, one thread each (default: the
        number of cores); ``0``: serially in this process, no Dask.
    progress : bool
        A progress bar on standard error.
    common_noise : bool
        The scenario's own sensor seed at every point instead of one drawn
        from ``(seed, index)``.
    timeout : float, optional
        Give up after this many seconds of waiting for results.

    Returns
    -------
    SweepResult
        One row per point, in index order.

    Raises
    ------
    ScenarioError
        A bad parameter name or range, or a point that breaks a rule of the format.
    SlipguardError
        An unknown method or controller, or a scheduler that cannot be reached.
    """
    base = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    items = _as_vary(vary, samples is not None)
    _check_mode(base, method, controller)
    if workers is not None and workers < 0:
        msg = f"--workers = {workers} must be >= 0 (0: serially, in this process)"
        raise SlipguardError(msg)
    points = sweep_points(items, samples, seed)
    scenarios, notes = point_scenarios(base, points, seed, common_noise)
    t0 = time.perf_counter()
    scores, info, more = _execute(scenarios, method, controller, progress, scheduler, workers, timeout)
    seconds = time.perf_counter() - t0
    info.setdefault("compute_seconds", seconds)
    clamped = any("mu_d clamped" in n for n in notes)
    rows = _rows(points, scenarios, scores, clamped)
    meta = {"scenario": base.label, "method": method, "controller": controller, "samples": samples, "seed": seed,
            "points": len(points), "common_noise": common_noise, "seconds": seconds, **info}  # fmt: skip
    mode = "detection" if controller is None else "control"
    return SweepResult([v.name for v in items], rows, mode, meta, notes + more)

