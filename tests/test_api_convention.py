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
import sys
import warnings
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
SYNONYMS = {
    "sample_rate",
    "fs",
    "hz",
    "frequency",
    "mu_hat",
    "friction",
    "coefficient",
    "detector",
    "kind",
    "config",
    "options",
    "params",
    "log",
    "runs_or_logs",
    "runs",
    "logs",
}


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


def _feed(obj: Any, n: int = 400) -> list[Any]:
    """What a streaming object returns for the same seeded samples: a held load, then a slide."""
    rng = np.random.default_rng(3)
    out = []
    for i in range(n):
        fn = 1.5 + 0.004 * rng.standard_normal()
        ft = (0.4 if i < n // 2 else 0.55 * fn) + 0.004 * rng.standard_normal()
        out.append(obj.update(ft, fn, 0.0))
    return out


#: every deprecated positional form, exactly once: (name, the old call, the keyword call, the warning it raises);
#: each call takes (contact, actuator, run) and gives an object fed by _feed, or a result of the run
DEPRECATED: list[tuple[str, Callable[..., Any], Callable[..., Any], str]] = [
    (
        "SlipDetector",
        lambda c, a, r: SlipDetector(c, 1000.0, "kf", 0.6, 0.004),
        lambda c, a, r: SlipDetector(c, rate=1000.0, mu=0.6, method="kf", noise=0.004),
        r"SlipDetector\(\): passing rate, method, mu, noise by position is deprecated; "
        r"pass rate=, method=, mu=, noise=",
    ),
    (
        "GripController",
        lambda c, a, r: GripController(c, 500.0, 0.7, actuator=a, noise=0.004),
        lambda c, a, r: GripController(c, rate=500.0, mu=0.7, actuator=a, noise=0.004),
        r"GripController\(\): passing rate, mu by position is deprecated; pass rate=, mu= by keyword",
    ),
    (
        "ConstantGrip",
        lambda c, a, r: ConstantGrip(c, 1000.0, 0.6, "kf", a),
        lambda c, a, r: ConstantGrip(c, rate=1000.0, mu=0.6, method="kf", actuator=a),
        r"ConstantGrip\(\): passing rate, mu, method, actuator by position",
    ),
    (
        "IncreaseOnlyGrip",
        lambda c, a, r: IncreaseOnlyGrip(c, 1000.0, 0.6, actuator=a),
        lambda c, a, r: IncreaseOnlyGrip(c, rate=1000.0, mu=0.6, actuator=a),
        r"IncreaseOnlyGrip\(\): passing rate, mu by position",
    ),
    (
        "ConeGrip",
        lambda c, a, r: ConeGrip(c, 1000.0, 0.6, actuator=a),
        lambda c, a, r: ConeGrip(c, rate=1000.0, mu=0.6, actuator=a),
        r"ConeGrip\(\): passing rate, mu by position",
    ),
    (
        "make_controller",
        lambda c, a, r: make_controller("cone", c, 1000.0, 0.6, a),
        lambda c, a, r: make_controller("cone", c, rate=1000.0, mu=0.6, actuator=a),
        r"make_controller\(\): passing rate, mu, actuator by position",
    ),
    (
        "detect",
        lambda c, a, r: detect(r, r.scenario.contact, "kf", 0.6, noise=0.004),
        lambda c, a, r: detect(r, r.scenario.contact, mu=0.6, method="kf", noise=0.004),
        r"detect\(\): passing method, mu by position is deprecated; pass method=, mu= by keyword",
    ),
    (
        "fit",
        lambda c, a, r: fit(r.to_log(), r.scenario.contact.replace(mu_d=0.5), ("mu_d",), starts=1),
        lambda c, a, r: fit(r.to_log(), r.scenario.contact.replace(mu_d=0.5), free=("mu_d",), starts=1),
        r"fit\(\): passing free by position is deprecated; pass free= by keyword",
    ),
]


@pytest.fixture(scope="module")
def inputs() -> tuple[Any, Any, Any]:
    """The contact and actuator of ``grip-release``, and 2 s of ``ramp-to-slip`` (a log that determines mu_d)."""
    sc = slipguard.load_scenario("grip-release")
    return sc.contact, sc.actuator, slipguard.simulate(slipguard.load_scenario("ramp-to-slip").replace(duration=2.0))


@pytest.mark.parametrize(("name", "old", "new", "warning"), DEPRECATED, ids=[d[0] for d in DEPRECATED])
def test_each_older_positional_order_still_works_with_a_warning(
    inputs: tuple[Any, Any, Any],
    name: str,
    old: Callable[..., Any],
    new: Callable[..., Any],
    warning: str,
) -> None:
    with pytest.warns(DeprecationWarning, match=warning):
        a = old(*inputs)
    b = new(*inputs)
    assert type(a) is type(b)
    if hasattr(a, "update"):  # a streaming object: the same settings, and the same outputs for the same samples
        for attr in ("rate", "mu", "mu_hat", "method", "actuator"):
            assert getattr(a, attr, None) == getattr(b, attr, None), attr
        np.testing.assert_array_equal(np.array(_feed(a), dtype=float), np.array(_feed(b), dtype=float))
    elif name == "detect":
        for field in ("residual", "statistic", "alarm"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    else:
        assert (a.free, a.estimates, a.contact) == (b.free, b.estimates, b.contact)


def _deprecating(func: ast.AST) -> bool:
    return isinstance(func, ast.FunctionDef) and any(
        isinstance(d, ast.Call) and getattr(d.func, "id", None) == "positional_deprecated" for d in func.decorator_list
    )


def test_every_deprecated_positional_form_is_tested_once() -> None:
    """The callables decorated with positional_deprecated, read from the sources, are those of DEPRECATED."""
    decorated = set()
    for path in Path(slipguard.__file__).parent.rglob("*.py"):
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if _deprecating(node):
                decorated.add(node.name)  # type: ignore[attr-defined]
            elif isinstance(node, ast.ClassDef) and any(_deprecating(f) and f.name == "__init__" for f in node.body):
                decorated.add(node.name)
    assert decorated == {d[0] for d in DEPRECATED}


def test_a_name_twice_or_too_many_positions_is_a_type_error(inputs: tuple[Any, Any, Any]) -> None:
    run = inputs[2]
    c = run.scenario.contact
    with pytest.raises(TypeError, match="both by position and by keyword"):
        SlipDetector(c, 1000.0, rate=1000.0)
    with pytest.raises(TypeError, match="positional arguments"):
        detect(run, c, "kf", 0.6, 1.0)


def _fresh_plotting() -> Any:
    sys.modules.pop("slipguard.plotting", None)
    return importlib.import_module("slipguard.plotting")


def test_the_deprecated_plotting_module_still_re_exports_with_a_warning() -> None:
    import slipguard.plot

    with pytest.warns(DeprecationWarning, match=r"slipguard\.plotting is deprecated; import the figures from"):
        plotting = _fresh_plotting()
    assert all(getattr(plotting, name) is getattr(slipguard.plot, name) for name in plotting.__all__)


def test_the_suite_makes_each_slipguard_deprecation_an_error(
    request: pytest.FixtureRequest, inputs: tuple[Any, Any, Any]
) -> None:
    """pyproject's filterwarnings, applied, refuse a deprecated call or import made outside pytest.warns."""
    entries = [e for e in request.config.getini("filterwarnings") if e.startswith("error:")]
    with warnings.catch_warnings():
        warnings.resetwarnings()
        for entry in entries:
            action, message, category = entry.split(":")[:3]
            assert category == "DeprecationWarning"
            warnings.filterwarnings(action, message, DeprecationWarning)
        warnings.simplefilter("ignore", append=True)  # below them: what they do not match passes
        with pytest.raises(DeprecationWarning, match="SlipDetector"):
            SlipDetector(inputs[0], 1000.0)
        with pytest.raises(DeprecationWarning, match="fit"):
            fit(inputs[2].to_log(), inputs[0], ("mu_d",))
        with pytest.raises(DeprecationWarning, match="slipguard.plotting"):
            _fresh_plotting()
        warnings.warn("numpy.foo is deprecated", DeprecationWarning, stacklevel=1)  # another library's: not refused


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
