"""The API convention, held: ``(data, contact, *, rate=, mu=, method=, settings=)``.

Modelled on python-control's kwargs test: the signatures of the public
callables are inspected, so a new entry point with options by position, a
synonym for an option every other callable names alike, or a subpackage with
no ``__all__`` fails here.  The older positional orders still work, with a
DeprecationWarning, and give the same objects.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import slipguard
from slipguard.control import ConeGrip, ConstantGrip, GripController, IncreaseOnlyGrip, make_controller
from slipguard.estimation.detector import SlipDetector, detect
from slipguard.estimation.exploration import explore
from slipguard.estimation.identification import fit

#: the entry points that read a log or a run: (data, contact, *, ...)
BATCH: list[Callable[..., Any]] = [detect, explore, fit]
#: the streaming ones, which read one sample at a time: (contact, *, ...)
STREAMING: list[type] = [SlipDetector, GripController, ConstantGrip, IncreaseOnlyGrip, ConeGrip]
#: the options every callable names alike, in this order where it takes them
ORDER = ("rate", "mu", "method", "settings")
#: names that would say the same as one of ORDER (or as data) in other words
SYNONYMS = {"sample_rate", "fs", "hz", "frequency", "mu_hat", "friction", "coefficient", "detector", "kind",
            "config", "options", "params", "log", "runs_or_logs", "runs", "logs"}


def _params(obj: Callable[..., Any]) -> list[inspect.Parameter]:
    return [p for p in inspect.signature(obj).parameters.values() if p.name != "self"]


def _check(obj: Callable[..., Any], positional: tuple[str, ...]) -> None:
    params = _params(obj)
    name = getattr(obj, "__qualname__", repr(obj))
    lead = tuple(p.name for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD))
    assert lead == positional, f"{name}: positional parameters {lead}, expected {positional}"
    named = [p.name for p in params if p.name in ORDER]
    assert named == sorted(named, key=ORDER.index), f"{name}: options in the order {named}, expected {ORDER}"


@pytest.mark.parametrize("func", BATCH, ids=lambda f: f.__name__)
def test_batch_entry_points_take_data_then_contact_then_keywords(func: Callable[..., Any]) -> None:
    _check(func, ("data", "contact"))


@pytest.mark.parametrize("cls", STREAMING, ids=lambda c: c.__name__)
def test_streaming_objects_take_the_contact_then_keywords(cls: type) -> None:
    _check(cls, ("contact",))


def test_the_checker_catches_an_option_by_position() -> None:
    def old(log: Any, contact: Any, method: str = "kf", mu: float | None = None) -> None:
        """An entry point of the older kind."""

    def swapped(data: Any, contact: Any, *, method: str = "kf", rate: float = 1.0) -> None:
        """Options out of order."""

    with pytest.raises(AssertionError, match="positional parameters"):
        _check(old, ("data", "contact"))
    with pytest.raises(AssertionError, match="in the order"):
        _check(swapped, ("data", "contact"))


def _public_callables() -> list[tuple[str, Callable[..., Any]]]:
    out = []
    for name in slipguard.__all__:
        obj = getattr(slipguard, name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException) or inspect.isfunction(obj):
            out.append((name, obj))
    return out


@pytest.mark.parametrize(("name", "obj"), _public_callables(), ids=[n for n, _ in _public_callables()])
def test_no_synonyms_of_the_common_options(name: str, obj: Callable[..., Any]) -> None:
    try:
        names = {p.name for p in _params(obj)}
    except (TypeError, ValueError):  # pragma: no cover - a callable without a signature
        return
    assert not names & SYNONYMS, f"{name} names {sorted(names & SYNONYMS)}; the API says {ORDER} and data"


def test_the_older_positional_orders_still_work_with_a_warning() -> None:
    sc = slipguard.load_scenario("grip-release")
    c = sc.contact
    with pytest.warns(DeprecationWarning, match=r"SlipDetector\(\): passing rate, method, mu by position"):
        old = SlipDetector(c, 1000.0, "cone", 0.6)
    new = SlipDetector(c, rate=1000.0, mu=0.6, method="cone")
    assert (old.rate, old.method, old.mu) == (new.rate, new.method, new.mu) == (1000.0, "cone", 0.6)
    with pytest.warns(DeprecationWarning, match=r"GripController\(\): passing rate, mu by position"):
        ctl = GripController(c, 500.0, 0.7, actuator=sc.actuator)
    assert (ctl.rate, ctl.mu0, ctl.actuator) == (500.0, 0.7, sc.actuator)
    with pytest.warns(DeprecationWarning, match="make_controller"):
        assert isinstance(make_controller("cone", c, 1000.0, 0.6), ConeGrip)
    run = slipguard.simulate(sc)
    with pytest.warns(DeprecationWarning, match=r"detect\(\): passing method, mu by position"):
        a = detect(run, c, "kf", 0.6, noise=0.004)
    b = detect(run, c, mu=0.6, method="kf", noise=0.004)
    np.testing.assert_array_equal(a.residual, b.residual)
    with pytest.raises(TypeError, match="both by position and by keyword"):
        SlipDetector(c, 1000.0, rate=1000.0)
    with pytest.raises(TypeError, match="positional arguments"):
        detect(run, c, "kf", 0.6, 1.0)


def _subpackages() -> list[str]:
    root = Path(slipguard.__file__).parent
    return sorted(f"slipguard.{m.name}" for m in pkgutil.iter_modules([str(root)]) if m.ispkg)


@pytest.mark.parametrize("package", _subpackages())
def test_every_subpackage_says_what_it_exports(package: str) -> None:
    module = importlib.import_module(package)
    names = getattr(module, "__all__", None)
    assert isinstance(names, list), f"{package} has no __all__ list"
    for name in names:
        assert getattr(module, name) is not None, f"{package}.{name} is in __all__ and is missing"


#: library modules (or packages) whose messages still name a command-line flag (to be reworded; none may be added)
FLAG_MESSAGES_LEFT: set[str] = set()


def _flag_messages(path: Path) -> list[str]:
    """String constants assigned to ``msg`` that name a ``--flag``."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "msg" for t in node.targets):
            for part in ast.walk(node.value):
                if isinstance(part, ast.Constant) and isinstance(part.value, str) and " --" in f" {part.value}":
                    found.append(part.value)
    return found


def test_library_messages_name_no_command_line_flag() -> None:
    root = Path(slipguard.__file__).parent
    bad = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent).with_suffix("")
        module = ".".join(rel.parts[:-1] if rel.parts[-1] == "__init__" else rel.parts)
        left = any(module == m or module.startswith(f"{m}.") for m in FLAG_MESSAGES_LEFT)
        if module.startswith("slipguard.cli") or left:
            continue
        if found := _flag_messages(path):
            bad[module] = found
    assert not bad, f"library messages naming a command-line flag: {bad}"


def test_the_command_line_spells_the_parameters_as_its_options() -> None:
    from slipguard.cli.flags import as_flags

    assert as_flags("if the times are in ms, pass time_unit='ms'") == "if the times are in ms, pass --time-unit ms"
    assert as_flags("fit with free=('mu_d', 'sigma2'))") == "fit with --free mu_d,sigma2)"
    assert as_flags("several topics; choose one, topic='NAME'") == "several topics; choose one, --topic NAME"
    assert as_flags("unit='ms' stays") == "unit='ms' stays"  # not a parameter the command line sets
