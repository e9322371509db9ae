"""Where the compiled kernels are cached, also when the installed package is read only.

numba caches each compiled function next to its source, in ``__pycache__``.
Where that folder cannot be written (a system-wide or read-only install, a
container image), numba would fall back to a per-user folder, and where that
cannot be written either it would refuse to cache, so every process would
compile the kernels again (minutes).  :func:`configure` runs when
``slipguard`` is imported, before numba is: if ``NUMBA_CACHE_DIR`` is unset
and the package's kernel folders are not writable, it points numba at
``$XDG_CACHE_HOME/slipguard/numba`` (``~/.cache/...``), or at a folder in the
system's temporary directory when that fails too.  ``NUMBA_CACHE_DIR`` set by
the user always wins.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

__all__ = ["configure", "cache_dir", "KERNEL_DIRS"]

#: the package's folders whose modules hold compiled (cached) kernels
KERNEL_DIRS = ("sim", "estimation")


def _writable(folder: Path) -> bool:
    """Whether a file can be created in ``folder`` (created if missing)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".slipguard-probe-"):
            pass
    except OSError:
        return False
    return True


def _fallback() -> Path | None:
    """A writable folder for the cache outside the package, or None."""
    xdg = os.environ.get("XDG_CACHE_HOME")
    home = Path(xdg) if xdg else Path.home() / ".cache"
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    for folder in (home / "slipguard" / "numba", Path(tempfile.gettempdir()) / f"slipguard-numba-{uid}"):
        if _writable(folder):
            return folder
    return None


def cache_dir() -> Path | None:
    """The folder the kernels are cached in: ``NUMBA_CACHE_DIR``, or None for numba's in-package ``__pycache__``."""
    value = os.environ.get("NUMBA_CACHE_DIR")
    return Path(value) if value else None


def configure() -> Path | None:
    """Point numba's cache outside the package when the package cannot be written.

    Returns
    -------
    Path or None
        The cache folder chosen (or the user's ``NUMBA_CACHE_DIR``); None when
        numba caches next to the sources as usual, or when no folder is
        writable (then the kernels compile in every process).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return cache_dir()
    package = Path(__file__).resolve().parent
    if all(_writable(package / name / "__pycache__") for name in KERNEL_DIRS):
        return None
    folder = _fallback()
    if folder is None:
        return None
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    numba = sys.modules.get("numba")
    if numba is not None:  # imported before slipguard: its configuration was read already
        numba.config.CACHE_DIR = str(folder)
    return folder
