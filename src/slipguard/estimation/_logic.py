"""The detection statistic and the alarm latch of the detector (compiled).

See docs/detection.md, section 5.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from numba import types as nt

from slipguard._jit import njit

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    from numpy.typing import NDArray

__all__ = ["cusum", "alarm"]

_F8 = nt.float64
_V = nt.float64[::1]
_R = nt.Array(nt.float64, 1, "C", readonly=True)  # read only here (a writable array converts to it)


# one explicit signature each: compiled once, at import (or loaded from the cache)
@njit((_V, nt.int64, _F8, _F8, _F8), cache=True)
def cusum(sc: NDArray[np.float64], i: int, z: float, kappa: float, cap: float) -> float:
    gp: float = min(max(0.0, sc[i] + z - kappa), cap)
    gm: float = min(max(0.0, sc[i + 1] - z - kappa), cap)
    sc[i] = gp
    sc[i + 1] = gm
    return max(gp, gm)


@njit((_R, _F8, _F8, _F8, _F8, nt.boolean), cache=True)
def alarm(par: NDArray[np.float64], ft: float, fn: float, gf: float, gs: float, alarmed: bool) -> tuple[float, bool]:
    """The statistic (alarm level 1) and the latched alarm."""
    mu = par[3]
    limit = mu * max(fn, 0.0)  # mu_hat fn, N
    stat = gf * par[12]
    if mu > 0.0 and abs(ft) >= par[4] * limit:
        stat = max(stat, gs * par[13])
    if not alarmed:
        alarmed = stat >= 1.0
    else:
        alarmed = gf >= par[8] * par[1] or (mu > 0.0 and abs(ft) >= par[5] * limit)
    return stat, alarmed
