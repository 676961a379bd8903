"""One individual's evaluation: chromosome -> trajectory -> episode -> fitness.

The pipeline is built from config inside each worker process (Drake objects
cannot be pickled), and everything it returns is plain data.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import asdict, dataclass

import numpy as np
from omegaconf import DictConfig

from gaitbench import plugins
from gaitbench.episode import Episode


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

    def episode(self, chromosome: np.ndarray) -> Episode:
        """Simulate one chromosome; a bad chromosome or a solver fault becomes a failed episode."""
        start = time.perf_counter()
        try:
            x = self.gait.layout.check(chromosome)
            trajectory = self.gait.trajectory(x, self.episode_seconds)
            episode = self.simulator.run_episode(trajectory)
            episode.cycle_seconds = trajectory.cycle_seconds
            return episode
        except Exception as error:  # noqa: BLE001 - one bad individual must never kill a run
            reason = f"{type(error).__name__}: {error}".splitlines()[0]
            episode = Episode.failed(reason, time.perf_counter() - start)
            episode.extra["traceback"] = traceback.format_exc(limit=3)
            return episode

    def evaluate(self, chromosome: np.ndarray) -> Evaluation:
        episode = self.episode(chromosome)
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
        )
