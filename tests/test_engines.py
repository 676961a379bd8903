"""Both engines reproduce, bit for bit, the episodes they simulated before the shared base.

``fixtures/engine_episodes.json`` holds the records of the reference gait and perturbed copies
(walking, falling, reaching the goal) as the engines produced them at the commit before issue
15's refactor (6ae64d6). Regenerate it only for an intended change of the physics:
``python tests/test_engines.py``.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from gaitbench_plugins.drake import default_sim_config as drake_config
from gaitbench_plugins.drake.simulator import DrakeSimulator
from gaitbench_plugins.mujoco import default_sim_config as mujoco_config
from gaitbench_plugins.mujoco.simulator import MujocoSimulator
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

FIXTURE = Path(__file__).parent / "fixtures" / "engine_episodes.json"
#: Engine settings of each recorded case: the defaults (15 s), and 6-s episodes from the other
#: start posture (and, in Drake, with the other servo discretisation).
SHORT = {"start_posture": "walk_ready", "max_seconds": 6.0}
CASES = {
    "drake": (DrakeSimulator, drake_config, {}),
    "drake_walk_ready_backward_euler": (
        DrakeSimulator,
        drake_config,
        {**SHORT, "servo_discretization": "backward_euler"},
    ),
    "mujoco": (MujocoSimulator, mujoco_config, {}),
    "mujoco_walk_ready": (MujocoSimulator, mujoco_config, SHORT),
}


def record(episode) -> dict:
    """The fields of an Episode that the fitness and the reports read, JSON-ready."""
    return {
        "termination": episode.termination,
        "sim_seconds": float(episode.sim_seconds),
        "fall_time": None if episode.fall_time is None else float(episode.fall_time),
        "goal_time": None if episode.goal_time is None else float(episode.goal_time),
        "distance": episode.distance,
        "lateral_drift": episode.lateral_drift,
        "tracking_rms": episode.tracking_rms,
        "extra": {key: float(value) for key, value in episode.extra.items()},
        "interval_times": episode.interval_times.tolist(),
        "interval_xy": episode.interval_xy.tolist(),
    }


def simulate(case: str, chromosomes: list[list[float]]) -> list[dict]:
    """The records of ``chromosomes`` in one case's engine."""
    engine, config, overrides = CASES[case]
    simulator = engine(config(**overrides))
    gait = make_gait_model(default_gait_config())
    seconds = float(simulator.cfg.max_seconds)
    return [
        record(simulator.run_episode(gait.trajectory(np.array(x), seconds))) for x in chromosomes
    ]


@pytest.fixture(scope="module")
def recorded() -> dict:
    return json.loads(FIXTURE.read_text())


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_episodes_equal_the_recorded_ones_bit_for_bit(case, recorded):
    """Every recorded field, floats compared exactly (JSON keeps a float's repr)."""
    expected = recorded["episodes"][case]
    assert simulate(case, recorded["chromosomes"]) == expected


def test_the_recorded_episodes_cover_every_ending(recorded):
    """The fixture exercises goal, fall and timeout in both engines, so equality means much."""
    endings = {
        case: {row["termination"] for row in rows} for case, rows in recorded["episodes"].items()
    }
    assert endings["drake"] == endings["mujoco"] == {"goal", "fell"}
    assert "timeout" in endings["drake_walk_ready_backward_euler"] | endings["mujoco_walk_ready"]
    distances = [row["distance"] for rows in recorded["episodes"].values() for row in rows]
    assert all(math.isfinite(distance) for distance in distances)


def capture() -> None:
    """Write the fixture: the reference and four copies with noise of 5 % of each bound width."""
    gait = make_gait_model(default_gait_config())
    reference, lower, upper = gait.reference(), gait.layout.lower, gait.layout.upper
    rng = np.random.default_rng(0)
    noisy = [reference + rng.normal(size=reference.size) * 0.05 * (upper - lower) for _ in range(4)]
    chromosomes = [reference.tolist()] + [np.clip(x, lower, upper).tolist() for x in noisy]
    episodes = {case: simulate(case, chromosomes) for case in CASES}
    FIXTURE.write_text(json.dumps({"chromosomes": chromosomes, "episodes": episodes}, indent=1))


if __name__ == "__main__":
    capture()
