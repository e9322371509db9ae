"""Every validation rule of scenario format v1 (docs/format.md, "File").

Each case breaks one rule of a valid document, writes it as TOML in tmp_path
and checks that loading raises :class:`ScenarioError` with one message that
names the file, the key and what was expected.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from slipguard.cli.main import main
from slipguard.errors import ScenarioError
from slipguard.scenario import builtin_names, load_scenario
from slipguard.scenario.schema import Actuator, Truth

DELETE = object()


def mutate(doc: dict[str, Any], path: str, value: Any = DELETE) -> dict[str, Any]:
    """Set (or delete) ``doc[a][b]...`` for ``path = "a.b..."``; list items by index."""
    *head, last = path.split(".")
    node: Any = doc
    for part in head:
        node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
    if isinstance(node, list):
        node[int(last)] = value
    elif value is DELETE:
        del node[last]
    else:
        node[last] = value
    return doc


def expect_error(path: Path, key: str, *fragments: str) -> str:
    """Load ``path``, expect a ScenarioError naming the file and ``key``; return the message."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: "), msg
    assert key in msg, msg
    for fragment in fragments:
        assert fragment in msg, msg
    assert "\n" not in msg, msg
    return msg


# (id, [(path, value), ...], key named in the message, fragments of what was expected)
CASES: list[tuple[str, list[tuple[str, Any]], str, tuple[str, ...]]] = [
    # --- unknown keys -----------------------------------------------------------------------
    ("unknown-top", [("durations", 1.0)], "durations", ("is not a key of the format",)),
    ("unknown-contact", [("contact.mass", 1.0)], "contact.mass", ("is not a key of the format", "sigma0")),
    ("unknown-sensor", [("sensor.noise", 0.1)], "sensor.noise", ("is not a key of the format", "noise_t")),
    ("unknown-actuator", [("actuator.gain", 1.0)], "actuator.gain", ("is not a key of the format", "tau")),
    ("unknown-truth", [("truth.utilization", 0.9)], "truth.utilization", ("is not a key of the format",)),
    ("unknown-component-key", [("load.0.slope", 1.0)], "load[0].slope", ("is not a key of the format", "rate")),
    (
        "unknown-table-key",
        [("mu_scale", [{"kind": "table", "t": [0.0, 1.0], "value": [1.0, 1.0], "v": 1.0}])],
        "mu_scale[0].v",
        ("is not a key of the format",),
    ),
    # --- required keys ----------------------------------------------------------------------
    ("missing-duration", [("duration", DELETE)], "duration", ("is required",)),
    ("missing-contact", [("contact", DELETE)], "[contact]", ("is required",)),
    *[
        (f"missing-contact-{k}", [(f"contact.{k}", DELETE)], f"contact.{k}", ("is required",))
        for k in ("m", "k", "beta", "M", "sigma0", "sigma1", "sigma2", "mu_s", "mu_d", "nu0")
    ],
    ("missing-sensor", [("sensor", DELETE)], "[sensor]", ("is required",)),
    ("missing-sensor-rate", [("sensor.rate", DELETE), ("sensor.noise_t", 0.1)], "sensor.rate", ("is required",)),
    # --- numeric bounds ---------------------------------------------------------------------
    ("duration-zero", [("duration", 0.0)], "duration = 0.0", ("must be > 0",)),
    ("duration-negative", [("duration", -1.0)], "duration = -1.0", ("must be > 0",)),
    ("m-zero", [("contact.m", 0.0)], "contact.m = 0.0", ("must be > 0",)),
    ("k-negative", [("contact.k", -5.0)], "contact.k = -5.0", ("must be > 0",)),
    ("k-zero", [("contact.k", 0)], "contact.k = 0", ("must be > 0",)),
    ("beta-negative", [("contact.beta", -0.1)], "contact.beta = -0.1", ("must be >= 0",)),
    ("M-zero", [("contact.M", 0.0)], "contact.M = 0.0", ('must be > 0 or "fixed"',)),
    ("M-negative", [("contact.M", -0.1)], "contact.M = -0.1", ('must be > 0 or "fixed"',)),
    ("M-inf", [("contact.M", math.inf)], "contact.M = inf", ("finite",)),
    ("M-other-string", [("contact.M", "heavy")], "contact.M = 'heavy'", ('"fixed"',)),
    ("sigma0-zero", [("contact.sigma0", 0.0)], "contact.sigma0 = 0.0", ("must be > 0",)),
    ("sigma1-negative", [("contact.sigma1", -1.0)], "contact.sigma1 = -1.0", ("must be >= 0",)),
    ("sigma2-negative", [("contact.sigma2", -1e-3)], "contact.sigma2 = -0.001", ("must be >= 0",)),
    ("mu_s-zero", [("contact.mu_s", 0.0), ("contact.mu_d", 0.0)], "contact.mu_s = 0.0", ("must be > 0",)),
    ("mu_d-zero", [("contact.mu_d", 0.0)], "contact.mu_d = 0.0", ("must be > 0",)),
    ("mu_d-negative", [("contact.mu_d", -0.2)], "contact.mu_d = -0.2", ("must be > 0",)),
    ("mu_d-above-mu_s", [("contact.mu_d", 0.9)], "contact.mu_d = 0.9", ("must be <= contact.mu_s = 0.8",)),
    ("nu0-zero", [("contact.nu0", 0.0)], "contact.nu0 = 0.0", ("must be > 0",)),
    ("rate-zero", [("sensor.rate", 0.0)], "sensor.rate = 0.0", ("must be > 0",)),
    ("rate-negative", [("sensor.rate", -100.0)], "sensor.rate = -100.0", ("must be > 0",)),
    ("noise_t-negative", [("sensor.noise_t", -0.01)], "sensor.noise_t = -0.01", ("must be >= 0",)),
    ("noise_n-negative", [("sensor.noise_n", -0.01)], "sensor.noise_n = -0.01", ("must be >= 0",)),
    ("resolution-negative", [("sensor.resolution", -0.001)], "sensor.resolution = -0.001", ("must be >= 0",)),
    ("delay-negative", [("sensor.delay", -1)], "sensor.delay = -1", ("must be >= 0",)),
    ("delay-fraction", [("sensor.delay", 1.5)], "sensor.delay = 1.5", ("whole number",)),
    ("dropout-one", [("sensor.dropout", 1.0)], "sensor.dropout = 1.0", ("[0, 1)",)),
    ("dropout-above-one", [("sensor.dropout", 1.5)], "sensor.dropout = 1.5", ("[0, 1)",)),
    ("dropout-negative", [("sensor.dropout", -0.1)], "sensor.dropout = -0.1", ("[0, 1)",)),
    ("seed-fraction", [("sensor.seed", 0.5)], "sensor.seed = 0.5", ("whole number",)),
    ("seed-negative", [("sensor.seed", -3)], "sensor.seed = -3", ("must be >= 0",)),
    ("duration-inf", [("duration", math.inf)], "duration = inf", ("finite",)),
    ("k-nan", [("contact.k", math.nan)], "contact.k = nan", ("finite",)),
    # --- pad --------------------------------------------------------------------------------
    ("pad-value", [("contact.pad", "soft")], "contact.pad = 'soft'", ('"compliant" or "rigid"',)),
    ("pad-not-string", [("contact.pad", 1)], "contact.pad = 1", ('"compliant" or "rigid"',)),
    (
        "rigid-and-fixed",
        [("contact.pad", "rigid"), ("contact.M", "fixed"), ("load", DELETE)],
        "contact.M",
        ("rigid", "nothing could move"),
    ),
    # --- non-numbers ------------------------------------------------------------------------
    ("duration-string", [("duration", "3.0")], "duration = '3.0'", ("must be a number",)),
    ("k-boolean", [("contact.k", True)], "contact.k = True", ("must be a number",)),
    ("M-boolean", [("contact.M", False)], "contact.M = False", ("must be a number",)),
    ("rate-string", [("sensor.rate", "1 kHz")], "sensor.rate = '1 kHz'", ("must be a number",)),
    ("seed-boolean", [("sensor.seed", True)], "sensor.seed = True", ("whole number",)),
    ("delay-string", [("sensor.delay", "2")], "sensor.delay = '2'", ("whole number",)),
    ("component-value-string", [("load.0.rate", "1.0")], "load[0].rate = '1.0'", ("must be a number",)),
    ("component-value-boolean", [("grip.0.value", True)], "grip[0].value = True", ("must be a number",)),
    ("component-value-array", [("grip.0.value", [1.0, 2.0])], "grip[0].value = [1.0, 2.0]", ("must be a number",)),
    (
        "table-entry-string",
        [("grip", [{"kind": "table", "t": [0.0, "1"], "value": [1.0, 2.0]}])],
        "grip[0].t",
        ("array of finite numbers",),
    ),
    (
        "table-entry-boolean",
        [("grip", [{"kind": "table", "t": [0.0, 1.0], "value": [1.0, True]}])],
        "grip[0].value",
        ("array of finite numbers",),
    ),
    (
        "table-not-array",
        [("grip", [{"kind": "table", "t": 0.0, "value": 1.0}])],
        "grip[0].t",
        ("array of finite numbers",),
    ),
    ("actuator-string", [("actuator.tau", "fast")], "actuator.tau = 'fast'", ("must be a number",)),
    ("truth-string", [("truth.merge_gap", "0.02")], "truth.merge_gap = '0.02'", ("must be a number",)),
    ("name-not-string", [("name", 3)], "name = 3", ("must be a string",)),
    ("contact-not-table", [("contact", 3)], "contact", ("must be a table",)),
    ("sensor-not-table", [("sensor", "fast")], "sensor", ("must be a table",)),
    ("signal-not-array", [("grip", 2.0)], "[[grip]]", ("array of tables",)),
    # --- signal components ------------------------------------------------------------------
    ("kind-unknown", [("load.0.kind", "square")], "load[0].kind = 'square'", ("must be one of", "ramp")),
    ("kind-missing", [("load.0.kind", DELETE)], "load[0].kind", ("is required", "constant")),
    ("kind-not-string", [("load.0.kind", 3)], "load[0].kind = 3", ("must be one of",)),
    ("kind-array", [("load.0.kind", ["ramp"])], "load[0].kind", ("must be one of",)),
    ("kind-inline-table", [("load.0.kind", {"a": 1})], "load[0].kind", ("must be one of",)),
    ("constant-needs-value", [("grip", [{"kind": "constant"}])], "grip[0].value", ("is required",)),
    ("step-needs-time", [("load", [{"kind": "step", "value": 1.0}])], "load[0].time", ("is required",)),
    ("step-needs-value", [("load", [{"kind": "step", "time": 1.0}])], "load[0].value", ("is required",)),
    ("ramp-needs-rate", [("load", [{"kind": "ramp", "start": 0.1}])], "load[0].rate", ("is required",)),
    ("sine-needs-amplitude", [("load", [{"kind": "sine", "frequency": 2.0}])], "load[0].amplitude", ("is required",)),
    ("sine-needs-frequency", [("load", [{"kind": "sine", "amplitude": 2.0}])], "load[0].frequency", ("is required",)),
    ("table-needs-t", [("load", [{"kind": "table", "value": [1.0]}])], "load[0].t", ("is required",)),
    ("table-needs-value", [("load", [{"kind": "table", "t": [0.0]}])], "load[0].value", ("is required",)),
    (
        "table-t-repeated",
        [("mu_scale", [{"kind": "table", "t": [0.0, 1.0, 1.0], "value": [1.0, 1.0, 0.7]}])],
        "mu_scale[0].t",
        ("strictly increasing",),
    ),
    (
        "table-t-decreasing",
        [("mu_scale", [{"kind": "table", "t": [0.0, 2.0, 1.0], "value": [1.0, 1.0, 0.7]}])],
        "mu_scale[0].t",
        ("strictly increasing",),
    ),
    (
        "table-length",
        [("mu_scale", [{"kind": "table", "t": [0.0, 2.0, 2.05], "value": [1.0, 0.7]}])],
        "mu_scale[0].value",
        ("expected as many as mu_scale[0].t",),
    ),
    ("table-empty", [("mu_scale", [{"kind": "table", "t": [], "value": []}])], "mu_scale[0].t", ("non-empty",)),
    (
        "table-nonfinite",
        [("grip", [{"kind": "table", "t": [0.0, 1.0], "value": [1.0, math.inf]}])],
        "grip[0].value",
        ("finite",),
    ),
    (
        "ramp-stop-before-start",
        [("load", [{"kind": "ramp", "rate": 1.0, "start": 0.3, "stop": 0.2}])],
        "load[0].stop = 0.2",
        ("must be >= load[0].start = 0.3",),
    ),
    (
        "second-component",
        [("load", [{"kind": "ramp", "rate": 1.0}, {"kind": "sine", "amplitude": 1.0}])],
        "load[1].frequency",
        ("is required",),
    ),
    ("step-in-base", [("base", [{"kind": "step", "time": 0.1, "value": 1e-3}])], "base[0].kind", ("[[base]]",)),
    ("load-on-fixed", [("contact.M", "fixed")], "[[load]]", ("fixed",)),
    ("base-starts-off-zero", [("base", [{"kind": "constant", "value": 1e-3}])], "[[base]]", ("expected 0",)),
    (
        "base-sine-phase-at-0",
        [("base", [{"kind": "sine", "amplitude": 1e-3, "frequency": 1.0, "phase": 1.0}])],
        "[[base]]",
        ("expected 0",),
    ),
    (
        "base-sine-jumps-at-start",
        [("base", [{"kind": "sine", "amplitude": 1e-3, "frequency": 1.0, "phase": 1.5707963267948966, "start": 0.2}])],
        "base[0].phase",
        ("jump", "sin(phase) = 0"),
    ),
    # --- rules slipguard adds: runs that cannot be simulated (docs/format.md) -----------------
    (
        "run-table-too-big",
        [("duration", 1e6)],
        "duration = 1000000.0 s at sensor.rate = 1000.0 Hz",
        ("134 GiB", "1000000001 rows x 18 columns x 8 bytes", "the limit is 2 GiB"),
    ),
    (
        "run-table-too-big-rate",
        [("sensor.rate", 1e9)],
        "duration = 0.5 s at sensor.rate = 1000000000.0 Hz",
        ("500000001 rows x 18 columns",),
    ),
    (
        "run-table-closed-loop",
        [("duration", 2e4), ("actuator.tau", 0.0)],
        "duration = 20000.0",
        ("20000001 rows x 22 columns", "3.28 GiB"),
    ),
    ("nu0-tiny", [("contact.nu0", 1e-300)], "contact.nu0 = 1e-300 m/s", ("smallest Stribeck velocity", "1e-09 m/s")),
    ("grip-negative", [("grip.0.value", -2.0)], "[[grip]]", ("goes down to -2 N at t = 0 s", "expected >= 0")),
    (
        "grip-ramp-negative",
        [("grip", [{"kind": "constant", "value": 1.0}, {"kind": "ramp", "rate": -4.0}])],
        "[[grip]]",
        ("goes down to -1 N at t = 0.5 s",),
    ),
    (
        "grip-sine-dips",
        [
            (
                "grip",
                [
                    {"kind": "constant", "value": 1.0},
                    {"kind": "sine", "amplitude": 1.5, "frequency": 2.0, "start": 0.1},
                ],
            )
        ],
        "[[grip]]",
        ("goes down to -0.5 N at t = 0.475 s",),
    ),
    (
        "mu_scale-negative",
        [("mu_scale", [{"kind": "table", "t": [0.0, 0.25], "value": [1.0, -1.0]}])],
        "[[mu_scale]]",
        ("goes down to -1 at t = 0.25 s",),
    ),
    (
        "mu_scale-constant-negative",
        [("mu_scale", [{"kind": "constant", "value": -1.0}])],
        "[[mu_scale]]",
        ("goes down to -1 at t = 0 s", "a friction coefficient cannot be negative"),
    ),
    (
        "base-sine-1MHz",
        [("base", [{"kind": "sine", "amplitude": 1e-6, "frequency": 1e6}])],
        "base[0].frequency = 1000000.0 Hz",
        ("Nyquist frequency sensor.rate / 2 = 500.0 Hz",),
    ),
    (
        "load-sine-above-nyquist",
        [("load", [{"kind": "sine", "amplitude": 0.1, "frequency": 500.5}])],
        "load[0].frequency = 500.5 Hz",
        ("Nyquist",),
    ),
    # --- actuator ---------------------------------------------------------------------------
    ("tau-negative", [("actuator.tau", -0.01)], "actuator.tau = -0.01", ("must be >= 0",)),
    ("rate_limit-zero", [("actuator.rate_limit", 0.0)], "actuator.rate_limit = 0.0", ("must be > 0",)),
    ("rate_limit-negative", [("actuator.rate_limit", -10.0)], "actuator.rate_limit = -10.0", ("must be > 0",)),
    ("fn_min-negative", [("actuator.fn_min", -0.5)], "actuator.fn_min = -0.5", ("must be >= 0",)),
    (
        "fn_max-equal",
        [("actuator.fn_min", 2.0), ("actuator.fn_max", 2.0)],
        "actuator.fn_max = 2.0",
        ("must be > actuator.fn_min = 2.0",),
    ),
    (
        "fn_max-below",
        [("actuator.fn_min", 2.0), ("actuator.fn_max", 1.0)],
        "actuator.fn_max = 1.0",
        ("must be > actuator.fn_min = 2.0",),
    ),
    (
        "fn_max-default-below-fn_min",
        [("actuator.fn_min", 25.0)],
        "actuator.fn_max = 20.0",
        ("must be > actuator.fn_min = 25.0",),
    ),
    # --- truth ------------------------------------------------------------------------------
    ("utilisation-zero", [("truth.utilisation", 0.0)], "truth.utilisation = 0.0", ("(0, 1]",)),
    ("utilisation-above-one", [("truth.utilisation", 1.01)], "truth.utilisation = 1.01", ("(0, 1]",)),
    (
        "min_sliding_velocity-negative",
        [("truth.min_sliding_velocity", -1e-3)],
        "truth.min_sliding_velocity = -0.001",
        ("must be >= 0",),
    ),
    ("min_event-negative", [("truth.min_event", -0.1)], "truth.min_event = -0.1", ("must be >= 0",)),
    ("merge_gap-negative", [("truth.merge_gap", -0.1)], "truth.merge_gap = -0.1", ("must be >= 0",)),
]


@pytest.mark.parametrize(("changes", "key", "fragments"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_rule(valid_doc, write_scenario, changes, key, fragments):
    for path, value in changes:
        mutate(valid_doc, path, value)
    expect_error(write_scenario(valid_doc, "broken.toml"), key, *fragments)


def test_spec_example_message_verbatim(valid_doc, write_scenario):
    """The example of docs/format.md, word for word (the file named as given)."""
    path = write_scenario(mutate(valid_doc, "contact.mu_d", 0.9), "scenario.toml")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: contact.mu_d = 0.9 must be <= contact.mu_s = 0.8"


def test_signal_as_single_table_is_refused(write_scenario):
    """``[load]`` (one table) instead of ``[[load]]`` must not pass silently as one component."""
    text = (
        "duration = 1.0\n[contact]\nM = 0.1\nm = 0.002\nk = 2000.0\nbeta = 2.0\nsigma0 = 1e4\nsigma1 = 10.0\n"
        'sigma2 = 0.1\nmu_s = 0.8\nmu_d = 0.6\nnu0 = 1e-3\n[sensor]\nrate = 1000.0\n[load]\nkind = "ramp"\nrate = 1.0\n'
    )
    expect_error(write_scenario(text, "single.toml"), "[[load]]", "array of tables")


def test_invalid_toml(write_scenario):
    path = write_scenario("duration = 3.0\n[contact\nm = 0.002\n", "bad.toml")
    expect_error(path, "not valid TOML")


def test_duplicate_key_is_invalid_toml(write_scenario):
    path = write_scenario("duration = 3.0\nduration = 4.0\n", "dup.toml")
    expect_error(path, "not valid TOML")


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.toml"
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: no such scenario file"


def test_unknown_builtin_name():
    with pytest.raises(ScenarioError, match="neither a scenario file nor a built-in scenario"):
        load_scenario("no-such-builtin-scenario")


# --- valid edge cases ---------------------------------------------------------------------------


def test_rigid_pad_may_omit_m_k_beta(valid_doc, write_scenario):
    for key in ("m", "k", "beta"):
        del valid_doc["contact"][key]
    valid_doc["contact"]["pad"] = "rigid"
    s = load_scenario(write_scenario(valid_doc))
    assert s.contact.rigid_pad
    assert not s.contact.fixed_object
    assert s.contact.sigma0 == 1.0e4


def test_compliant_pad_default(valid_doc, write_scenario):
    del valid_doc["contact"]["pad"]
    assert load_scenario(write_scenario(valid_doc)).contact.pad == "compliant"


def test_fixed_object_without_load_is_valid(valid_doc, write_scenario):
    valid_doc["contact"]["M"] = "fixed"
    del valid_doc["load"]
    valid_doc["base"] = [{"kind": "ramp", "rate": 0.01}]
    s = load_scenario(write_scenario(valid_doc))
    assert s.contact.fixed_object
    assert s.contact.object_mass == math.inf


@pytest.mark.parametrize(
    ("path", "value"),
    [
        ("contact.beta", 0.0),
        ("contact.sigma1", 0.0),
        ("contact.sigma2", 0.0),
        ("contact.mu_d", 0.8),  # mu_d = mu_s
        ("sensor.noise_t", 0.0),
        ("sensor.resolution", 0.0),
        ("sensor.delay", 0),
        ("sensor.dropout", 0.0),
        ("sensor.dropout", 0.999),
        ("contact.k", 2000),  # integers are numbers
        ("truth.utilisation", 1.0),
        ("truth.min_event", 0.0),
        ("actuator.tau", 0.0),
        ("load.0.stop", math.inf),
        ("actuator.rate_limit", math.inf),  # inf: no rate limit, the default
    ],
)
def test_boundary_values_are_valid(valid_doc, write_scenario, path, value):
    s = load_scenario(write_scenario(mutate(valid_doc, path, value)))
    assert s.duration == 0.5


def test_defaults(valid_doc, write_scenario):
    """Everything but the required keys gets the default shown in docs/format.md."""
    del valid_doc["name"]
    del valid_doc["load"]
    del valid_doc["grip"]
    s = load_scenario(write_scenario(valid_doc))
    assert s.name == ""
    sensor = s.sensor
    assert (sensor.noise_t, sensor.noise_n, sensor.seed, sensor.resolution, sensor.delay, sensor.dropout) == (
        0.0,
        0.0,
        0,
        0.0,
        0,
        0.0,
    )
    assert s.actuator is None
    assert s.truth == Truth(utilisation=0.95, min_sliding_velocity=1.0e-3, min_event=0.005, merge_gap=0.02)
    t = np.linspace(0.0, 0.5, 11)
    np.testing.assert_array_equal(s.mu_scale(t), np.ones_like(t))
    np.testing.assert_array_equal(s.mu_scale.derivative(t), np.zeros_like(t))
    for signal in (s.load, s.grip, s.base):
        np.testing.assert_array_equal(signal(t), np.zeros_like(t))
    assert s.n_samples == 501


def test_actuator_defaults(valid_doc, write_scenario):
    valid_doc["actuator"] = {"tau": 0.02}
    s = load_scenario(write_scenario(valid_doc))
    assert s.actuator == Actuator(tau=0.02, rate_limit=math.inf, fn_min=0.0, fn_max=20.0)


def test_empty_actuator_table_is_all_defaults(valid_doc, write_scenario):
    path = write_scenario(valid_doc)
    path.write_text(path.read_text() + "[actuator]\n")
    assert load_scenario(path).actuator == Actuator()


def test_values_are_read(valid_doc, write_scenario):
    valid_doc["sensor"] = {
        "rate": 500,
        "noise_t": 0.01,
        "noise_n": 0.02,
        "seed": 7,
        "resolution": 0.001,
        "delay": 3,
        "dropout": 0.1,
    }
    valid_doc["truth"] = {"utilisation": 0.9, "min_sliding_velocity": 2e-3, "min_event": 0.01, "merge_gap": 0.05}
    s = load_scenario(write_scenario(valid_doc))
    assert s.sensor.rate == 500.0 and isinstance(s.sensor.rate, float)
    assert (s.sensor.seed, s.sensor.delay) == (7, 3)
    assert s.truth == Truth(0.9, 2e-3, 0.01, 0.05)
    assert s.label == "scenario"


@pytest.mark.parametrize("name", builtin_names())
def test_builtin_scenarios_are_valid(name):
    s = load_scenario(name)
    assert s.duration > 0
    assert s.source == name


# --- command line ------------------------------------------------------------------------------


def test_cli_invalid_scenario_exits_2_without_output(valid_doc, write_scenario, tmp_path, capsys):
    bad = write_scenario(mutate(valid_doc, "contact.mu_d", 0.9), "bad.toml")
    out = tmp_path / "out.csv"
    status = main(["simulate", str(bad), "-o", str(out)])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert f"{bad}: contact.mu_d = 0.9 must be <= contact.mu_s = 0.8" in lines[0]
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]  # no partial file either


def test_cli_missing_file_exits_2(tmp_path, capsys):
    out = tmp_path / "out.csv"
    assert main(["simulate", str(tmp_path / "missing.toml"), "-o", str(out)]) == 2
    assert "no such scenario file" in capsys.readouterr().err
    assert not out.exists()


def test_cli_valid_scenario_writes_output(valid_doc, write_scenario, tmp_path, capsys):
    valid_doc["duration"] = 0.05
    good = write_scenario(valid_doc, "good.toml")
    out = tmp_path / "out.csv"
    assert main(["simulate", str(good), "-o", str(out)]) == 0
    assert out.exists()
    assert len(out.read_text().splitlines()) == 1 + 51
    assert "good" in capsys.readouterr().out


# --- rules slipguard adds: exact messages, the edges that stay valid, the command line ----------


def test_run_table_message_verbatim(valid_doc, write_scenario):
    """The size a run would need, how it is counted, and the limit (issue 10: 1e6 s at 1 kHz)."""
    path = write_scenario(mutate(valid_doc, "duration", 1e6), "long.toml")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == (
        f"{path}: duration = 1000000.0 s at sensor.rate = 1000.0 Hz makes a run table of 134 GiB "
        "(1000000001 rows x 18 columns x 8 bytes); the limit is 2 GiB: shorten the run or lower the rate"
    )
    assert 1000000001 * 18 * 8 / 1024**3 == pytest.approx(134.1, abs=0.05)  # the figure, counted independently


def test_run_table_columns_are_the_simulators():
    """The rule counts the columns the simulator writes, open and closed loop."""
    from slipguard.scenario import loader
    from slipguard.sim.run import CLOSED_LOOP_COLUMNS, COLUMNS

    assert loader._RUN_COLUMNS == len(COLUMNS)
    assert loader._CLOSED_LOOP_COLUMNS == len(COLUMNS) + len(CLOSED_LOOP_COLUMNS)


@pytest.mark.parametrize(
    ("path", "value"),
    [
        ("duration", 2.0 * 1024**3 / (18 * 8) / 1000.0 - 1.0),  # just under the limit at 1 kHz
        ("contact.nu0", 1e-9),  # the smallest Stribeck velocity
        ("grip", [{"kind": "constant", "value": 0.0}]),  # no contact is a grip of 0, not below
        ("grip", [{"kind": "constant", "value": 1.0}, {"kind": "ramp", "rate": -2.0}]),  # reaches 0 at the end
        ("mu_scale", [{"kind": "constant", "value": 0.0}]),  # a frictionless surface
        ("base", [{"kind": "sine", "amplitude": 1e-6, "frequency": 500.0}]),  # at the Nyquist frequency
    ],
)
def test_added_rules_keep_their_edges_valid(valid_doc, write_scenario, path, value):
    s = load_scenario(write_scenario(mutate(valid_doc, path, value)))
    assert s.duration > 0


def test_closed_loop_grip_is_checked_at_t0_only(valid_doc, write_scenario):
    """In closed loop [[grip]] only sets fn at t = 0: a ramp below 0 later is the controller's business."""
    valid_doc["grip"] = [{"kind": "constant", "value": 1.0}, {"kind": "ramp", "rate": -4.0}]
    valid_doc["actuator"] = {"tau": 0.02}
    assert load_scenario(write_scenario(valid_doc)).actuator is not None
    valid_doc["grip"] = [{"kind": "constant", "value": -1.0}]
    expect_error(write_scenario(valid_doc, "neg.toml"), "[[grip]]", "goes down to -1 N at t = 0 s")


def test_cli_refuses_unsimulable_scenario_without_output(valid_doc, write_scenario, tmp_path, capsys):
    bad = write_scenario(mutate(valid_doc, "contact.nu0", 1e-300), "bad.toml")
    out, png = tmp_path / "out.csv", tmp_path / "out.png"
    assert main(["simulate", str(bad), "-o", str(out), "--plot", str(png)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.strip() == (
        f"slipguard simulate: error: {bad}: contact.nu0 = 1e-300 m/s is below the smallest Stribeck velocity "
        "slipguard simulates, 1e-09 m/s (a slower one is no physical contact, and its 1 / nu0^2 overflows)"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_mistyped_builtin_name_suggests_the_closest():
    with pytest.raises(ScenarioError) as info:
        load_scenario("ramp-to-slp")
    assert str(info.value) == (
        "ramp-to-slp: neither a scenario file nor a built-in scenario (see `slipguard scenarios`); "
        "did you mean ramp-to-slip?"
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario("xyzzy")
    assert "did you mean" not in str(info.value)


@pytest.mark.parametrize(
    ("name", "value", "fragment"),
    [
        ("duration", 1e6, "sweep point 0 (duration=1e+06): duration = 1000000.0 s at sensor.rate = 1000.0 Hz"),
        ("contact.nu0", 1e-300, "sweep point 0 (nu0=1e-300): contact.nu0 = 1e-300 m/s is below"),
        ("sensor.rate", 4.0, "sweep point 0 (rate=4): base[0].frequency = 3.0 Hz is above the sensor's Nyquist"),
    ],
)
def test_sweep_points_obey_the_added_rules(name, value, fragment):
    """A sweep point is a scenario changed in code: check_simulable applies the same rules to it."""
    from slipguard.evaluation.sweep import point_scenarios

    base = load_scenario("hold-shake-slip")
    with pytest.raises(ScenarioError) as info:
        point_scenarios(base, [{name: value}])
    assert str(info.value).startswith(fragment), str(info.value)
    assert point_scenarios(base, [{"contact.mu_s": 0.9}])[0][0].contact.mu_s == 0.9  # a valid point passes
