"""The ``slipguard`` command line: one module per command, each thin."""
