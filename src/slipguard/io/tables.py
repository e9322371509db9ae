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

__all__ = ["write_csv", "write_parquet", "write_table", "atomic_path", "TableWriter"]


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


def _arrow_table(data: Mapping[str, NDArray[Any]], nan_as_null: bool = True) -> Any:
    """A pyarrow table of the columns: floats (NaN as null, an empty CSV field), integers as they are."""
    import pyarrow as pa

    arrays = {}
    for name, values in data.items():
        arr = np.asarray(values)
        if arr.dtype.kind == "b":
            arr = arr.astype(np.int8)
        if arr.dtype.kind in "iu":
            arrays[name] = pa.array(arr)
        else:
            arr = np.asarray(arr, dtype=float)
            nan = np.isnan(arr)
            arrays[name] = pa.array(arr, mask=nan) if nan_as_null and nan.any() else pa.array(arr)
    return pa.table(arrays)


def _csv_header(names: list[str]) -> bytes:
    return (",".join(names) + "\n").encode("utf-8")


def write_csv(path: str | Path, data: Mapping[str, NDArray[Any]]) -> None:
    """Write columns as CSV with a header; NaN is an empty field.

    Floats are written in their shortest round-trip form (pyarrow's writer),
    so reading the file back gives the same numbers; integer and boolean
    columns as integers.  The header is plain (unquoted) names.

    Parameters
    ----------
    path : str or Path
        The file, replaced atomically.
    data : mapping of str to array_like
        The columns, in order, of one length.
    """
    import pyarrow.csv as pcsv

    table = _arrow_table(data)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(_csv_header(list(data)))
        pcsv.write_csv(table, fh, pcsv.WriteOptions(include_header=False))


def write_parquet(path: str | Path, data: Mapping[str, NDArray[Any]]) -> None:
    """Write columns as Parquet.

    Parameters
    ----------
    path : str or Path
        The file, replaced atomically.
    data : mapping of str to array_like
        The columns, of one length.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({name: np.asarray(values) for name, values in data.items()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


class TableWriter:
    """Writes a table chunk by chunk, CSV or Parquet by the name, atomically.

    Use it as a context manager: the rows go to a temporary file beside
    ``path`` that becomes ``path`` only when the block ends without an
    exception (so a failure leaves no partial output).  CSV is written in the
    format of :func:`write_csv` (NaN an empty field), Parquet as
    :func:`write_parquet` (NaN kept), one row group per chunk.

    Parameters
    ----------
    path : str or Path
        The output file: Parquet when the name ends in ``.parquet``, else CSV.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.parquet = str(path).endswith(".parquet")
        self._atomic = atomic_path(path)
        self._writer: Any = None
        self._fh: Any = None
        self.rows = 0

    def __enter__(self) -> TableWriter:
        self._tmp = self._atomic.__enter__()
        return self

    def write(self, data: Mapping[str, NDArray[Any]]) -> None:
        """Append rows: the same columns, in the same order, at every call."""
        import pyarrow.csv as pcsv
        import pyarrow.parquet as pq

        table = _arrow_table(data, nan_as_null=not self.parquet)
        if self._writer is None:
            if self.parquet:
                self._writer = pq.ParquetWriter(self._tmp, table.schema)
            else:
                self._fh = open(self._tmp, "wb")  # noqa: SIM115 - closed in __exit__
                self._fh.write(_csv_header(list(data)))
                self._writer = pcsv.CSVWriter(self._fh, table.schema, write_options=pcsv.WriteOptions(include_header=False))
        self._writer.write_table(table)
        self.rows += table.num_rows

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        try:
            if self._writer is not None:
                self._writer.close()
            if self._fh is not None:
                self._fh.close()
        finally:
            self._atomic.__exit__(exc_type, exc, tb)


def write_table(path: str | Path, data: Mapping[str, NDArray[Any]]) -> None:
    """Write CSV, or Parquet when the name ends in ``.parquet``."""
    if str(path).endswith(".parquet"):
        write_parquet(path, data)
    else:
        write_csv(path, data)
