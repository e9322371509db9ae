"""The detection statistic and the alarm latch of the detector (compiled).

See docs/detection.md, section 5.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from numba import types as nt

from slipguard._jit import njit
from slipguard.estimation._layout import PAR_H, PAR_INV_H, PAR_MU, PAR_NEAR, PAR_OFF, PAR_RELEASE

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
    mu = par[PAR_MU]
    limit = mu * max(fn, 0.0)  # mu_hat fn, N
    stat = gf * par[PAR_INV_H]
    if mu > 0.0 and abs(ft) >= par[PAR_NEAR] * limit:
        stat = max(stat, gs * par[PAR_INV_H + 1])
    if not alarmed:
        alarmed = stat >= 1.0
    else:
        alarmed = gf >= par[PAR_OFF] * par[PAR_H] or (mu > 0.0 and abs(ft) >= par[PAR_RELEASE] * limit)
    return stat, alarmed
