"""Runs as benchmark data: each run's problem, target ladder, budget and fitness trace, and the
per-run series (repetitions x generations) Table 3 and the figures are computed on.

Runs carry ``problem.name``, ``problem.targets`` and ``budget.evaluations`` in their logged
config (params). Runs logged before those existed are one problem named after their fitness
plugin, with the default ladder of that fitness and ``pop_size x generations`` as budget.
Works on :class:`gaitbench.results.schema.RunRecord` (duck-typed).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from gaitbench.analysis.runtimes import runtimes
from gaitbench.analysis.stats import step_values
from gaitbench.results import schema
from gaitbench.results.schema import RunRecord

#: Target ladders for runs logged without ``problem.targets``, by fitness plugin prefix:
#: Eq. 3 fitness (~1 at the 170 cm goal) and forward speed in m/s.
DEFAULT_TARGETS: dict[str, tuple[float, ...]] = {
    "salehi2018": (0.2, 0.4, 0.6, 0.8, 0.95),
    "speed": (0.05, 0.10, 0.15, 0.20),
}


#: The problem Table 3, Fig. 5 and Fig. 6 are drawn for (the paper's protocol).
PAPER_PROBLEM = "paper"


def problem_name(record: Any) -> str:
    """``problem.name``, else the ``problem`` tag, else (older runs) the fitness plugin."""
    return str(record.params.get("problem.name") or record.tags.get("problem") or record.fitness)


def default_targets(fitness: str) -> tuple[float, ...]:
    """The ladder of a fitness plugin; empty (no fixed-target view) for one not listed."""
    for prefix, ladder in DEFAULT_TARGETS.items():
        if fitness.startswith(prefix):
            return ladder
    return ()


def _int(text: Any) -> int | None:
    try:
        return int(float(text))
    except (TypeError, ValueError):
        return None


def _ladder(text: str | None) -> tuple[float, ...] | None:
    """``problem.targets`` as logged: the str of a list of floats."""
    if not text:
        return None
    try:
        values = ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return None
    if not isinstance(values, list | tuple):
        return None
    return tuple(sorted(float(v) for v in values))


@dataclass
class ProblemRun:
    """One run on one problem instance (its seed) with everything the statistics need."""

    run_id: str
    optimizer: str
    problem: str
    seed: str
    targets: tuple[float, ...]
    #: Evaluations the run was allowed (``budget.evaluations``).
    budget: int
    #: Fitness of every requested evaluation in order (chromosome_id 0..), cut to the budget;
    #: empty if the run has no evaluations.csv.
    fitness: np.ndarray
    #: Evaluations the run spent: fewer than the budget if it stopped at a fixed target.
    spent: int
    #: The value the report ranks by (:func:`gaitbench.analysis.ranking.ranking_key`).
    final_best: float
    #: The run-step value as optimised (``fitness/final_best``), shown beside it.
    as_optimised: float = math.nan
    #: Evaluations of generation 1, which every optimiser of a seed shares.
    first_generation: int = 0

    def runtimes(self, targets: Sequence[float] | None = None) -> np.ndarray:
        """Runtime per target (∞ if not reached); ``targets`` defaults to the run's own ladder."""
        return runtimes(self.fitness, self.targets if targets is None else targets, self.spent)

    def best_so_far(self) -> np.ndarray:
        return np.maximum.accumulate(np.where(np.isnan(self.fitness), -np.inf, self.fitness))


def problem_run(record: Any, key: str = schema.FINAL_BEST, label: str | None = None) -> ProblemRun:
    """A :class:`RunRecord` read as a run on a problem (the data contract, or its defaults),
    ranked by ``key`` and named ``label`` (its protocol's name; default its problem)."""
    params = record.params
    targets = _ladder(params.get("problem.targets")) or default_targets(record.fitness)
    rows = sorted(record.evaluations, key=lambda row: row["chromosome_id"])
    pop, generations = _int(record.pop_size), _int(record.generations)
    budget = _int(params.get("budget.evaluations"))
    if budget is None:
        budget = pop * generations if pop and generations else len(rows)
    fitness = np.array([row["fitness"] for row in rows], dtype=float)[:budget]
    requested = record.metric(schema.EVALUATIONS_REQUESTED)
    spent = int(min(requested, budget)) if math.isfinite(requested) else fitness.size
    optimised = record.metric(schema.FINAL_BEST)
    if not math.isfinite(optimised) and fitness.size:
        optimised = float(np.nanmax(fitness))
    final = optimised if key == schema.FINAL_BEST else record.metric(key)
    return ProblemRun(
        run_id=record.run_id,
        optimizer=record.optimizer,
        problem=label or problem_name(record),
        seed=str(record.seed),
        targets=targets,
        budget=int(budget),
        fitness=fitness,
        spent=spent,
        final_best=float(final),
        as_optimised=float(optimised),
        first_generation=sum(row["generation"] == 1 for row in rows),
    )


def by_problem(runs: Sequence[ProblemRun]) -> dict[str, dict[str, list[ProblemRun]]]:
    """problem -> optimiser -> runs (sorted by seed): the paper problem first, then the others
    by name; optimisers in first-seen order of the (already grouped) input."""
    grouped: dict[str, dict[str, list[ProblemRun]]] = {}
    for run in sorted(runs, key=lambda r: (not r.problem.startswith(PAPER_PROBLEM), r.problem)):
        grouped.setdefault(run.problem, {}).setdefault(run.optimizer, []).append(run)
    for optimizers in grouped.values():
        for records in optimizers.values():
            records.sort(key=lambda r: (_int(r.seed) is None, _int(r.seed) or 0, r.seed))
    return grouped


def paired_table(
    optimizers: dict[str, list[ProblemRun]], value: str = "final_best"
) -> tuple[list[str], dict[str, np.ndarray]]:
    """Seeds every optimiser ran (the complete blocks) and, per optimiser, its ``value`` (the
    ranked value, or ``as_optimised``) on them in seed order. Seeds some optimiser lacks are
    left out."""
    common = set.intersection(*(set(r.seed for r in rs) for rs in optimizers.values()))
    seeds = sorted(common, key=lambda s: (_int(s) is None, _int(s) or 0, s))
    table = {}
    for name, records in optimizers.items():
        final = {r.seed: getattr(r, value) for r in records}
        table[name] = np.array([final[s] for s in seeds], dtype=float)
    return seeds, table


# --- per-run series: the matrices Table 3 and the figures are computed on --------------------


def metric_matrix(records: Sequence[RunRecord], key: str) -> np.ndarray:
    """Repetitions x generations, cut to the shortest repetition so every column is complete."""
    curves = [r.curves.get(key, np.zeros(0)) for r in records]
    length = min((c.size for c in curves), default=0)
    return np.array([c[:length] for c in curves]).reshape(len(curves), length)


def anytime_matrix(records: Sequence[RunRecord]) -> tuple[np.ndarray, np.ndarray]:
    """Best so far on the union of the repetitions' evaluation counts (step-wise held)."""
    grid = np.unique(np.concatenate([r.anytime[0] for r in records] or [np.zeros(0)]))
    return grid, np.array([step_values(*r.anytime, grid) for r in records])


def generation_fitness(records: Sequence[RunRecord], last: bool) -> np.ndarray:
    """Fitness of every chromosome evaluated in generation 1 (or each run's last), pooled."""
    pooled = []
    for record in records:
        if not record.evaluations:
            continue
        generations = [row["generation"] for row in record.evaluations]
        wanted = max(generations) if last else 1
        pooled += [row["fitness"] for row in record.evaluations if row["generation"] == wanted]
    return np.array(pooled, dtype=float)
