"""Identification of the contact's parameters from a recorded log (docs/method.md, section 5).

The log's inputs (the measured normal force, the base position, the load when
the log has them) drive the model; its free parameters are fitted by
nonlinear least squares on the simulated against the measured tangential
force, with standard errors from the Jacobian at the solution and a verdict,
per parameter, on whether the log determines it at all.  See
docs/identification.md for the formulation, the choices and what each kind of
log excites (measured).

The package, by responsibility:

- :mod:`.problem`: the model's inputs from the log, the free parameters in
  log coordinates, the residuals and their Jacobian;
- :mod:`.solve`: :func:`fit`, least squares from several starts and the
  refit of the determined parameters;
- :mod:`.uncertainty`: standard errors, correlations and the verdicts, per
  parameter and on the whole fit;
- :mod:`.result`: :class:`FitResult` (summary, scenario, figure) and
  :class:`FitRefusedError`.

The TOML writer is :func:`slipguard.scenario.writer.scenario_toml`
(re-exported here).
"""

import importlib
from typing import TYPE_CHECKING, Any

from slipguard.estimation.identification._names import DEFAULT_FREE, FITTABLE, FN_CUTOFF, KEEP

if TYPE_CHECKING:
    from slipguard.estimation.identification.problem import (
        fit_scenario,
        simulate_ft,
        smooth_fn,
    )
    from slipguard.estimation.identification.result import FitRefusedError, FitResult
    from slipguard.estimation.identification.solve import START_SPREAD, fit
    from slipguard.estimation.identification.uncertainty import (
        CORR_LIMIT,
        FOLLOW_CORR,
        MISFIT_RATIO,
        MISFIT_REFUSE,
        MISFIT_SIGNAL,
        REL_SE_LIMIT,
    )
    from slipguard.estimation.identification.uncertainty import _covariance as _covariance  # for the tests
    from slipguard.scenario.writer import scenario_toml

__all__ = [
    "fit",
    "FitResult",
    "fit_scenario",
    "scenario_toml",
    "smooth_fn",
    "simulate_ft",
    "FITTABLE",
    "DEFAULT_FREE",
    "REL_SE_LIMIT",
    "CORR_LIMIT",
    "FOLLOW_CORR",
    "MISFIT_RATIO",
    "START_SPREAD",
    "FN_CUTOFF",
    "MISFIT_REFUSE",
    "MISFIT_SIGNAL",
    "KEEP",
    "FitRefusedError",
]

#: where each name not in _names lives (imported on first use: the simulator and its kernels come with them)
_WHERE = {
    "fit_scenario": "problem",
    "simulate_ft": "problem",
    "smooth_fn": "problem",
    "FitRefusedError": "result",
    "FitResult": "result",
    "START_SPREAD": "solve",
    "fit": "solve",
    "CORR_LIMIT": "uncertainty",
    "FOLLOW_CORR": "uncertainty",
    "MISFIT_RATIO": "uncertainty",
    "MISFIT_REFUSE": "uncertainty",
    "MISFIT_SIGNAL": "uncertainty",
    "REL_SE_LIMIT": "uncertainty",
    "_covariance": "uncertainty",
}


def __getattr__(name: str) -> Any:
    """Import the package's names on first use (PEP 562), so that the light ones load alone."""
    if name == "scenario_toml":
        return importlib.import_module("slipguard.scenario.writer").scenario_toml
    if name in _WHERE:
        return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)
