"""Every public function, class and method documents each of its parameters (numpydoc).

Modelled on python-control's docstring test: a parameter added to a
signature but not to the docstring fails here.
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Callable, Iterator
from typing import Any

import pytest

import slipguard

_SECTION = re.compile(
    r"^\s*(Parameters|Other Parameters|Attributes)\s*\n\s*-{3,}\s*\n"
    r"(.*?)(?:\n\s*\n\s*[A-Z][A-Za-z ]+\n\s*-{3,}|\Z)",
    re.S | re.M,
)


def _documented(doc: str) -> set[str]:
    names: set[str] = set()
    for match in _SECTION.finditer(doc):
        for line in match.group(2).splitlines():
            head = re.match(r"^\s{0,8}([A-Za-z_*][\w*, ]*?)\s*:", line)
            if head:
                names.update(n.strip().lstrip("*") for n in head.group(1).split(","))
    return names


def _parameters(obj: Callable[..., Any]) -> list[str]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    skip = {"self", "cls"}
    return [p.name for p in sig.parameters.values() if p.name not in skip and not p.name.startswith("_")]


def _public_callables() -> Iterator[tuple[str, Callable[..., Any], str]]:
    for name in slipguard.__all__:
        obj = getattr(slipguard, name)
        if inspect.isclass(obj):
            if issubclass(obj, BaseException):
                continue
            # a class documents its constructor's parameters in its own docstring
            yield name, obj, inspect.getdoc(obj) or ""
            for meth_name, meth in vars(obj).items():
                if meth_name.startswith("_") or not inspect.isfunction(meth):
                    continue
                yield f"{name}.{meth_name}", meth, inspect.getdoc(meth) or ""
        elif inspect.isfunction(obj):
            yield name, obj, inspect.getdoc(obj) or ""


CASES = list(_public_callables())


@pytest.mark.parametrize(("name", "obj", "doc"), CASES, ids=[c[0] for c in CASES])
def test_parameters_are_documented(name: str, obj: Callable[..., Any], doc: str) -> None:
    params = _parameters(obj)
    assert doc.strip(), f"{name} has no docstring"
    if not params:
        return
    missing = [p for p in params if p not in _documented(doc)]
    assert not missing, f"{name}: parameters not documented: {missing}"


def test_the_checker_catches_a_missing_parameter() -> None:
    def f(a: int, b: int) -> int:
        """Add.

        Parameters
        ----------
        a : int
            One.
        """
        return a + b

    assert _documented(inspect.getdoc(f) or "") == {"a"}
