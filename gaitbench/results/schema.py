"""The names a run is stored under, and a run as read back: one source for trackers (writers),
run stores (readers) and the report.

Artifact and metric names live here rather than in a tracker, so that another tracker writes,
and another store reads, the same run. The columns of ``evaluations.csv`` are derived from
:class:`gaitbench.evaluation.Evaluation`, never listed by hand.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from gaitbench import versions
from gaitbench.records import Evaluation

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
ROBUSTNESS_DIR = "robustness"

# --- metrics -----------------------------------------------------------------------------------
#
# Grouped by prefix, so that MLflow shows one section per group: ``fitness/`` (the result),
# ``population/`` (each generation's spread), ``budget/`` (what was spent), ``time/`` (wall
# clock) and ``gait/`` (the best gait's walk). Per-generation metrics have step = generation.

BEST = "fitness/best"
FINAL_BEST = "fitness/final_best"
MAX = "population/max_fitness"
MEAN = "population/mean_fitness"
MIN = "population/min_fitness"
DISTANCE = "gait/distance"
SPEED = "gait/speed"
LATERAL_DRIFT = "gait/lateral_drift"
#: Logged only when the best gait reached the goal; ``gait/reached_goal`` is 1 or 0 always.
GOAL_TIME = "gait/goal_time"
REACHED_GOAL = "gait/reached_goal"
#: Share of its evaluation's worlds in which the best gait stayed up (docs/worlds.md).
WORLDS_SURVIVED = "gait/worlds_survived"
EVALUATIONS_REQUESTED = "budget/evaluations_requested"
#: Evaluations spent until a walk first reached the goal (logged only when one did).
EVALUATIONS_TO_GOAL = "budget/evaluations_to_goal"
EPISODES_SIMULATED = "budget/episodes_simulated"
RUN_SECONDS = "time/run_seconds"
EPISODE_SECONDS = "time/episode_seconds"

#: The per-generation curves of Fig. 5 (step = generation).
CURVES = (MAX, MEAN, MIN, BEST)
#: Best so far with step = evaluations spent.
ANYTIME = "fitness/best_by_evaluations"

#: The names runs were logged under before the groups (the stores of docs/results/), read as
#: the new ones; they are also the keys of ``GenerationSummary.stats``, which the tracker logs
#: under :func:`metric_name`.
ALIASES = {
    "best_fitness": BEST,
    "max_fitness": MAX,
    "mean_fitness": MEAN,
    "min_fitness": MIN,
    "evaluations": "budget/evaluations",
    "episodes_simulated": EPISODES_SIMULATED,
    "failures": "budget/failures",
    "wall_seconds": "time/wall_seconds",
    "distinct_share": "population/distinct_share",
    "worlds_survived": "population/worlds_survived",
    "best_fitness_by_evaluations": ANYTIME,
    "final_best_fitness": FINAL_BEST,
    "best_distance": DISTANCE,
    "best_speed": SPEED,
    "best_lateral_drift": LATERAL_DRIFT,
    "best_goal_time": GOAL_TIME,
    "evaluations_requested": EVALUATIONS_REQUESTED,
    "run_wall_seconds": RUN_SECONDS,
    "episode_wall_seconds": EPISODE_SECONDS,
}
#: Summary metrics of a sweep's parent run: ``summary/<optimiser>/<statistic>``.
SUMMARY_PREFIX = "summary"
#: A crosscheck's gaps, other simulator minus own.
CROSSCHECK_GAPS = ("fitness_gap", "distance_gap")
CROSSCHECK_PREFIX = "crosscheck_"


def metric_name(key: str) -> str:
    """The stored name of a metric: an old name (or a ``GenerationSummary.stats`` key) as its
    grouped name; any other name unchanged."""
    return ALIASES.get(key, key)


def stored_names(name: str) -> tuple[str, ...]:
    """The names a metric may be stored under, newest first (for metric histories)."""
    return (name, *(old for old, new in ALIASES.items() if new == name))


def canonical(metrics: dict[str, float]) -> dict[str, float]:
    """A run's metrics under the current names; where a run has both, the current name wins."""
    out = {metric_name(key): value for key, value in metrics.items() if key in ALIASES}
    out.update({key: value for key, value in metrics.items() if key not in ALIASES})
    return out


def summary_metric(optimizer: str, statistic: str) -> str:
    """``summary/<optimiser>/<statistic>``, e.g. ``summary/ga4/final_best_fitness_mean``."""
    return f"{SUMMARY_PREFIX}/{optimizer}/{statistic}"


def summary_metrics(result: Any) -> dict[str, float]:
    """The metrics of a finished run (step 0), from its :class:`gaitbench.run.RunResult` and
    what its end stage measured (``result.finish``): finite numbers only (a goal never reached
    is ``gait/reached_goal`` = 0, not a NaN time)."""
    best = result.best_evaluation
    metrics = {
        FINAL_BEST: result.best_fitness,
        DISTANCE: best.distance,
        SPEED: best.speed,
        LATERAL_DRIFT: best.lateral_drift,
        REACHED_GOAL: float(best.goal_time is not None),
        EVALUATIONS_REQUESTED: float(result.evaluations_requested),
        WORLDS_SURVIVED: best.worlds_survived,
        RUN_SECONDS: result.wall_seconds,
        EPISODE_SECONDS: result.episode_wall_seconds,
        **result.finish.metrics,
    }
    if best.goal_time is not None:
        metrics[GOAL_TIME] = best.goal_time
    metrics[EVALUATIONS_TO_GOAL] = first_goal_evaluation(
        [evaluation_row(e) for e in result.evaluations]
    )
    return {key: float(value) for key, value in metrics.items() if math.isfinite(value)}


#: The final re-evaluation of runs logged before the true value replaced it: the best gaits
#: at ``sim.final_time_step`` in the run's own worlds. No run writes them now; they stay so
#: that old stores read: its step, gaits simulated and their seconds, the best gait there, the
#: best of the re-evaluated gaits, and the gap faithful minus optimisation fitness.
FINAL_TIME_STEP = "final/time_step"
FINAL_EPISODES = "final/episodes"
FINAL_WALL_SECONDS = "final/wall_seconds"
FAITHFUL_BEST_FITNESS = "final/best_fitness"
FAITHFUL_BEST_DISTANCE = "final/best_distance"
FAITHFUL_TOP_FITNESS = "final/top_fitness"
FAITHFUL_GAP = "final/fitness_gap"


#: The true value of a run's result, what the verdict ranks by: the final recommendation (the
#: run's best gait as optimised) scored again as the mean fitness and the survival share over
#: held-out worlds with small perturbations, at a step where that mean has converged; its
#: worlds, their count, the step and the episodes it took. ``fitness/final_best`` stays beside
#: it as the value "as optimised".
TRUE_FITNESS = "true/fitness"
TRUE_SURVIVAL = "true/survival"
TRUE_TIME_STEP = "true/time_step"
TRUE_WORLDS = "true/worlds"
TRUE_EPISODES = "true/episodes"
TRUE_WALL_SECONDS = "true/wall_seconds"


def true_metrics(check: Any) -> dict[str, float]:
    """The metrics of a :class:`gaitbench.records.FinalCheck` (step 0): the run's best gait's."""
    best = check.true[0]
    return {
        TRUE_FITNESS: best.fitness,
        TRUE_SURVIVAL: best.worlds_survived,
        TRUE_TIME_STEP: check.time_step,
        TRUE_WORLDS: float(check.worlds),
        TRUE_EPISODES: float(check.episodes),
        TRUE_WALL_SECONDS: check.wall_seconds,
    }


def first_goal_evaluation(rows: Sequence[dict]) -> float:
    """Evaluations spent (cached ones included: they use budget) until a walk first reached
    the goal, from rows of evaluations.csv; infinity if none did."""
    for row in sorted(rows, key=lambda r: r["chromosome_id"]):
        if row["termination"] == "goal":
            return float(row["chromosome_id"] + 1)
    return math.inf


# --- params ------------------------------------------------------------------------------------

#: The params a job run logs (its whole config is its ``config.yaml``): what a person compares
#: across runs and what a run store reads back (``optimizer.pop_size``, ``problem.*``,
#: ``budget.*``, ``seed``). Every ``optimizer.*`` key up to two levels deep comes too.
RUN_PARAMS = (
    "seed",
    "problem.name",
    "problem.targets",
    "budget.evaluations",
    "budget.target",
    "fitness.plugin",
    "sim.plugin",
    "sim.time_step",
    "sim.max_seconds",
    "sim.final_time_step",
    "world.samples",
    "world.aggregate",
    "gait.plugin",
    "gait.parameterisation",
    "gait.init.kind",
    "gait.init.sigma",
)
OPTIMIZER_PARAMS = "optimizer."
#: At most this many params per job run (tests/test_mlflow_ui.py holds runs to it).
MAX_PARAMS = 30


def run_params(flat: dict[str, str]) -> dict[str, str]:
    """The params of a job run from its flattened config: :data:`RUN_PARAMS`, then the
    optimiser's choices and numbers (its operators' own sub-keys left to config.yaml), unset
    (``None``) values left out, at most :data:`MAX_PARAMS`."""
    chosen = [key for key in RUN_PARAMS if key in flat]
    chosen += [key for key in flat if key.startswith(OPTIMIZER_PARAMS) and key.count(".") <= 2]
    kept = [key for key in chosen if flat[key] != "None"]
    return {key: flat[key] for key in kept[:MAX_PARAMS]}


#: ``robustness_survival_<gait>``: share of a robustness map's episodes ``gait`` survived.
ROBUSTNESS_PREFIX = "robustness_survival_"


def robustness_metric(gait: str) -> str:
    """The metric of :data:`ROBUSTNESS_PREFIX` for ``gait``."""
    return f"{ROBUSTNESS_PREFIX}{gait}"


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
        """A final metric by its name (an old name is read as its current one)."""
        return float(self.final.get(metric_name(key), math.nan))

    @property
    def versions(self) -> dict[str, str]:
        """What the run recorded of its versions (gaitbench.versions); empty before they were."""
        return versions.from_tags(self.tags)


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
    #: The experiment's name (the report's title), when the store has one.
    experiment: str = ""
    #: Of a report over several sweeps: their parent runs, which it is logged back to.
    parents: list[str] = field(default_factory=list)


def span_seconds(start_ms: list[int], end_ms: list[int | None]) -> float:
    """Seconds from the first start to the last end (NaN without an end)."""
    ends = [e for e in end_ms if e]
    return (max(ends) - min(start_ms)) / 1000 if ends and start_ms else math.nan
