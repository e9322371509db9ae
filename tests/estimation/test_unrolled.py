"""The unrolled steady-state steps: the committed module is what the generator writes, so the two cannot drift.

The generator, ``tools/gen_unrolled.py``, is a development tool of the
repository, outside the installed package; it is loaded here from its file.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

import slipguard.estimation._layout as layout
import slipguard.estimation._unrolled as unrolled

TOOL = Path(__file__).resolve().parents[2] / "tools" / "gen_unrolled.py"


@pytest.fixture(scope="module")
def generator() -> ModuleType:
    """tools/gen_unrolled.py, imported from its file."""
    spec = importlib.util.spec_from_file_location("gen_unrolled", TOOL)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("gen_unrolled", module)
    spec.loader.exec_module(module)
    return module


def test_the_committed_module_is_what_the_generator_writes(generator: ModuleType) -> None:
    assert generator.TARGET == Path(unrolled.__file__).resolve()
    assert Path(unrolled.__file__).read_text(encoding="utf-8") == generator.generated_module()


def test_check_reports_a_module_that_drifted(
    generator: ModuleType,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    copy = tmp_path / "_unrolled.py"
    copy.write_text(generator.generated_module(), encoding="utf-8")
    monkeypatch.setattr(generator, "TARGET", copy)
    assert generator.main(["--check"]) == 0
    copy.write_text(generator.generated_module().replace("e0 = ", "e0 = 2.0 * ", 1), encoding="utf-8")
    assert generator.main(["--check"]) == 1
    assert "is not what tools/gen_unrolled.py writes" in capsys.readouterr().err
    assert generator.main([]) == 0 and copy.read_text(encoding="utf-8") == generator.generated_module()


def test_the_runtime_package_holds_the_layout_and_no_generator() -> None:
    assert not hasattr(layout, "generated_module")
    assert "generated_module" not in layout.__all__
    assert all(isinstance(getattr(layout, name), int) for name in layout.__all__)
