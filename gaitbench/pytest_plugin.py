"""gaitbench's pytest plugin (entry point ``pytest11``): fixtures for a plugin's own tests.

Loaded in every pytest session of an environment with gaitbench installed, so it imports
nothing heavy until a fixture is used.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest


@pytest.fixture
def gaitbench_key_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Checkpoints signed with a throw-away key in this test's folder, never the user's."""
    folder = tmp_path / "gaitbench-config"
    monkeypatch.setenv("GAITBENCH_CONFIG_DIR", str(folder))
    return folder


@pytest.fixture
def gaitbench_stub_run(tmp_path: Path, gaitbench_key_dir: Path) -> Callable[..., Any]:
    """``run(overrides, folder="run", extra_plugins=())``: the real run loop on the stub
    simulator (:func:`gaitbench.testing.stub_run`), in this test's folder; returns RunResult."""
    from gaitbench.testing import stub_run

    def run(
        overrides: Sequence[str] = (), folder: str = "run", extra_plugins: Sequence[object] = ()
    ) -> Any:
        return stub_run(tmp_path / folder, overrides, extra_plugins)

    return run
