"""The final re-evaluation: a run's best gaits simulated again where the engine is faithful.

Optimising at a fast time step is fine if the result is checked at a step that agrees with a
finer one (docs/simulator.md, "Final re-evaluation"). With ``sim.final_time_step`` set, the
run's best gait and the next best, up to ``sim.final_top_k`` distinct genomes, are simulated
once more at that step, in the run's own process, by the same gait model, simulator plugin
and fitness with only the time step changed; the engine stays behind its plugin factory.
A gait scored over K worlds is re-simulated in the same K worlds (those of the generation
that scored it) and aggregated the same way, so both values measure the same thing.
"""

from __future__ import annotations

import time
from collections.abc import Iterable

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gaitbench.evaluation import EvaluationPipeline, combine
from gaitbench.records import Evaluation, FinalCheck
from gaitbench.simulation import final_sim_config
from gaitbench.world import draw_worlds, world_section


def candidates(
    best: np.ndarray, scored: Iterable[tuple[np.ndarray, Evaluation]], k: int
) -> list[tuple[np.ndarray, Evaluation]]:
    """The run's best genome, then the next best distinct ones of ``scored`` (every
    evaluation of the run with its genome), ``k`` in all.

    A genome evaluated more than once (K worlds redrawn each generation) counts with its best
    evaluation; failed evaluations are left out; ties keep the order genomes were first
    evaluated in.
    """
    top: dict[bytes, tuple[np.ndarray, Evaluation]] = {}
    for chromosome, evaluation in scored:
        key = chromosome.tobytes()
        if key not in top or evaluation.fitness > top[key][1].fitness:
            top[key] = (chromosome, evaluation)
    chosen = [top[best.tobytes()]]
    ranked = sorted(
        (item for key, item in top.items() if key != best.tobytes() and not item[1].failed),
        key=lambda item: -item[1].fitness,
    )
    return chosen + ranked[: k - 1]


def reevaluate(
    cfg: DictConfig, best: np.ndarray, scored: Iterable[tuple[np.ndarray, Evaluation]]
) -> FinalCheck:
    """Simulate the top ``cfg.sim.final_top_k`` genomes at ``cfg.sim.final_time_step``."""
    start = time.perf_counter()
    chosen = candidates(best, scored, int(cfg.sim.get("final_top_k", 1)))
    pipeline = EvaluationPipeline(OmegaConf.merge(cfg, {"sim": final_sim_config(cfg.sim)}))
    world = world_section(cfg)
    # The run's own step draws the worlds, so the push starts at the same instant in both.
    step = float(cfg.sim.get("time_step", 0.001))
    faithful, episodes = [], 0
    for chromosome, evaluation in chosen:
        worlds = draw_worlds(world, int(cfg.seed), evaluation.generation, step)
        outcomes = [pipeline.evaluate(chromosome, w) for w in worlds]
        faithful.append(combine(outcomes, str(world.aggregate), float(world.cvar_share)))
        episodes += len(outcomes)
    return FinalCheck(
        time_step=float(cfg.sim.final_time_step),
        chromosomes=[chromosome for chromosome, _ in chosen],
        fast=[evaluation for _, evaluation in chosen],
        faithful=faithful,
        wall_seconds=time.perf_counter() - start,
        episodes=episodes,
    )
