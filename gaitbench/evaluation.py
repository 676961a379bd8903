"""One individual's evaluation: chromosome -> trajectory -> episode -> fitness.

The pipeline is built from config inside each worker process (Drake objects
cannot be pickled), and everything it returns is plain data.
"""

from __future__ import annotations

import json
import math
import time
import traceback
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np
from omegaconf import DictConfig

from gaitbench import plugins
from gaitbench.episode import Episode
from gaitbench.world import NOMINAL, SURVIVED, World, aggregate


@dataclass
class Evaluation:
    """One chromosome's fitness and the episode figures the tracker logs."""

    fitness: float
    termination: str
    distance: float
    lateral_drift: float
    sim_seconds: float
    wall_seconds: float
    goal_time: float | None = None
    fall_time: float | None = None
    tracking_rms: float = float("nan")
    failure: str | None = None
    #: Share of the evaluation's worlds in which the robot stayed up (goal or timeout).
    worlds_survived: float = math.nan
    #: With K > 1 worlds: each world's [fitness, distance, termination], JSON, in world order.
    world_outcomes: str = ""
    #: Filled by the run: which generation asked for it, its id, and whether it came from the cache.
    generation: int = -1
    chromosome_id: int = -1
    cached: bool = False

    @property
    def failed(self) -> bool:
        return self.termination == "failed"

    @property
    def speed(self) -> float:
        """Forward speed (m/s) over the simulated time."""
        return self.distance / self.sim_seconds if self.sim_seconds > 0 else 0.0

    def as_row(self) -> dict:
        row = asdict(self)
        row["speed"] = self.speed
        return row


class EvaluationPipeline:
    """Turns chromosomes into evaluations with the configured gait, simulator and fitness."""

    def __init__(self, cfg: DictConfig) -> None:
        self.gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
        self.simulator = plugins.get("simulator", cfg.sim.plugin)(cfg.sim)
        self.fitness_function = plugins.get("fitness", cfg.fitness.plugin)
        self.fitness_cfg = cfg.fitness
        self.episode_seconds = float(cfg.sim.max_seconds)

    def episode(self, chromosome: np.ndarray, world: World = NOMINAL) -> Episode:
        """Simulate one chromosome in ``world``; a bad chromosome or a solver fault becomes a
        failed episode. A simulator is handed a world only when it is not the nominal one."""
        start = time.perf_counter()
        try:
            x = self.gait.layout.check(chromosome)
            trajectory = self.gait.trajectory(x, self.episode_seconds)
            episode = (
                self.simulator.run_episode(trajectory)
                if world.nominal
                else self.simulator.run_episode(trajectory, world)
            )
            episode.cycle_seconds = trajectory.cycle_seconds
            return episode
        except Exception as error:  # noqa: BLE001 - one bad individual must never kill a run
            reason = f"{type(error).__name__}: {error}".splitlines()[0]
            episode = Episode.failed(reason, time.perf_counter() - start)
            episode.extra["traceback"] = traceback.format_exc(limit=3)
            return episode

    def evaluate(self, chromosome: np.ndarray, world: World = NOMINAL) -> Evaluation:
        episode = self.episode(chromosome, world)
        fitness = (
            0.0
            if episode.termination == "failed"
            else self.fitness_function(episode, self.fitness_cfg)
        )
        if not np.isfinite(fitness):
            fitness, episode.failure, episode.termination = 0.0, "non-finite fitness", "failed"
        return Evaluation(
            fitness=float(fitness),
            termination=episode.termination,
            distance=episode.distance,
            lateral_drift=episode.lateral_drift,
            sim_seconds=episode.sim_seconds,
            wall_seconds=episode.wall_seconds,
            goal_time=episode.goal_time,
            fall_time=episode.fall_time,
            tracking_rms=episode.tracking_rms,
            failure=episode.failure,
            worlds_survived=float(episode.termination in SURVIVED),
        )


def combine(evaluations: Sequence[Evaluation], how: str, cvar_share: float) -> Evaluation:
    """One chromosome's evaluation from its episodes in K worlds (world order).

    The fitness is their ``how`` aggregate (:func:`gaitbench.world.aggregate`); distance,
    drift, simulated time and tracking error are means, wall time the sum; the termination is
    "failed" only if every world failed, else the worst of the others (fell < timeout <
    goal). With one world the evaluation is that episode's, unchanged.
    """
    if len(evaluations) == 1:
        return evaluations[0]
    fitness = np.array([e.fitness for e in evaluations])
    terminations = [e.termination for e in evaluations]
    alive = [t for t in terminations if t != "failed"]
    termination = min(alive, key=["fell", "timeout", "goal"].index) if alive else "failed"
    failures = [e.failure for e in evaluations if e.failure]
    return replace(
        evaluations[0],
        fitness=aggregate(fitness, how, cvar_share),
        termination=termination,
        distance=float(np.mean([e.distance for e in evaluations])),
        lateral_drift=float(np.mean([e.lateral_drift for e in evaluations])),
        sim_seconds=float(np.mean([e.sim_seconds for e in evaluations])),
        wall_seconds=float(sum(e.wall_seconds for e in evaluations)),
        goal_time=None,
        fall_time=None,
        tracking_rms=float(np.mean([e.tracking_rms for e in evaluations])),
        failure=failures[0] if failures and not alive else None,
        worlds_survived=float(np.mean([t in SURVIVED for t in terminations])),
        world_outcomes=json.dumps(
            [[e.fitness, e.distance, e.termination] for e in evaluations], separators=(",", ":")
        ),
    )
