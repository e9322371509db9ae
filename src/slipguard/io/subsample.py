"""A bounded, evenly spread subsample of a long log, the same whether it is read at once or in chunks.

Statistics that need the whole log (the noise estimates, the peak normal
force, the median time step) are taken from at most :data:`MAX_SAMPLES`
samples: the whole log when it is that short, else blocks of
:data:`BLOCK` consecutive samples, block ``k`` kept when ``k`` is a multiple
of a stride ``m``, the smallest power of two that keeps at most
``MAX_SAMPLES // BLOCK`` blocks.  The kept blocks span the whole log evenly
(between half and all of ``MAX_SAMPLES`` samples), and a reader that sees the
log chunk by chunk (:class:`BlockSampler`) keeps exactly the blocks
:func:`block_ranges` gives for the final length, with bounded memory: it
halves its blocks whenever they grow past the bound.  Statistics are
computed within blocks (a difference never spans two blocks).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MAX_SAMPLES", "BLOCK", "block_ranges", "blocks_of", "BlockSampler"]

#: most samples a whole-log statistic is taken from
MAX_SAMPLES = 200_000
#: samples per block of the subsample
BLOCK = 10_000
_MAX_BLOCKS = MAX_SAMPLES // BLOCK


def _stride(n: int) -> int:
    """Blocks between kept blocks for a log of ``n`` samples (a power of two)."""
    nblocks = -(-n // BLOCK)
    m = 1
    while -(-nblocks // m) > _MAX_BLOCKS:
        m *= 2
    return m


def block_ranges(n: int) -> list[tuple[int, int]]:
    """``(start, stop)`` sample indices of the subsample of a log of ``n`` samples.

    Parameters
    ----------
    n : int
        Number of samples of the log.

    Returns
    -------
    list of (int, int)
        One range ``(0, n)`` when ``n <= MAX_SAMPLES``, else the kept blocks.
    """
    if n <= MAX_SAMPLES:
        return [(0, n)]
    m = _stride(n)
    return [(k * BLOCK, min((k + 1) * BLOCK, n)) for k in range(0, -(-n // BLOCK), m)]


def blocks_of(values: ArrayLike) -> list[NDArray[np.float64]]:
    """The subsample of one whole column, as a list of blocks (views).

    Parameters
    ----------
    values : array_like, shape (n,)
        The column (any unit).

    Returns
    -------
    list of ndarray
        ``values[start:stop]`` for each range of :func:`block_ranges`.
    """
    x = np.asarray(values, dtype=float)
    return [x[a:b] for a, b in block_ranges(x.size)]


class BlockSampler:
    """Collects the subsample of :func:`block_ranges` from a log read chunk by chunk.

    Feed every chunk in order with :meth:`add`; :meth:`blocks` then gives the
    same blocks as :func:`blocks_of` on the whole column.  Memory stays under
    about ``2 * MAX_SAMPLES`` values per column.

    Parameters
    ----------
    names : sequence of str
        The columns to collect.
    """

    def __init__(self, names: tuple[str, ...] | list[str]) -> None:
        self.names = tuple(names)
        self.n = 0
        self.stride = 1
        self._parts: dict[int, dict[str, list[NDArray[np.float64]]]] = {}

    def add(self, columns: Mapping[str, NDArray[np.float64]]) -> None:
        """Take the next chunk: ``columns[name]`` for every collected name, one length."""
        size = len(columns[self.names[0]])
        start, stop = self.n, self.n + size
        stride = _stride(stop)
        if stride != self.stride:
            self.stride = stride
            self._parts = {j: p for j, p in self._parts.items() if j % stride == 0}
        for k in range(start // BLOCK, -(-stop // BLOCK)):
            if k % stride == 0:
                a, b = max(k * BLOCK, start) - start, min((k + 1) * BLOCK, stop) - start
                part = self._parts.setdefault(k, {name: [] for name in self.names})
                for name in self.names:
                    part[name].append(np.array(columns[name][a:b], dtype=float))
        self.n = stop

    def blocks(self, name: str) -> list[NDArray[np.float64]]:
        """The blocks of column ``name`` for the samples seen so far (as :func:`blocks_of` would give)."""
        if self.n <= MAX_SAMPLES:
            parts = [np.concatenate(self._parts[k][name]) for k in sorted(self._parts)]
            return [np.concatenate(parts)] if parts else [np.zeros(0)]
        keep = {a // BLOCK for a, _ in block_ranges(self.n)}
        return [np.concatenate(self._parts[k][name]) for k in sorted(self._parts) if k in keep]
