"""The final re-evaluation: a run's best gaits simulated again where the engine is faithful.

Optimising at a fast time step is fine if the result is checked at a step that agrees with a
finer one (docs/simulator.md, "Final re-evaluation"). With ``sim.final_time_step`` set, the
run's best gait and the next best, up to ``sim.final_top_k`` distinct genomes, are simulated
once more at that step, in the run's own process, by the same gait model, simulator plugin
and fitness with only the time step changed; the engine stays behind its plugin factory.
"""

from __future__ import annotations

import time

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gaitbench.evaluation import EvaluationPipeline
from gaitbench.records import Evaluation, FinalCheck
from gaitbench.simulation import final_sim_config


def candidates(
    best: np.ndarray, cache: dict[bytes, Evaluation], k: int
) -> list[tuple[np.ndarray, Evaluation]]:
    """The run's best genome, then the next best distinct ones of ``cache``, ``k`` in all.

    Failed evaluations are left out; ties keep the order genomes were first evaluated in.
    """
    ranked = sorted(
        (item for item in cache.items() if not item[1].failed and item[0] != best.tobytes()),
        key=lambda item: -item[1].fitness,
    )
    chosen = [(best, cache[best.tobytes()])]
    chosen += [(np.frombuffer(key, dtype=best.dtype).copy(), e) for key, e in ranked[: k - 1]]
    return chosen


def reevaluate(cfg: DictConfig, best: np.ndarray, cache: dict[bytes, Evaluation]) -> FinalCheck:
    """Simulate the top ``cfg.sim.final_top_k`` genomes at ``cfg.sim.final_time_step``."""
    start = time.perf_counter()
    chosen = candidates(best, cache, int(cfg.sim.get("final_top_k", 1)))
    pipeline = EvaluationPipeline(OmegaConf.merge(cfg, {"sim": final_sim_config(cfg.sim)}))
    faithful = [pipeline.evaluate(chromosome) for chromosome, _ in chosen]
    return FinalCheck(
        time_step=float(cfg.sim.final_time_step),
        chromosomes=[chromosome for chromosome, _ in chosen],
        fast=[evaluation for _, evaluation in chosen],
        faithful=faithful,
        wall_seconds=time.perf_counter() - start,
    )
