"""The fit's parameter names and option values, in a module that imports nothing.

The command line's parser (``slipguard fit --help``) shows them; importing
them from here does not import the simulator and its compiled kernels, which
the rest of the package needs (:mod:`slipguard.estimation.identification`
loads its other names on first use).
"""

from __future__ import annotations

__all__ = ["FITTABLE", "DEFAULT_FREE", "FN_CUTOFF", "KEEP"]

#: parameters that may be fitted (M is fixed, a number or "fixed")
FITTABLE = ("m", "k", "beta", "sigma0", "sigma1", "sigma2", "mu_s", "mu_d", "nu0")
#: the default free set: the friction parameters of the LuGre model
DEFAULT_FREE = ("sigma0", "sigma1", "mu_s", "mu_d", "nu0")
#: default cut-off of the zero-phase low-pass applied to the measured fn, Hz
FN_CUTOFF = 50.0
#: what a fit writes: only the determined parameters (the others at their start), or all of them
KEEP = ("determined", "all")
