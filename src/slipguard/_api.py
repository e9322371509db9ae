"""The API convention of slipguard's public callables, and the deprecation path of the older orders.

Every entry point that reads forces takes ``(data, contact, *, rate=, mu=,
method=, settings=)``: what is measured first, then the contact's model, then
options by keyword only (a streaming object, which reads its data one sample
at a time, takes ``(contact, *, ...)``).  Earlier releases took some options
by position (``SlipDetector(contact, rate, method, mu)``, ``GripController(
contact, rate, mu, method)``); :func:`positional_deprecated` keeps those calls
working for a while, with a :class:`DeprecationWarning` that names the
keywords to use.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import Any, TypeVar, cast

__all__ = ["positional_deprecated"]

F = TypeVar("F", bound=Callable[..., Any])


def positional_deprecated(n: int, old: tuple[str, ...]) -> Callable[[F], F]:
    """Accept, with a :class:`DeprecationWarning`, options given by position in an older order.

    Parameters
    ----------
    n : int
        Positional arguments the new signature takes (``self`` counted for a method).
    old : tuple of str
        The names the next positional arguments had, in their old order;
        each is passed on by keyword.

    Returns
    -------
    callable
        A decorator; the decorated callable keeps its signature (``inspect.signature`` shows the new one).
    """

    def decorate(func: F) -> F:
        name = func.__qualname__.removesuffix(".__init__")

        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if len(args) > n:
                extra = args[n:]
                if len(extra) > len(old):
                    msg = (
                        f"{name}() takes {n} positional arguments (and {len(old)} deprecated ones), "
                        f"but {len(args)} were given"
                    )
                    raise TypeError(msg)
                names = old[: len(extra)]
                twice = [k for k in names if k in kwargs]
                if twice:
                    msg = f"{name}() got {', '.join(twice)} both by position and by keyword"
                    raise TypeError(msg)
                keywords = ", ".join(f"{k}=" for k in names)
                warnings.warn(
                    f"{name}(): passing {', '.join(names)} by position is deprecated; pass {keywords} by keyword",
                    DeprecationWarning,
                    stacklevel=2,
                )
                kwargs.update(zip(names, extra, strict=True))
                args = args[:n]
            return func(*args, **kwargs)

        return cast(F, wrapper)  # functools.wraps keeps the signature the type says

    return decorate
