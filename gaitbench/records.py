"""The records the dataflow passes along: what an episode produced (:class:`Episode`), what an
evaluation made of it (:class:`Evaluation`), what lifecycle hooks see of a run
(:class:`RunInfo`, :class:`GenerationSummary`, :class:`RunResult`), the true value
(:class:`FinalCheck`) and what the end stage produced (:class:`Finish`).

A leaf: plain data on numpy, importing nothing of gaitbench (an import-linter contract), so
that simulators, trackers, stores and the hook specifications share them without cycles.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

#: Terminations that count as surviving a world (the robot stayed up).
SURVIVED = ("goal", "timeout")


@dataclass
class Episode:
    """The record of one episode, from reset to termination.

    ``interval_xy`` holds the base x/y at the start and after every two steps
    (one gait cycle), which is what the paper's Eq. 3 sums over; the last row is
    the position where the episode ended if it ended mid-interval.
    ``base_path`` is (t, x, y, z) at a coarse rate for plots and drift.
    ``termination`` is one of ``goal``, ``timeout``, ``fell``, ``failed``.
    """

    interval_xy: np.ndarray
    interval_times: np.ndarray
    base_path: np.ndarray
    termination: str
    sim_seconds: float
    wall_seconds: float
    fall_time: float | None = None
    goal_time: float | None = None
    tracking_rms: float = float("nan")
    failure: str | None = None
    #: One gait cycle (two steps): the spacing of complete rows in ``interval_xy``; the
    #: trajectory's, which the pipeline sets on every episode (NaN until then).
    cycle_seconds: float = math.nan
    extra: dict = field(default_factory=dict)

    @property
    def fell(self) -> bool:
        return self.termination == "fell"

    def complete_intervals(self) -> int:
        """How many rows after the first in ``interval_xy`` end a whole gait cycle."""
        if self.interval_times.size < 2:
            return 0
        boundaries = np.round(self.interval_times[1:] / self.cycle_seconds, 6)
        return int(np.sum(boundaries == np.round(boundaries)))

    @property
    def distance(self) -> float:
        """Forward distance (m) from the start to the last recorded base position."""
        if self.base_path.size == 0:
            return 0.0
        return float(self.base_path[-1, 1] - self.base_path[0, 1])

    @property
    def lateral_drift(self) -> float:
        """Signed sideways displacement (m) from the start to the end."""
        if self.base_path.size == 0:
            return 0.0
        return float(self.base_path[-1, 2] - self.base_path[0, 2])

    @classmethod
    def not_simulated(cls, reason: str, wall_seconds: float = 0.0) -> Episode:
        """An episode that could not be simulated (bad genes, solver error)."""
        empty = np.zeros((0, 2))
        return cls(
            interval_xy=empty,
            interval_times=np.zeros(0),
            base_path=np.zeros((0, 4)),
            termination="failed",
            sim_seconds=0.0,
            wall_seconds=wall_seconds,
            failure=reason,
        )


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

    @classmethod
    def of(cls, episode: Episode, fitness: float) -> Evaluation:
        """The evaluation of one episode: every field the two share, by name, and the fitness."""
        shared = {f.name: getattr(episode, f.name) for f in fields(cls) if hasattr(episode, f.name)}
        return cls(
            fitness=fitness,
            worlds_survived=float(episode.termination in SURVIVED),
            **{k: v for k, v in shared.items() if k != "fitness"},
        )

    def as_row(self) -> dict:
        row = asdict(self)
        row["speed"] = self.speed
        return row


@dataclass
class FinalCheck:
    """The true values of a run's recommended gaits (gaitbench.final), its best gait first."""

    time_step: float
    #: M: the held-out worlds every gait was scored in.
    worlds: int
    chromosomes: list[np.ndarray]
    #: Each gait's evaluation during the run ("as optimised") and its true value: the mean
    #: over the M held-out worlds at ``time_step`` (``worlds_survived``: the survival share).
    fast: list[Evaluation]
    true: list[Evaluation]
    wall_seconds: float
    #: Episodes simulated for it: one per gait and world.
    episodes: int

    @property
    def best_true(self) -> Evaluation:
        """The best true value among the scored gaits."""
        return max(self.true, key=lambda e: e.fitness)


@dataclass
class Finish:
    """What a finished run's end stage produced (gaitbench.finish), all that trackers send of it
    beside the run's own summary."""

    #: Metric name -> value, logged at step 0 with the run's summary (the true value's, the
    #: robustness map's survival shares).
    metrics: dict[str, float] = field(default_factory=dict)
    #: Files written: path -> folder among the run's artifacts ("" for the top level).
    files: dict[Path, str] = field(default_factory=dict)
    #: The true values of the recommended gaits; None when that step is off.
    true_value: FinalCheck | None = None
    #: Step name -> why it failed, one line, for the steps whose failure leaves the run FINISHED.
    failed: dict[str, str] = field(default_factory=dict)


@dataclass
class RunInfo:
    """What lifecycle hooks see of a run. ``state`` is for trackers to keep their handles."""

    #: The run's DictConfig and its gaitbench.genome.GeneLayout.
    cfg: Any
    layout: Any
    seed: int
    output_dir: Path
    gait: Any
    resumed: bool = False
    state: dict = field(default_factory=dict)
    #: The evaluations made before this start: a resumed run's checkpoint holds them.
    evaluations: list[Evaluation] = field(default_factory=list)
    #: Files the run wrote for trackers to send: path -> folder among the run's artifacts
    #: ("" for the top level); filled by :class:`gaitbench.results.artifacts.RunFiles`.
    files: dict[Path, str] = field(default_factory=dict)
    #: What the tracker calls this run, as label -> value lines of the terminal summary.
    tracked_as: dict[str, str] = field(default_factory=dict)
    #: What its numbers depend on: Python, gaitbench's commit, engines, libraries
    #: (gaitbench.versions.of_run); trackers record them with the run.
    versions: dict[str, str] = field(default_factory=dict)


@dataclass
class GenerationSummary:
    """One generation: its population's fitness and the run's counters after it."""

    generation: int
    fitness: np.ndarray
    best_fitness: float
    best_chromosome: np.ndarray
    best_evaluation: Evaluation
    evaluations_requested: int
    episodes_simulated: int
    wall_seconds: float
    episode_wall_seconds: float
    distinct_share: float
    failures: int
    #: Share of the generation's (evaluation, world) episodes in which the robot stayed up.
    worlds_survived: float = float("nan")

    @property
    def stats(self) -> dict[str, float]:
        """The per-generation metrics trackers log (Fig. 5's four curves and counters)."""
        return {
            "best_fitness": self.best_fitness,
            "max_fitness": float(self.fitness.max()),
            "mean_fitness": float(self.fitness.mean()),
            "min_fitness": float(self.fitness.min()),
            "evaluations": float(self.evaluations_requested),
            "episodes_simulated": float(self.episodes_simulated),
            "wall_seconds": self.wall_seconds,
            "distinct_share": self.distinct_share,
            "failures": float(self.failures),
            "worlds_survived": self.worlds_survived,
        }


@dataclass
class RunResult:
    """What a finished run found."""

    best_fitness: float
    best_chromosome: np.ndarray
    best_evaluation: Evaluation
    generations: list[GenerationSummary]
    evaluations: list[Evaluation]
    evaluations_requested: int
    episodes_simulated: int
    wall_seconds: float
    episode_wall_seconds: float
    output_dir: Path
    #: What the end stage produced after the last generation (gaitbench.finish).
    finish: Finish = field(default_factory=Finish)
