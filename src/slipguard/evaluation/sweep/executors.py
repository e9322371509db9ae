"""Running a sweep's points: one point (simulate and score), serially or on Dask (a local cluster or a scheduler)."""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeAlias

import numpy as np

from slipguard.control.protocol import Controller
from slipguard.errors import SlipguardError
from slipguard.evaluation.sweep.result import CONTROL_COLUMNS
from slipguard.evaluation.sweep.spec import SweepArgumentError
from slipguard.scenario import Scenario

__all__ = [
    "run_point",
    "warm_up",
    "local_cluster",
    "CONNECT_TIMEOUT",
    "ControllerFactory",
    "controller_label",
    "built_controller",
]

#: how long to wait for a scheduler or the cluster to start, s
CONNECT_TIMEOUT = 60.0

#: what builds the controller of one point: called with the point's Scenario, returns a fresh controller
ControllerFactory: TypeAlias = Callable[[Scenario], Controller]


def controller_label(controller: object) -> str:
    """The controller as the rows name it: its name, or the factory's (a partial's function's) ``__name__``.

    Parameters
    ----------
    controller : str or callable
        A controller's name, or a factory.
    """
    if isinstance(controller, str):
        return controller
    func = controller.func if isinstance(controller, functools.partial) else controller
    return str(getattr(func, "__name__", type(controller).__name__))


def built_controller(factory: ControllerFactory, scenario: Scenario) -> Controller:
    """The factory's controller for one point, refused with a reason if it is not one.

    Parameters
    ----------
    factory : callable
        Called with the point's scenario.
    scenario : Scenario
        The point's scenario.

    Raises
    ------
    SweepArgumentError
        The factory returned something without ``update(ft, fn, base)``.
    """
    built = factory(scenario)
    if not callable(getattr(built, "update", None)):
        msg = (
            f"controller: the factory {controller_label(factory)} returned {type(built).__name__}, not a "
            "controller (an object with update(ft, fn, base))"
        )
        raise SweepArgumentError(msg)
    return built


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
    return {
        "events": score.events,
        "detected": score.detected,
        "delay_median_ms": median,
        "false_alarms": score.false_alarms,
        "fa_per_min": score.false_alarm_rate,
        "minutes": score.minutes,
    }


def _control_scores(scenario: Scenario, controller: str | ControllerFactory, method: str) -> dict[str, Any]:
    from slipguard.evaluation.control_scores import closed_loop_run, control_score
    from slipguard.evaluation.suite import MU_FACTOR

    if isinstance(controller, str):
        run = closed_loop_run(scenario, controller, MU_FACTOR * scenario.contact.mu_d, method=method)
    else:
        run = closed_loop_run(scenario, built_controller(controller, scenario))
    row = control_score(run, controller_label(controller))
    return {k: row[k] for k in (*CONTROL_COLUMNS, "creep_mm")}


def warm_up(method: str = "kf", controller: str | ControllerFactory | None = None) -> float:
    """Run one tiny point, so that a process has loaded the compiled kernels; seconds it took.

    Parameters
    ----------
    method : str
        Detection method.
    controller : str or callable, optional
        Grip controller, by name; for a factory, the tiny point runs the KF
        controller instead (the factory may not suit the default scenario,
        and the closed loop's kernels are the same).
    """
    t0 = time.perf_counter()
    s = Scenario(duration=0.05)
    if controller is None:
        _detection_scores(s, method)
    else:
        _control_scores(s, controller if isinstance(controller, str) else "kf", method)
    return time.perf_counter() - t0


def run_point(
    index: int, scenario: Scenario, method: str = "kf", controller: str | ControllerFactory | None = None
) -> dict[str, Any]:
    """Simulate and score one point (what each Dask task runs).

    Parameters
    ----------
    index : int
        The point's index (returned, to order results).
    scenario : Scenario
        The point's scenario.
    method : str
        Detection method (of the detector, or of the controller's detector).
    controller : str or callable, optional
        Closed loop with this controller (a name, or a factory called with
        ``scenario``); open-loop detection otherwise.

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


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        return None
    return distributed


def _progress_bar(total: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc="sweep", unit="run", disable=not enabled, leave=False)


def _run_serial(
    scenarios: Sequence[Scenario], method: str, controller: str | ControllerFactory | None, progress: bool
) -> list[dict[str, Any]]:
    out = []
    with _progress_bar(len(scenarios), progress) as bar:
        for i, s in enumerate(scenarios):
            out.append(run_point(i, s, method, controller))
            bar.update(1)
    return out


def _gather(
    client: Any,
    scenarios: Sequence[Scenario],
    method: str,
    controller: str | ControllerFactory | None,
    progress: bool,
    timeout: float | None,
) -> tuple[list[dict[str, Any]], float, float]:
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


def _run_dask(
    scenarios: Sequence[Scenario],
    method: str,
    controller: str | ControllerFactory | None,
    progress: bool,
    scheduler: Any,
    workers: int | None,
    timeout: float | None,
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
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
    return {"workers": n, "startup_seconds": total - warm - compute, "warmup_seconds": warm, "compute_seconds": compute}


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
        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
        )
    with cluster, distributed.Client(cluster, timeout=CONNECT_TIMEOUT) as client:
        client.wait_for_workers(workers, timeout=CONNECT_TIMEOUT)
        yield client


def _n_workers(client: Any) -> int:
    try:
        return len(client.scheduler_info().get("workers", {}))
    except Exception:  # noqa: BLE001 - an informational figure only
        return 0
