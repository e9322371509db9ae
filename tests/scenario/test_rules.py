"""The rules of format v1, stated once (scenario.rules), applied alike by the loader, the dataclasses and the sweep."""

from __future__ import annotations

import math
import tomllib

import pytest

from slipguard.errors import ScenarioError
from slipguard.evaluation import sweep as sw
from slipguard.scenario import Actuator, Contact, Scenario, Sensor, Truth, parse_scenario
from slipguard.scenario.rules import CROSS_RULES, FIELDS, Range, field_failure

DOC = """
duration = 1.0
[contact]
m = 0.002
k = 2000.0
beta = 2.0
M = 0.1
sigma0 = 1e4
sigma1 = 10.0
sigma2 = 0.1
mu_s = 0.8
mu_d = 0.6
nu0 = 1e-3
[sensor]
rate = 1000.0
[actuator]
fn_max = 20.0
[truth]
utilisation = 0.95
"""

_BUILD = {"contact": Contact, "sensor": Sensor, "actuator": Actuator, "truth": Truth}


def _outside(rule: Range) -> float:
    """A value just outside the rule, below its lower end (or above a finite upper one, for an open-below rule)."""
    return rule.lo if not rule.lo_closed else rule.lo - 1.0


def _inside(rule: Range) -> float:
    return rule.lo + 1.0 if math.isinf(rule.hi) else 0.5 * (rule.lo + rule.hi)


@pytest.mark.parametrize("name", sorted(FIELDS))
def test_a_value_outside_its_range_is_refused_by_the_file_and_the_dataclass_alike(name: str) -> None:
    rule = FIELDS[name]
    bad = _outside(rule)
    assert rule.contains(_inside(rule)) and not rule.contains(bad)
    section, _, key = name.rpartition(".")
    if rule.integer or name in ("contact.M", "actuator.fn_max"):  # integers: their own message; M, fn_max: below
        return
    doc = tomllib.loads(DOC)
    (doc[section] if section else doc)[key] = bad
    with pytest.raises(ScenarioError) as from_file:
        parse_scenario(doc, "f.toml")
    assert str(from_file.value) == f"f.toml: {name} {field_failure(name, bad)}"
    with pytest.raises(ScenarioError) as from_code:
        if section:
            _BUILD[section](**{key: bad})
        else:
            Scenario(duration=bad)
    assert str(from_code.value) == f"{name} {field_failure(name, bad)}"


def test_the_sweep_varies_the_same_fields_with_the_same_rules() -> None:
    assert sw.PARAMETERS == {name: rule.as_dict() for name, rule in FIELDS.items()}
    with pytest.raises(ScenarioError, match=r"\[0, 1\)"):
        sw.parse_vary("dropout=0:1:2")


def test_the_rules_between_two_fields_hold_on_construction() -> None:
    assert [(r.key, r.relation, r.other) for r in CROSS_RULES] == [
        ("contact.mu_d", "<=", "contact.mu_s"),
        ("actuator.fn_max", ">", "actuator.fn_min"),
    ]
    with pytest.raises(ScenarioError, match=r"^contact\.mu_d = 0\.9 must be <= contact\.mu_s = 0\.8$"):
        Contact(mu_s=0.8, mu_d=0.9)
    with pytest.raises(ScenarioError, match=r"^actuator\.fn_max = 1\.0 must be > actuator\.fn_min = 2\.0$"):
        Actuator(fn_min=2.0, fn_max=1.0)
    with pytest.raises(ScenarioError, match="must be <= contact.mu_s"):
        Contact().replace(mu_d=0.9)
    doc = tomllib.loads(DOC)
    doc["contact"]["mu_d"] = 0.9
    with pytest.raises(ScenarioError, match=r"^f\.toml: contact\.mu_d = 0\.9 must be <= contact\.mu_s = 0\.8$"):
        parse_scenario(doc, "f.toml")
    assert Contact(mu_s=0.8, mu_d=0.8).mu_d == 0.8  # equality allowed


def test_the_object_and_the_pad_are_checked_on_construction() -> None:
    with pytest.raises(ScenarioError, match="must be a number > 0 or"):
        Contact(M="free")
    with pytest.raises(ScenarioError, match="contact.M = 0.0 must be > 0"):
        Contact(M=0.0)
    with pytest.raises(ScenarioError, match="nothing could move"):
        Contact(M="fixed", pad="rigid")
    with pytest.raises(ScenarioError, match="compliant"):
        Contact(pad="soft")
    assert Contact(M="fixed").fixed_object
