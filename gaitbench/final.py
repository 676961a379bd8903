"""The true value of a run's result: its recommended gaits scored again in held-out worlds at a
converged time step, the first step of the run's end stage (:mod:`gaitbench.finish`).

One deterministic episode of an optimised gait is chaotic in the time step: the optimiser
selects gaits whose luck at the run's step a finer step does not share (docs/simulator.md,
"The true value"). So a result is judged by an expectation: with ``sim.final_time_step`` set,
the run's best gait and the next best, up to ``sim.final_top_k`` distinct genomes, are each
simulated in the same M held-out worlds (``final.*``, :func:`gaitbench.world.held_out_worlds`)
at that step, in the run's own process, by the same gait model, simulator plugin and fitness;
their mean fitness and survival share are the true value. The run-step fitness stays beside
it as the value "as optimised".
"""

from __future__ import annotations

import time
from collections.abc import Iterable

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gaitbench.evaluation import EvaluationPipeline, combine
from gaitbench.records import Evaluation, FinalCheck
from gaitbench.simulation import final_sim_config
from gaitbench.world import held_out_worlds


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


def true_values(
    cfg: DictConfig, best: np.ndarray, scored: Iterable[tuple[np.ndarray, Evaluation]]
) -> FinalCheck:
    """The top ``cfg.sim.final_top_k`` genomes, each over the run's held-out worlds at
    ``cfg.sim.final_time_step``: the mean fitness of their episodes (whatever the run's own
    aggregate: the true value is an expectation) and the share that stayed up."""
    chosen = candidates(best, scored, int(cfg.sim.get("final_top_k", 1)))
    return score(cfg, [chromosome for chromosome, _ in chosen], [e for _, e in chosen])


def score(cfg: DictConfig, chromosomes: list[np.ndarray], fast: list[Evaluation]) -> FinalCheck:
    """The true value of each of ``chromosomes`` (``fast``: their evaluations as optimised,
    in the same order) under ``cfg``: what a run does at its end, and what ``gaitbench
    rescore`` does for an archived run's best gait."""
    start = time.perf_counter()
    pipeline = EvaluationPipeline(OmegaConf.merge(cfg, {"sim": final_sim_config(cfg.sim)}))
    worlds = held_out_worlds(cfg)
    scores = [
        combine([pipeline.evaluate(chromosome, world) for world in worlds], "mean", 1.0)
        for chromosome in chromosomes
    ]
    return FinalCheck(
        time_step=float(cfg.sim.final_time_step),
        worlds=len(worlds),
        chromosomes=list(chromosomes),
        fast=list(fast),
        true=scores,
        wall_seconds=time.perf_counter() - start,
        episodes=len(chromosomes) * len(worlds),
    )
