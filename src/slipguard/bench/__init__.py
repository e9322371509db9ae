"""Benchmarks behind ``slipguard bench``: each measures against a baseline in the same run.

Every benchmark function returns rows of :class:`BenchRow`; ``slipguard
bench`` prints them.  The scripts in the repository's ``benchmarks/`` folder
call the same functions.  Importing this package makes every kernel
compiled code (waiting for a first run's background compile, see
:mod:`slipguard._jit`): the rows never time the interpreter.
"""

from slipguard import _jit
from slipguard.bench.common import BenchRow, format_rows

_jit.wait_background("bench")
_jit.require()

__all__ = ["BenchRow", "format_rows"]
