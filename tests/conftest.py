"""Shared fixtures: a valid scenario document, a writer of TOML files in tmp_path, and a loader of examples/."""

from __future__ import annotations

import copy
import importlib.util
import json
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

# the kernels compile (or load from the cache) in the test processes, as in numba's own behaviour:
# the interpreter-while-compiling mode of a first run (slipguard._jit) has its own tests
os.environ.setdefault("SLIPGUARD_JIT", "compile")

#: a valid scenario document of format v1 (the default contact of docs/format.md)
VALID_DOC: dict[str, Any] = {
    "name": "valid",
    "duration": 0.5,
    "contact": {
        "m": 0.002,
        "k": 2000.0,
        "beta": 2.0,
        "M": 0.1,
        "pad": "compliant",
        "sigma0": 1.0e4,
        "sigma1": 10.0,
        "sigma2": 0.1,
        "mu_s": 0.8,
        "mu_d": 0.6,
        "nu0": 1.0e-3,
    },
    "sensor": {"rate": 1000.0},
    "load": [{"kind": "ramp", "rate": 1.0}],
    "grip": [{"kind": "constant", "value": 2.0}],
}


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(doc: dict[str, Any]) -> str:
    """A small TOML writer: scalars, [tables] and [[arrays of tables]]."""
    lines: list[str] = []
    tables = {k: v for k, v in doc.items() if isinstance(v, dict)}
    arrays = {k: v for k, v in doc.items() if isinstance(v, list) and v and all(isinstance(x, dict) for x in v)}
    for key, v in doc.items():
        if key not in tables and key not in arrays:
            lines.append(f"{key} = {_value(v)}")
    for key, table in tables.items():
        lines.append(f"[{key}]")
        lines.extend(f"{k} = {_value(x)}" for k, x in table.items())
    for key, items in arrays.items():
        for item in items:
            lines.append(f"[[{key}]]")
            lines.extend(f"{k} = {_value(x)}" for k, x in item.items())
    return "\n".join(lines) + "\n"


@pytest.fixture
def valid_doc() -> dict[str, Any]:
    """A fresh deep copy of :data:`VALID_DOC` to mutate."""
    return copy.deepcopy(VALID_DOC)


@pytest.fixture
def write_scenario(tmp_path: Path) -> Callable[..., Path]:
    """Write a document (dict) or raw TOML text to ``tmp_path / name``; return the path."""

    def write(doc: dict[str, Any] | str, name: str = "scenario.toml") -> Path:
        path = tmp_path / name
        path.write_text(doc if isinstance(doc, str) else to_toml(doc), encoding="utf-8")
        return path

    return write


#: the repository's examples/ folder
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture
def load_example() -> Callable[[str], ModuleType]:
    """Import ``examples/NAME.py`` as the module ``NAME`` (so its dataclasses find their module)."""

    def load(name: str) -> ModuleType:
        spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        return module

    return load
