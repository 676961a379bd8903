"""One individual's evaluation: chromosome -> trajectory -> episode -> fitness.

The pipeline is built from config inside each worker process (Drake objects
cannot be pickled), and everything it returns is plain data.
"""

from __future__ import annotations

import json
import time
import traceback
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from omegaconf import DictConfig

from gaitbench import plugins
from gaitbench.records import SURVIVED, Episode, Evaluation
from gaitbench.world import NOMINAL, World, aggregate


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
            episode = Episode.not_simulated(reason, time.perf_counter() - start)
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
        return Evaluation.of(episode, float(fitness))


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
