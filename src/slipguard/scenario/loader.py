"""Loading and validating scenario files of format v1.

Every rule of the format is checked here; a broken rule raises
:class:`~slipguard.errors.ScenarioError` with one message that names the file,
the key and what was expected.  The ranges of the numbers and the rules
between two fields are those of :mod:`slipguard.scenario.rules` (the
dataclasses check the same on construction, the sweep on its ranges).
"""

from __future__ import annotations

import difflib
import itertools
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from slipguard.errors import ScenarioError
from slipguard.scenario.rules import cross_failures, field_failure
from slipguard.scenario.schema import Actuator, Contact, Scenario, Sensor, Truth
from slipguard.scenario.signals import KINDS, Component, Signal

__all__ = ["load_scenario", "parse_scenario", "builtin_names", "resolve", "check_simulable"]

_TOP_KEYS = {"name", "duration", "contact", "sensor", "load", "grip", "base", "mu_scale", "actuator", "truth"}
_CONTACT_KEYS = ("m", "k", "beta", "M", "sigma0", "sigma1", "sigma2", "mu_s", "mu_d", "nu0", "pad")
_RIGID_OPTIONAL = {"m", "k", "beta"}
_SIGNALS = ("load", "grip", "base", "mu_scale")

#: the largest run table a scenario may ask for, bytes: rows x columns x 8 (docs/format.md, "Rules slipguard adds")
MAX_RUN_BYTES = 2 * 1024**3
#: the smallest Stribeck velocity contact.nu0, m/s (docs/format.md, "Rules slipguard adds")
NU0_MIN = 1.0e-9
#: columns of an open-loop and of a closed-loop run table (slipguard.sim.run.COLUMNS, CLOSED_LOOP_COLUMNS)
_RUN_COLUMNS, _CLOSED_LOOP_COLUMNS = 18, 22


class _Checker:
    """Validation helpers that prefix every message with the file's name."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, what: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: {key} {what}")

    def table(self, doc: dict[str, Any], key: str) -> dict[str, Any]:
        value = doc.get(key, {})
        if not isinstance(value, dict):
            raise self.fail(key, f"must be a table [{key}], got {type(value).__name__}")
        return value

    def unknown(self, table: dict[str, Any], allowed: set[str] | tuple[str, ...], where: str) -> None:
        for key in table:
            if key not in allowed:
                name = f"{where}.{key}" if where else key
                raise self.fail(name, f"is not a key of the format; expected one of {', '.join(sorted(allowed))}")

    def number(self, table: dict[str, Any], key: str, where: str, default: float | None = None) -> float:
        name = f"{where}.{key}" if where else key
        if key not in table:
            if default is None:
                raise self.fail(name, "is required")
            return default
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(name, f"= {value!r} must be a number")
        # +inf means "none" where the format has no bound: a ramp's stop, an actuator's rate_limit
        if not math.isfinite(value) and not (key in ("stop", "rate_limit") and value == math.inf):
            raise self.fail(name, f"= {value!r} must be finite")
        return float(value)

    def integer(self, table: dict[str, Any], key: str, where: str, default: int) -> int:
        name = f"{where}.{key}"
        value = table.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(name, f"= {value!r} must be a whole number")
        if value < 0:
            raise self.fail(name, f"= {value!r} must be >= 0")
        return value

    def rule(self, value: float, name: str) -> None:
        """The rule of field ``name`` (:data:`slipguard.scenario.rules.FIELDS`)."""
        failure = field_failure(name, value)
        if failure is not None:
            raise self.fail(name, failure)

    def cross(self, section: str, values: dict[str, float]) -> None:
        """The rules between two fields of a section (:data:`slipguard.scenario.rules.CROSS_RULES`)."""
        for rule in cross_failures(section, values):
            key, other = rule.key.partition(".")[2], rule.other.partition(".")[2]
            raise ScenarioError(f"{self.source}: {rule.text(repr(values[key]), repr(values[other]))}")

    def positive(self, value: float, name: str) -> None:
        if not value > 0:
            raise self.fail(name, f"= {value!r} must be > 0")

    def nonnegative(self, value: float, name: str) -> None:
        if not value >= 0:
            raise self.fail(name, f"= {value!r} must be >= 0")


def _contact(c: _Checker, doc: dict[str, Any]) -> Contact:
    if "contact" not in doc:
        raise c.fail("[contact]", "is required")
    table = c.table(doc, "contact")
    c.unknown(table, _CONTACT_KEYS, "contact")
    pad = table.get("pad", "compliant")
    if pad not in ("compliant", "rigid"):
        raise c.fail("contact.pad", f'= {pad!r} must be "compliant" or "rigid"')
    M = table.get("M")
    if M is None:
        raise c.fail("contact.M", "is required")
    if isinstance(M, str):
        if M != "fixed":
            raise c.fail("contact.M", f'= {M!r} must be a number > 0 or "fixed"')
    else:
        M = c.number(table, "M", "contact")
        if not M > 0:
            raise c.fail("contact.M", f'= {M!r} must be > 0 or "fixed"')
    if pad == "rigid" and M == "fixed":
        raise c.fail("contact.M", '= "fixed" cannot go with contact.pad = "rigid": nothing could move')
    values: dict[str, float] = {}
    defaults = Contact()
    for key in ("m", "k", "beta", "sigma0", "sigma1", "sigma2", "mu_s", "mu_d", "nu0"):
        optional = pad == "rigid" and key in _RIGID_OPTIONAL
        values[key] = c.number(table, key, "contact", getattr(defaults, key) if optional else None)
    for key in ("m", "k", "sigma0", "mu_s", "mu_d", "nu0", "beta", "sigma1", "sigma2"):
        c.rule(values[key], f"contact.{key}")
    c.cross("contact", values)
    _check_nu0(c, values["nu0"])
    return Contact(M=M, pad=pad, **values)


def _sensor(c: _Checker, doc: dict[str, Any]) -> Sensor:
    if "sensor" not in doc:
        raise c.fail("[sensor]", "is required (with sensor.rate)")
    table = c.table(doc, "sensor")
    c.unknown(table, ("rate", "noise_t", "noise_n", "seed", "resolution", "delay", "dropout"), "sensor")
    rate = c.number(table, "rate", "sensor")
    c.rule(rate, "sensor.rate")
    values = {key: c.number(table, key, "sensor", 0.0) for key in ("noise_t", "noise_n", "resolution", "dropout")}
    for key in ("noise_t", "noise_n", "resolution", "dropout"):
        c.rule(values[key], f"sensor.{key}")
    seed = c.integer(table, "seed", "sensor", 0)
    delay = c.integer(table, "delay", "sensor", 0)
    return Sensor(rate=rate, seed=seed, delay=delay, **values)


def _component(c: _Checker, item: Any, where: str, signal: str) -> Component:
    """One validated signal component ``item`` of ``[[signal]]``."""
    if not isinstance(item, dict):
        raise c.fail(where, "must be a table with a kind")
    kind = item.get("kind")
    if kind is None:
        raise c.fail(f"{where}.kind", f"is required; expected one of {', '.join(KINDS)}")
    if not isinstance(kind, str) or kind not in KINDS:
        raise c.fail(f"{where}.kind", f"= {kind!r} must be one of {', '.join(KINDS)}")
    if kind == "step" and signal == "base":
        raise c.fail(f"{where}.kind", '= "step" is refused in [[base]]: a position cannot jump')
    required, optional = KINDS[kind]
    c.unknown(item, {"kind", *required, *optional}, where)
    if kind == "table":
        return Component(kind, _table(c, item, where))
    params = {key: c.number(item, key, where) for key in required}
    params.update({key: c.number(item, key, where, default) for key, default in optional.items()})
    if kind == "ramp" and params["stop"] < params["start"]:
        raise c.fail(f"{where}.stop", f"= {params['stop']!r} must be >= {where}.start = {params['start']!r}")
    if kind == "sine":
        c.nonnegative(params["frequency"], f"{where}.frequency")
    return Component(kind, dict(params))


def _table(c: _Checker, item: dict[str, Any], where: str) -> dict[str, float | tuple[float, ...]]:
    arrays: dict[str, tuple[float, ...]] = {}
    for key in ("t", "value"):
        if key not in item:
            raise c.fail(f"{where}.{key}", "is required")
        value = item[key]
        ok = (
            isinstance(value, list)
            and value
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in value)
        )
        if not ok:
            raise c.fail(f"{where}.{key}", f"= {value!r} must be a non-empty array of finite numbers")
        arrays[key] = tuple(float(x) for x in value)
    if len(arrays["t"]) != len(arrays["value"]):
        raise c.fail(
            f"{where}.value",
            f"has {len(arrays['value'])} entries; expected as many as {where}.t ({len(arrays['t'])})",
        )
    if any(b <= a for a, b in itertools.pairwise(arrays["t"])):
        raise c.fail(f"{where}.t", f"= {list(arrays['t'])!r} must be strictly increasing")
    return dict(arrays)


def _signal(c: _Checker, doc: dict[str, Any], name: str) -> Signal:
    default = 1.0 if name == "mu_scale" else 0.0
    items = doc.get(name, [])
    if not isinstance(items, list):
        raise c.fail(f"[[{name}]]", f"must be an array of tables, written [[{name}]] (got [{name}])")
    comps = tuple(_component(c, item, f"{name}[{i}]", name) for i, item in enumerate(items))
    signal = Signal(comps, default=default)
    if name == "base":
        _check_base_continuous(c, signal)
    return signal


def _check_base_continuous(c: _Checker, base: Signal) -> None:
    """The pad starts at the base at rest position 0, and a position cannot jump."""
    x0 = float(base(0.0))
    if abs(x0) > 1e-12:
        raise c.fail("[[base]]", f"starts at {x0!r} m; expected 0 (all states start at 0, the pad at the base)")
    for i, comp in enumerate(base.components):
        if comp.kind == "sine" and comp.number("start") > 0:
            jump = comp.number("amplitude") * math.sin(comp.number("phase"))
            if abs(jump) > 1e-12:
                raise c.fail(
                    f"base[{i}].phase",
                    f"= {comp.params['phase']!r} makes the base jump by {jump!r} m at its start; "
                    "expected a phase with sin(phase) = 0 (a position cannot jump)",
                )


def _actuator(c: _Checker, doc: dict[str, Any]) -> Actuator | None:
    if "actuator" not in doc:
        return None
    table = c.table(doc, "actuator")
    c.unknown(table, ("tau", "rate_limit", "fn_min", "fn_max"), "actuator")
    tau = c.number(table, "tau", "actuator", 0.0)
    c.rule(tau, "actuator.tau")
    rate_limit = c.number(table, "rate_limit", "actuator", math.inf)
    c.rule(rate_limit, "actuator.rate_limit")
    fn_min = c.number(table, "fn_min", "actuator", 0.0)
    c.rule(fn_min, "actuator.fn_min")
    fn_max = c.number(table, "fn_max", "actuator", 20.0)
    c.cross("actuator", {"fn_min": fn_min, "fn_max": fn_max})  # fn_min >= 0 and fn_max > fn_min: fn_max > 0
    return Actuator(tau=tau, rate_limit=rate_limit, fn_min=fn_min, fn_max=fn_max)


def _truth(c: _Checker, doc: dict[str, Any]) -> Truth:
    table = c.table(doc, "truth")
    defaults = Truth()
    keys = ("utilisation", "min_sliding_velocity", "min_event", "merge_gap")
    c.unknown(table, keys, "truth")
    values = {key: c.number(table, key, "truth", getattr(defaults, key)) for key in keys}
    for key in keys:
        c.rule(values[key], f"truth.{key}")
    return Truth(**values)


def _gib(n_bytes: float) -> str:
    return f"{n_bytes / 1024**3:.3g} GiB"


def _check_nu0(c: _Checker, nu0: float) -> None:
    if nu0 < NU0_MIN:
        raise c.fail(
            "contact.nu0",
            f"= {nu0!r} m/s is below the smallest Stribeck velocity slipguard simulates, {NU0_MIN!r} m/s "
            "(a slower one is no physical contact, and its 1 / nu0^2 overflows)",
        )


def check_simulable(scenario: Scenario, source: str | None = None) -> None:
    """Apply the rules slipguard adds to format v1 to a scenario built in code.

    :func:`parse_scenario` applies them to every file; a scenario changed
    with :meth:`Scenario.replace` (a sweep point, say) is checked here: the
    run table within :data:`MAX_RUN_BYTES`, ``nu0 >= NU0_MIN``, no sine above
    the sensor's Nyquist frequency, no grip or friction multiplier below 0.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    source : str, optional
        The name that starts the message (default: the scenario's source).

    Raises
    ------
    ScenarioError
        Naming the key and the limit, as for a file.
    """
    c = _Checker(scenario.source if source is None else source)
    closed = scenario.actuator is not None
    _check_size(c, scenario.duration, scenario.sensor.rate, closed)
    _check_nu0(c, scenario.contact.nu0)
    signals = {name: getattr(scenario, name) for name in _SIGNALS}
    _check_signals(c, signals, scenario.duration, scenario.sensor.rate, closed)


def _check_size(c: _Checker, duration: float, rate: float, closed_loop: bool) -> None:
    """Refuse a run whose table would not fit in :data:`MAX_RUN_BYTES`."""
    rows = math.floor(duration * rate + 1e-9) + 1.0 if math.isfinite(duration * rate) else math.inf
    columns = _CLOSED_LOOP_COLUMNS if closed_loop else _RUN_COLUMNS
    need = rows * columns * 8.0
    if need > MAX_RUN_BYTES:
        raise c.fail(
            "duration",
            f"= {duration!r} s at sensor.rate = {rate!r} Hz makes a run table of {_gib(need)} ({rows:.0f} rows x "
            f"{columns} columns x 8 bytes); the limit is {_gib(MAX_RUN_BYTES)}: shorten the run or lower the rate",
        )


def _check_signals(c: _Checker, signals: dict[str, Signal], duration: float, rate: float, closed_loop: bool) -> None:
    """Refuse sines the sensor cannot record, and a grip or friction multiplier below 0."""
    nyquist = rate / 2.0
    for name, signal in signals.items():
        for i, comp in enumerate(signal.components):
            f = comp.number("frequency") if "frequency" in comp.params else 0.0
            if comp.kind == "sine" and f > nyquist:
                raise c.fail(
                    f"{name}[{i}].frequency",
                    f"= {f!r} Hz is above the sensor's Nyquist frequency sensor.rate / 2 = {nyquist!r} Hz: the "
                    "sensor could not record it and the simulation would step through every period",
                )
    # in closed loop the grip only sets fn at t = 0; the controller commands it afterwards
    grip_end = 0.0 if closed_loop else duration
    for name, end, unit, why in (
        ("grip", grip_end, " N", "a normal force only pushes; write 0 for no contact"),
        ("mu_scale", duration, "", "a friction coefficient cannot be negative"),
    ):
        low, at = signals[name].minimum(0.0, end)
        if low < 0:
            raise c.fail(f"[[{name}]]", f"goes down to {low:.6g}{unit} at t = {at:.6g} s; expected >= 0 ({why})")


def parse_scenario(doc: dict[str, Any], source: str = "<scenario>") -> Scenario:
    """Validate a parsed TOML document and build its :class:`Scenario`.

    Parameters
    ----------
    doc : dict
        The document, as :func:`tomllib.loads` returns it.
    source : str
        The name used in error messages.

    Raises
    ------
    ScenarioError
        When the document breaks a rule of format v1.
    """
    c = _Checker(source)
    c.unknown(doc, _TOP_KEYS, "")
    name = doc.get("name", "")
    if not isinstance(name, str):
        raise c.fail("name", f"= {name!r} must be a string")
    duration = c.number(doc, "duration", "")
    c.rule(duration, "duration")
    contact = _contact(c, doc)
    sensor = _sensor(c, doc)
    actuator = _actuator(c, doc)
    _check_size(c, duration, sensor.rate, actuator is not None)
    signals = {key: _signal(c, doc, key) for key in _SIGNALS}
    if contact.fixed_object and signals["load"].components:
        raise c.fail("[[load]]", 'is refused with contact.M = "fixed": a fixed object takes no load')
    _check_signals(c, signals, duration, sensor.rate, actuator is not None)
    return Scenario(
        duration=duration,
        contact=contact,
        sensor=sensor,
        actuator=actuator,
        truth=_truth(c, doc),
        name=name,
        source=source,
        **signals,
    )


def builtin_names() -> list[str]:
    """Names of the built-in scenarios (shipped inside the package)."""
    folder = resources.files("slipguard") / "data" / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def resolve(path_or_name: str | Path) -> tuple[str, str]:
    """The text and the source label of a scenario file or built-in name."""
    path = Path(path_or_name)
    if path.is_file():
        try:
            return path.read_text(encoding="utf-8"), str(path)
        except (OSError, UnicodeDecodeError) as exc:
            msg = f"{path}: cannot read the scenario file ({exc})"
            raise ScenarioError(msg) from exc
    name = str(path_or_name).removesuffix(".toml")
    names = builtin_names()
    if name in names:
        ref = resources.files("slipguard") / "data" / "scenarios" / f"{name}.toml"
        return ref.read_text(encoding="utf-8"), name
    if path.suffix == ".toml" or path.parent != Path("."):
        msg = f"{path}: no such scenario file"
    else:
        close = difflib.get_close_matches(name, names, n=3, cutoff=0.6)
        hint = f"; did you mean {' or '.join(close)}?" if close else ""
        msg = f"{path_or_name}: neither a scenario file nor a built-in scenario (see `slipguard scenarios`){hint}"
    raise ScenarioError(msg)


def load_scenario(path_or_name: str | Path) -> Scenario:
    """Load a scenario from a TOML file or a built-in name.

    Parameters
    ----------
    path_or_name : str or Path
        A scenario file, or the name of a built-in scenario (see
        :func:`builtin_names`).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        When the file is missing, is not TOML, or breaks a rule of format v1.
    """
    text, source = resolve(path_or_name)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = f"{source}: not valid TOML ({exc})"
        raise ScenarioError(msg) from exc
    return parse_scenario(doc, source)
