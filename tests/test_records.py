"""The records leaf: its import contract names every other core module, and an evaluation
takes every field it shares with its episode."""

from __future__ import annotations

import pkgutil
import tomllib
from dataclasses import fields
from pathlib import Path

import numpy as np

import gaitbench
from gaitbench.records import Episode, Evaluation

ROOT = Path(__file__).parents[1]


def test_the_leaf_contract_forbids_every_other_core_module():
    """A module added to gaitbench/ is forbidden to the records too (pyproject.toml)."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (leaf,) = [
        c
        for c in config["tool"]["importlinter"]["contracts"]
        if c.get("source_modules") == ["gaitbench.records"]
    ]
    core = {
        f"gaitbench.{m.name}"
        for m in pkgutil.iter_modules(gaitbench.__path__)
        if m.name not in ("records", "__main__")
    }
    assert core <= set(leaf["forbidden_modules"])
    assert "gaitbench_plugins" in leaf["forbidden_modules"]


def test_an_evaluation_carries_every_field_it_shares_with_its_episode():
    episode = Episode(
        interval_xy=np.array([[0.0, 0.0], [0.3, 0.02]]),
        interval_times=np.array([0.0, 0.96]),
        base_path=np.array([[0.0, 0.0, 0.0, 0.3], [1.2, 0.4, -0.05, 0.3]]),
        termination="fell",
        sim_seconds=1.2,
        wall_seconds=0.05,
        fall_time=1.2,
        tracking_rms=0.01,
        cycle_seconds=0.96,
    )
    evaluation = Evaluation.of(episode, 0.25)
    shared = [
        f.name for f in fields(Evaluation) if hasattr(episode, f.name) and f.name != "fitness"
    ]
    assert {"termination", "distance", "lateral_drift", "fall_time", "tracking_rms"} <= set(shared)
    assert all(getattr(evaluation, name) == getattr(episode, name) for name in shared)
    assert evaluation.fitness == 0.25 and evaluation.distance == 0.4
    assert evaluation.worlds_survived == 0.0 and not evaluation.failed
    assert Evaluation.of(Episode.not_simulated("bad genes"), 0.0).failed
