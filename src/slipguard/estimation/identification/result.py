"""The outcome of a fit: :class:`FitResult` (summary, scenario, figure) and :class:`FitRefusedError`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from slipguard.errors import EstimationError
from slipguard.io.tables import atomic_path
from slipguard.scenario.schema import Contact, Scenario, Sensor
from slipguard.scenario.writer import scenario_toml

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["FitResult", "FitRefusedError"]


@dataclass(frozen=True, eq=False)
class FitResult:
    """The outcome of :func:`fit`.

    Attributes
    ----------
    contact : Contact
        The fitted contact (the fixed parameters as given).
    estimates : dict of str to float
        Fitted value of each free parameter, SI units.
    std_errors : dict of str to float
        Standard error of each estimate, same units (``inf`` when the log
        does not constrain it at all).
    well_determined : dict of str to bool
        False where the log cannot determine the parameter (see ``reasons``).
    rms : float
        Root mean square of the residual (simulated minus measured ft), N.
    n_samples : int
        Samples in the fit (lost samples left out).
    simulated : ndarray
        Simulated ft at the solution, N, one per log sample.
    t : ndarray
        Log times, s.
    measured : ndarray
        Measured ft, N (NaN at lost samples).
    fn : ndarray
        The normal force that drove the model, N (smoothed as asked).
    start : Contact
        The starting point of the fit.
    correlation : ndarray, shape (p, p)
        Correlation matrix of the estimates, in the order of ``free``.
    reasons : dict of str to str
        Why a parameter is poorly determined ("" when it is well determined).
    free : tuple of str
        The free parameters, in order.
    nfev : int
        Simulations run by the optimiser (Jacobian columns included).
    elapsed : float
        Wall-clock time of the fit, s.
    message : str
        The optimiser's termination message.
    inputs : Scenario
        The scenario that replays the log's inputs with the fitted contact.
    source : str
        The log's source, for labels.
    noise : float
        White-noise std of the measured ft estimated from the log itself, N.
    warnings : tuple of str
        What makes the whole fit suspect (a residual far above the noise:
        a local minimum, or a model that cannot reproduce the log).
    written : tuple of str
        The free parameters whose fitted values are in ``contact`` (with
        ``keep="determined"``, the well determined ones, refitted with the
        others at their start; with ``keep="all"``, every one).
    keep : str
        ``"determined"`` or ``"all"`` (see :func:`fit`).
    rms_all : float
        Residual RMS of the fit with every free parameter at its estimate, N
        (``rms`` is that of ``contact``, the model handed over).
    notes : tuple of str
        How the start was set from the log, what was refitted, the object
        set for detection, the detector check.
    noise_n : float
        White-noise std of the measured fn estimated from the log itself, N.
    """

    contact: Contact
    estimates: dict[str, float]
    std_errors: dict[str, float]
    well_determined: dict[str, bool]
    rms: float
    n_samples: int
    simulated: NDArray[np.float64]
    t: NDArray[np.float64]
    measured: NDArray[np.float64]
    fn: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    start: Contact = field(default_factory=Contact)
    correlation: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    reasons: dict[str, str] = field(default_factory=dict)
    free: tuple[str, ...] = ()
    nfev: int = 0
    elapsed: float = 0.0
    message: str = ""
    inputs: Scenario | None = None
    source: str = "<log>"
    noise: float = 0.0
    warnings: tuple[str, ...] = ()
    written: tuple[str, ...] = ()
    keep: str = "all"
    rms_all: float = math.nan
    notes: tuple[str, ...] = ()
    noise_n: float = 0.0

    @property
    def relative_errors(self) -> dict[str, float]:
        """Relative standard error of each estimate (``inf`` for an estimate of 0)."""
        return {n: _relative(self.std_errors[n], self.estimates[n]) for n in self.free}

    def summary(self) -> str:
        """One line per parameter (estimate, standard error, verdict), then the residual RMS."""
        lines = []
        width = max((len(n) for n in self.free), default=4)
        for name in self.free:
            value, se = self.estimates[name], self.std_errors[name]
            rel = _relative(se, value)
            rel_text = f"{100 * rel:.2g} %" if math.isfinite(rel) else "inf"
            verdict = "determined" if self.well_determined[name] else f"POORLY DETERMINED ({self.reasons[name]})"
            written = getattr(self.contact, name)
            if name in self.written and not math.isclose(written, value, rel_tol=1e-9):
                fate = f"-> written at {written:.6g}, moved off its bound (see the notes)"
            elif name in self.written and not self.well_determined[name]:
                fate = f"-> written (--keep all): {written:.6g}"
            elif name in self.written:
                fate = f"-> written: {getattr(self.contact, name):.6g}"
            else:
                fate = f"-> NOT written: kept at its start {getattr(self.contact, name):.6g}"
            lines.append(f"{name:<{width}} = {value:.6g} +/- {se:.3g} ({rel_text})  {verdict}  {fate}")
        lines.append(
            f"residual RMS {self.rms:.4g} N of the model written (all free parameters at their "
            f"estimates: {self.rms_all:.4g} N), ft noise level {self.noise:.3g} N, over {self.n_samples} "
            f"samples; {self.nfev} simulations, {self.elapsed:.2f} s"
        )
        lines += [f"note: {n}" for n in self.notes]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def to_scenario(self, template: Scenario | None = None) -> Scenario:
        """A scenario with the fitted contact.

        Parameters
        ----------
        template : Scenario, optional
            Keep everything of this scenario but its ``[contact]``.  Without
            it: the log's inputs as ``table`` signals over the log's duration
            (replaying the fit), the sensor at the log's rate (to 12
            significant digits: 1000 Hz, not 1/median of the time steps'
            rounding) with the noise of ft and fn measured in the log
            (``noise``, ``noise_n``), so that a simulation of it looks like
            the log.
        """
        if template is not None:
            return template.replace(contact=self.contact)
        if self.inputs is None:  # pragma: no cover - fit always sets it
            msg = "this FitResult has no inputs to write; pass a template scenario"
            raise EstimationError(msg)
        rate = float(f"{self.inputs.sensor.rate:.12g}")
        sensor = Sensor(rate=rate, noise_t=float(self.noise), noise_n=float(self.noise_n))
        return self.inputs.replace(contact=self.contact, sensor=sensor)

    def to_scenario_toml(self, template: Scenario | None = None) -> str:
        """The scenario of :meth:`to_scenario` as format-v1 TOML (loadable by ``load_scenario``).

        Parameters
        ----------
        template : Scenario, optional
            The scenario whose sensor, inputs and truth are kept (see :meth:`to_scenario`).
        """
        return scenario_toml(self.to_scenario(template))

    def write_scenario(self, path: str | Path, template: Scenario | None = None) -> Path:
        """Write :meth:`to_scenario_toml` to ``path`` atomically (no partial file on error).

        Parameters
        ----------
        path : str or Path
            The scenario file to write.
        template : Scenario, optional
            The scenario whose sensor, inputs and truth are kept (see :meth:`to_scenario`).
        """
        text = self.to_scenario_toml(template)
        path = Path(path)
        with atomic_path(path) as tmp:
            Path(tmp).write_text(text, encoding="utf-8")
        return path

    def plot(self, path: str | Path | None = None) -> Figure:
        """Report figure: measured and simulated ft with fn, and the residual below.

        Parameters
        ----------
        path : str or Path, optional
            Where to save the figure (closing it).
        """
        from slipguard.plot.identification import plot_fit

        return plot_fit(self, path)


def _relative(se: float, value: float) -> float:
    return se / abs(value) if value != 0 else math.inf


class FitRefusedError(EstimationError):
    """A fit whose model cannot be handed over: it does not reproduce the log, or builds no detector.

    Parameters
    ----------
    message : str
        The reason, with a hint.
    result : FitResult, optional
        The fit that was refused (for diagnosis: its summary and figure).
    """

    def __init__(self, message: str, result: FitResult | None = None) -> None:
        super().__init__(message)
        self.result = result
