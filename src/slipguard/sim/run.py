"""The result of a simulation: one row per sensor sample, the columns of format v1."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from slipguard.scenario.schema import Scenario
from slipguard.sim.truth import SlipEvent, slip_events

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from slipguard.io.log_model import Log

__all__ = ["Run", "COLUMNS", "CLOSED_LOOP_COLUMNS"]

#: the output columns of format v1, in order
COLUMNS = (
    "t",
    "ft",
    "fn",
    "ft_true",
    "fn_true",
    "load",
    "base",
    "x1",
    "x2",
    "x3",
    "x4",
    "x5",
    "v_rel",
    "rho",
    "w",
    "slip_disp",
    "sliding",
    "gross_slip",
)
#: the columns a closed-loop run adds
CLOSED_LOOP_COLUMNS = ("fn_cmd", "residual", "alarm", "mu_hat")


@dataclass(frozen=True, eq=False)
class Run:
    """A simulated run: the output table of format v1 as numpy arrays.

    Every column is an attribute (``run.ft``, ``run.sliding``, ...) and an item
    (``run["ft"]``).  A run unpacks as ``t, ft, fn = run``: time and the two
    measured forces, what a robot's sensor gives.

    Parameters
    ----------
    scenario : Scenario
        The scenario that was run.
    data : dict of str to ndarray
        The columns, each one value per sample.
    stats : dict
        Integrator statistics (accepted and rejected steps).
    """

    scenario: Scenario
    data: dict[str, NDArray[Any]]
    stats: dict[str, int] = field(default_factory=dict)

    def __getattr__(self, name: str) -> NDArray[Any]:
        data: dict[str, NDArray[Any]] = self.__dict__.get("data", {})
        if name in data:
            return data[name]
        msg = f"{type(self).__name__!s} has no column or attribute {name!r}"
        raise AttributeError(msg)

    def __getitem__(self, name: str) -> NDArray[Any]:
        return self.data[name]

    def __iter__(self) -> Iterator[NDArray[Any]]:
        return iter((self.data["t"], self.data["ft"], self.data["fn"]))

    def __len__(self) -> int:
        return len(self.data["t"])

    @property
    def columns(self) -> tuple[str, ...]:
        """Column names in output order."""
        return tuple(self.data)

    def events(self) -> list[SlipEvent]:
        """The ground-truth slip events (docs/format.md, "Slip events")."""
        return slip_events(self.data["t"], self.data["sliding"], self.scenario.truth)

    def to_log(self) -> Log:
        """What a robot records of this run, as a log: ``t, ft, fn, base`` and the external ``load``.

        The columns are read-only views of the run's (no copy); the log's
        source is the scenario's label.  This is what ``detect``, ``explore``
        and ``fit`` read of a run.

        Returns
        -------
        slipguard.io.logs.Log
            The log (``has_base`` True: a run records its base, at rest or not).
        """
        from slipguard.io.log_model import Log

        d = self.data
        return Log._viewed(d["t"], d["ft"], d["fn"], d["base"], self.scenario.label, d.get("load"))

    def to_numpy(self) -> NDArray[np.float64]:
        """The table as one (samples, columns) float array."""
        return np.column_stack([np.asarray(self.data[c], dtype=float) for c in self.data])

    def to_pandas(self) -> Any:
        """The table as a :class:`pandas.DataFrame` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.data)

    def to_csv(self, path: str | Path) -> None:
        """Write the table as CSV (a lost sample is an empty field).

        Parameters
        ----------
        path : str or Path
            The file; written whole or not at all.
        """
        from slipguard.io.tables import write_csv

        write_csv(path, self.data)

    def to_parquet(self, path: str | Path) -> None:
        """Write the table as Parquet (needs pyarrow).

        Parameters
        ----------
        path : str or Path
            The file; written whole or not at all.
        """
        from slipguard.io.tables import write_parquet

        write_parquet(path, self.data)

    def plot(self, path: str | Path | None = None) -> Figure:
        """Draw forces and load, utilisation and sliding velocity, slip events shaded.

        Parameters
        ----------
        path : str or Path, optional
            Where to save the figure (PNG, SVG or PDF by its suffix).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from slipguard.plot.run import plot_run

        return plot_run(self, path)
