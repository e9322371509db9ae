"""Writing a scenario as format-v1 TOML text, the inverse of :mod:`slipguard.scenario.loader`."""

from __future__ import annotations

import json
import math
import numbers

from slipguard.scenario.schema import Contact, Scenario, Truth

__all__ = ["scenario_toml"]


def _toml_value(value: object) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if not isinstance(value, numbers.Real):
        msg = f"cannot write {value!r} ({type(value).__name__}) as a TOML value"
        raise TypeError(msg)
    x = float(value)
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


def _toml_table(header: str, items: dict[str, object]) -> list[str]:
    return ["", header, *(f"{k} = {_toml_value(v)}" for k, v in items.items())]


def _contact_items(c: Contact) -> dict[str, object]:
    items: dict[str, object] = {}
    if not c.rigid_pad:
        items.update(m=c.m, k=c.k, beta=c.beta)
    items["M"] = c.M if isinstance(c.M, str) else float(c.M)
    if c.rigid_pad:
        items["pad"] = "rigid"
    for key in ("sigma0", "sigma1", "sigma2", "mu_s", "mu_d", "nu0"):
        items[key] = getattr(c, key)
    return items


def scenario_toml(scenario: Scenario) -> str:
    """A scenario as format-v1 TOML text that ``load_scenario`` reads back to the same scenario.

    Parameters
    ----------
    scenario : Scenario
        Any scenario (its ``source`` is not written).

    Returns
    -------
    str
        The TOML text.
    """
    lines = []
    if scenario.name:
        lines.append(f"name = {_toml_value(scenario.name)}")
    lines.append(f"duration = {_toml_value(scenario.duration)}")
    lines += _toml_table("[contact]", _contact_items(scenario.contact))
    s = scenario.sensor
    lines += _toml_table(
        "[sensor]",
        {
            "rate": s.rate,
            "noise_t": s.noise_t,
            "noise_n": s.noise_n,
            "seed": s.seed,
            "resolution": s.resolution,
            "delay": s.delay,
            "dropout": s.dropout,
        },
    )
    for key in ("load", "grip", "base", "mu_scale"):
        for comp in getattr(scenario, key).components:
            lines += _toml_table(f"[[{key}]]", {"kind": comp.kind, **comp.params})
    if scenario.actuator is not None:
        a = scenario.actuator
        lines += _toml_table(
            "[actuator]", {"tau": a.tau, "rate_limit": a.rate_limit, "fn_min": a.fn_min, "fn_max": a.fn_max}
        )
    tr = scenario.truth
    if tr != Truth():  # the ground-truth labelling's defaults need no table (the loader fills them in)
        lines += _toml_table(
            "[truth]",
            {
                "utilisation": tr.utilisation,
                "min_sliding_velocity": tr.min_sliding_velocity,
                "min_event": tr.min_event,
                "merge_gap": tr.merge_gap,
            },
        )
    return "\n".join(lines) + "\n"
