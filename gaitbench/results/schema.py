"""The names a run is stored under, and a run as read back: one source for trackers (writers),
run stores (readers) and the report.

Artifact and metric names live here rather than in a tracker, so that another tracker writes,
and another store reads, the same run. The columns of ``evaluations.csv`` are derived from
:class:`gaitbench.evaluation.Evaluation`, never listed by hand.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from gaitbench.evaluation import Evaluation

# --- artifacts: file names in a run's output folder and among its tracked artifacts ----------

CONFIG = "config.yaml"
EVALUATIONS = "evaluations.csv"
BEST_CHROMOSOME = "best_chromosome.json"
CHECKPOINT = "checkpoint.pkl"
CONVERGENCE = "convergence.png"
BEST_STEP = "best_step.png"
#: Folders among a run's artifacts: the replay's pictures, crosscheck results, a sweep's report.
REPLAY_DIR = "replay"
CROSSCHECK_DIR = "crosscheck"
REPORT_DIR = "report"

# --- metrics -----------------------------------------------------------------------------------

#: The per-generation curves of Fig. 5 (a subset of ``GenerationSummary.stats``, step =
#: generation).
CURVES = ("max_fitness", "mean_fitness", "min_fitness", "best_fitness")
#: Best so far with step = evaluations spent.
ANYTIME = "best_fitness_by_evaluations"
#: A crosscheck's gaps, other simulator minus own.
CROSSCHECK_GAPS = ("fitness_gap", "distance_gap")
CROSSCHECK_PREFIX = "crosscheck_"


def summary_metrics(result: Any) -> dict[str, float]:
    """The metrics of a finished run (step 0), from its :class:`gaitbench.run.RunResult`."""
    best = result.best_evaluation
    return {
        "final_best_fitness": result.best_fitness,
        "best_distance": best.distance,
        "best_speed": best.speed,
        "best_lateral_drift": best.lateral_drift,
        "best_goal_time": best.goal_time if best.goal_time is not None else float("nan"),
        "evaluations_requested": float(result.evaluations_requested),
        "run_wall_seconds": result.wall_seconds,
        "episode_wall_seconds": result.episode_wall_seconds,
        **(final_metrics(result.final_check) if result.final_check is not None else {}),
    }


#: The final re-evaluation (gaitbench.final): its time step, how many gaits it simulated and
#: the seconds that took, the run's best gait at that step, the best of the re-evaluated gaits
#: there, and the gap faithful minus optimisation fitness of the run's best gait.
FINAL_TIME_STEP = "final_time_step"
FINAL_EPISODES = "final_episodes"
FINAL_WALL_SECONDS = "final_wall_seconds"
FAITHFUL_BEST_FITNESS = "faithful_best_fitness"
FAITHFUL_BEST_DISTANCE = "faithful_best_distance"
FAITHFUL_TOP_FITNESS = "faithful_top_fitness"
FAITHFUL_GAP = "faithful_fitness_gap"


def final_metrics(check: Any) -> dict[str, float]:
    """The metrics of a :class:`gaitbench.final.FinalCheck` (step 0)."""
    best = check.faithful[0]
    return {
        FINAL_TIME_STEP: check.time_step,
        FINAL_EPISODES: float(len(check.faithful)),
        FINAL_WALL_SECONDS: check.wall_seconds,
        FAITHFUL_BEST_FITNESS: best.fitness,
        FAITHFUL_BEST_DISTANCE: best.distance,
        FAITHFUL_TOP_FITNESS: check.best_faithful.fitness,
        FAITHFUL_GAP: best.fitness - check.fast[0].fitness,
    }


def crosscheck_metric(sim: str, quantity: str) -> str:
    """``crosscheck_<sim>_<quantity>``: a best gait's ``quantity`` re-evaluated in ``sim``."""
    return f"{CROSSCHECK_PREFIX}{sim}_{quantity}"


def crosscheck_gap(quantity: str) -> str:
    """``crosscheck_<quantity>``, e.g. ``crosscheck_fitness_gap``."""
    return f"{CROSSCHECK_PREFIX}{quantity}"


def crosschecked_sims(metrics: dict[str, float]) -> list[str]:
    """The simulators a run's best gait was evaluated in by crosscheck, in metric order."""
    suffix = "_fitness"
    return [
        key[len(CROSSCHECK_PREFIX) : -len(suffix)]
        for key in metrics
        if key.startswith(CROSSCHECK_PREFIX) and key.endswith(suffix)
    ]


# --- evaluations.csv ---------------------------------------------------------------------------

#: One row per evaluation: the fields of :class:`Evaluation`, then its ``speed``.
EVALUATION_COLUMNS: tuple[str, ...] = (*(f.name for f in fields(Evaluation)), "speed")
_TYPES = typing.get_type_hints(Evaluation)


def _typed(name: str, kind: type) -> bool:
    hint = _TYPES.get(name, float)  # ``speed`` is a float property
    return hint is kind or kind in typing.get_args(hint)


#: Columns read back as numbers (NaN when empty or None) and as integers (-1 when empty).
FLOAT_COLUMNS = tuple(name for name in EVALUATION_COLUMNS if _typed(name, float))
INT_COLUMNS = tuple(name for name in EVALUATION_COLUMNS if _typed(name, int))


def evaluation_row(evaluation: Evaluation) -> dict:
    """A CSV row of one evaluation, in :data:`EVALUATION_COLUMNS` order."""
    row = evaluation.as_row()
    return {name: row[name] for name in EVALUATION_COLUMNS}


def parse_row(row: dict) -> dict:
    """A CSV row read back: numbers parsed, the other columns left as written."""
    parsed = dict(row)
    for key in FLOAT_COLUMNS:
        text = row.get(key, "")
        parsed[key] = float(text) if text not in ("", "None", None) else math.nan
    for key in INT_COLUMNS:
        parsed[key] = int(row.get(key) or -1)
    return parsed


# --- a run as read back ------------------------------------------------------------------------


@dataclass
class RunRecord:
    """One job run, as a run store reads it back."""

    run_id: str
    optimizer: str
    seed: str
    fitness: str
    sim: str
    pop_size: str
    generations: str
    commit: str
    final: dict[str, float]
    #: Per-generation metric (:data:`CURVES`) -> values, index 0 = generation 1.
    curves: dict[str, np.ndarray]
    #: :data:`ANYTIME` as (evaluations, value) arrays.
    anytime: tuple[np.ndarray, np.ndarray]
    #: Rows of evaluations.csv, parsed by :func:`parse_row`; empty if the artifact is missing.
    evaluations: list[dict]
    start_ms: int
    end_ms: int | None
    #: The run's params (its flattened config) and tags, for what the fields above omit
    #: (``problem.*``, ``budget.*``: gaitbench.analysis.runs).
    params: dict[str, str] = field(default_factory=dict)
    tags: dict[str, str] = field(default_factory=dict)
    #: The run's lineage.parquet (a gaitbench.lineage.LineageTable); None if it logged none.
    lineage: Any = None

    def metric(self, key: str) -> float:
        return float(self.final.get(key, math.nan))


@dataclass
class Sweep:
    """The job runs a report or an export is about, as a run store found them."""

    target: str
    #: Where the store is (shown in the report).
    location: str
    experiment_id: str
    #: The run the report is logged back to (the sweep's parent), or None.
    parent_id: str | None
    runs: list[RunRecord]
    #: (run id, status) of job runs left out because they did not finish.
    skipped: list[tuple[str, str]] = field(default_factory=list)
    #: Wall time of the whole sweep (s): parent start to end, or first child start to last end.
    sweep_seconds: float = math.nan


def span_seconds(start_ms: list[int], end_ms: list[int | None]) -> float:
    """Seconds from the first start to the last end (NaN without an end)."""
    ends = [e for e in end_ms if e]
    return (max(ends) - min(start_ms)) / 1000 if ends and start_ms else math.nan
