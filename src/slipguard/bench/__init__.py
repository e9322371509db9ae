"""Benchmarks behind ``slipguard bench``: each measures against a baseline in the same run.

Every benchmark function returns rows of :class:`BenchRow`; ``slipguard
bench`` prints them.  The scripts in the repository's ``benchmarks/`` folder
call the same functions.
"""

from slipguard.bench.common import BenchRow, format_rows

__all__ = ["BenchRow", "format_rows"]
