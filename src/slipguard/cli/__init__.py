"""The ``slipguard`` command line: one module per command, each thin."""

#: the commands are modules (``slipguard.cli.detect``, ...), reached through ``slipguard.cli.main``; the package
#: itself exports no name
__all__: list[str] = []
