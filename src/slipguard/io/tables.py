"""Writing output tables as CSV and Parquet, atomically (no partial files)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slipguard.errors import SlipguardError

__all__ = ["write_csv", "write_parquet", "write_table", "atomic_path"]


class _Atomic:
    """Write to a temporary file beside ``path``; rename it into place on success."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def __enter__(self) -> Path:
        folder = self.path.parent if str(self.path.parent) else Path(".")
        if not folder.is_dir():
            msg = f"{self.path}: folder {folder} does not exist"
            raise SlipguardError(msg)
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".part", dir=folder)
        os.close(fd)
        self.tmp = Path(tmp)
        return self.tmp

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is None:
            os.replace(self.tmp, self.path)
        else:
            self.tmp.unlink(missing_ok=True)


def atomic_path(path: str | Path) -> _Atomic:
    """Context manager giving a temporary path that becomes ``path`` on success."""
    return _Atomic(path)


def _format_column(values: NDArray[Any]) -> list[str]:
    arr = np.asarray(values)
    if arr.dtype.kind in "iub":
        return [str(int(v)) for v in arr]
    return ["" if np.isnan(v) else repr(float(v)) for v in arr.astype(float)]


def write_csv(path: str | Path, data: Mapping[str, NDArray[Any]]) -> None:
    """Write columns as CSV with a header; NaN is an empty field.

    Floats are written with ``repr`` (shortest round-trip form), so reading the
    file back gives the same numbers.
    """
    names = list(data)
    cols = [_format_column(data[n]) for n in names]
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(names) + "\n")
        fh.writelines(",".join(row) + "\n" for row in zip(*cols))


def write_parquet(path: str | Path, data: Mapping[str, NDArray[Any]]) -> None:
    """Write columns as Parquet (needs pyarrow)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:  # pragma: no cover - depends on the environment
        msg = f"{path}: writing Parquet needs pyarrow (pip install 'slipguard[parquet]')"
        raise SlipguardError(msg) from exc
    table = pa.table({name: np.asarray(values) for name, values in data.items()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def write_table(path: str | Path, data: Mapping[str, NDArray[Any]]) -> None:
    """Write CSV, or Parquet when the name ends in ``.parquet``."""
    if str(path).endswith(".parquet"):
        write_parquet(path, data)
    else:
        write_csv(path, data)
