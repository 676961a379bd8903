"""Fitness functions: the paper's Eq. 3, as printed and forward-signed, and a speed variant.

Eq. 3 sums, over every two-step interval i, the progress
(sqrt(dx_i^2 + dy_i^2) - |dy_i|) / (x_destination - x_offset).
How an interval cut short counts: when the episode ends at the goal or at the
time limit, the partial last interval counts (the robot really got there); when
it ends in a fall, the partial interval does not (the paper adds the term
"after each two steps", and a robot falling mid-cycle never finished it).
See docs/fitness.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from omegaconf import DictConfig

from gaitbench import api
from gaitbench.checks import ranged
from gaitbench.hookspecs import hookimpl
from gaitbench.records import Episode


@dataclass
class FitnessConfig(api.FitnessConfig):
    """Which fitness function, and the distance that normalises Eq. 3."""

    plugin: str = "salehi2018_forward"
    #: x_destination - x_offset in Eq. 3 (m): from the penalty mark to the field's centre.
    normaliser: float = ranged(1.70, gt=0)


def _counted_steps(episode: Episode) -> np.ndarray:
    """(dx, dy) of the intervals that count, by the rule in the module docstring."""
    xy = episode.interval_xy
    if xy.shape[0] < 2:
        return np.zeros((0, 2))
    steps = np.diff(xy, axis=0)
    if episode.termination == "fell":
        steps = steps[: episode.complete_intervals()]
    return steps


def eq3_terms(episode: Episode, forward_signed: bool) -> np.ndarray:
    """The per-interval progress terms of Eq. 3, before normalisation."""
    steps = _counted_steps(episode)
    dx, dy = steps[:, 0], steps[:, 1]
    length = np.hypot(dx, dy)
    if forward_signed:
        length = np.sign(dx) * length
    return length - np.abs(dy)


def salehi2018_printed(episode: Episode, cfg: DictConfig) -> float:
    """Eq. 3 exactly as printed: it scores backward walking as well as forward."""
    return float(eq3_terms(episode, forward_signed=False).sum() / cfg.normaliser)


def salehi2018_forward(episode: Episode, cfg: DictConfig) -> float:
    """Eq. 3 with each interval's progress signed by dx, so that only forward walking scores."""
    return float(eq3_terms(episode, forward_signed=True).sum() / cfg.normaliser)


def speed(episode: Episode, cfg: DictConfig) -> float:
    """Forward-signed Eq. 3 over a whole episode with no goal stop, plus 1 for not falling.

    Used with a far goal (``experiment=speed``) so the episode runs its full time:
    progress then grows with speed instead of saturating at 1.70 m; the per-interval
    lateral term makes a straight walk beat an equally fast drifting one; and the
    survival term makes any walker that stays up beat a faster gait that falls.
    """
    survived = 0.0 if episode.termination in ("fell", "failed") else 1.0
    return salehi2018_forward(episode, cfg) + survived


FITNESS_FUNCTIONS = {
    "salehi2018_forward": salehi2018_forward,
    "salehi2018_printed": salehi2018_printed,
    "speed": speed,
}


@hookimpl
def gaitbench_register_fitness_functions(register) -> None:
    for name, function in FITNESS_FUNCTIONS.items():
        register(name, function)


@hookimpl
def gaitbench_register_configs(register) -> None:
    register("fitness", "fitness_schema", FitnessConfig)
