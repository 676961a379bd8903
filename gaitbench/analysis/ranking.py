"""The one value a report ranks by, and the protocol a run was made under.

Every ranking of a report (its verdict, every table's order and bold, Fig. 6, the paired and
rank tests, a sweep's ``summary/*`` metrics and winner) reads :func:`ranked_value` under the one
key :func:`ranking_key` chooses, so no two screens can rank differently. Every table groups by
:class:`Protocol`, the whole of what makes two runs comparable, so a sweep over two gait models
is never read as two repetitions of one optimiser.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from gaitbench.results import schema

#: The values a run can be ranked by, most faithful first: the true value (mean over held-out
#: perturbed worlds), the final re-evaluation at a faithful step, the value as optimised.
RANKING_KEYS = (schema.TRUE_FITNESS, schema.FAITHFUL_BEST_FITNESS, schema.FINAL_BEST)
#: What each ranking key is, for the report's one line.
RANKING_NAMES = {
    schema.TRUE_FITNESS: "the true value",
    schema.FAITHFUL_BEST_FITNESS: "the final re-evaluation's faithful value",
    schema.FINAL_BEST: "the run-step value as optimised",
}
#: The same, as the noun of a sentence's "mean ...".
RANKING_NOUNS = {
    schema.TRUE_FITNESS: "true fitness",
    schema.FAITHFUL_BEST_FITNESS: "faithful best fitness",
    schema.FINAL_BEST: "final best fitness",
}
AS_OPTIMISED = schema.FINAL_BEST


def ranking_key(records: Sequence[Any]) -> str:
    """The most faithful of :data:`RANKING_KEYS` that every run has (a ranking by a value
    only some runs have would compare unlike numbers)."""
    for key in RANKING_KEYS:
        if records and all(math.isfinite(r.metric(key)) for r in records):
            return key
    return AS_OPTIMISED


def ranked_value(record: Any, key: str) -> float:
    """A run's value under ``key`` (NaN when it has none)."""
    return record.metric(key)


def ranking_line(records: Sequence[Any], key: str) -> str:
    """The report's one line on what it ranks by, with how many runs have the better values."""
    name = f"{RANKING_NAMES[key]} (`{key}`)"
    missing = [
        f"{sum(math.isfinite(r.metric(k)) for r in records)} of {len(records)} runs have `{k}`"
        for k in RANKING_KEYS[: RANKING_KEYS.index(key)]
        if any(math.isfinite(r.metric(k)) for r in records)
    ]
    line = f"Every ranking in this report is by {name}"
    if key != AS_OPTIMISED:
        line += f", with the value as optimised (`{AS_OPTIMISED}`) beside it"
    if missing:
        line += f"; {'; '.join(missing)}, too few to rank by"
    return line + "."


def order(means: dict[str, float]) -> list[str]:
    """Names by mean, highest first (NaN last), ties in the input order."""
    return sorted(means, key=lambda n: -means[n] if math.isfinite(means[n]) else math.inf)


@dataclass
class RankingChange:
    """How a ranking by the chosen value differs from the ranking as optimised."""

    groups: int
    reordered: int
    pairs: int
    swapped: int
    leaders_changed: int

    def sentence(self, key: str) -> str:
        if key == AS_OPTIMISED:
            return ""
        return (
            f"Ranked by `{key}` instead of as optimised (`{AS_OPTIMISED}`), the order of the "
            f"means changes on {self.reordered} of {self.groups} protocols ({self.swapped} of "
            f"{self.pairs} pairs of optimisers swap) and the leader on {self.leaders_changed}."
        )


def ranking_change(groups: Sequence[dict[str, Sequence[Any]]], key: str) -> RankingChange:
    """Over protocols (each optimiser -> its runs): how many orders, pairs and leaders differ
    between the means by ``key`` and by :data:`AS_OPTIMISED`."""
    reordered = pairs = swapped = leaders = 0
    for optimizers in groups:
        ranked = {n: _mean(rs, key) for n, rs in optimizers.items()}
        fast = {n: _mean(rs, AS_OPTIMISED) for n, rs in optimizers.items()}
        names = list(optimizers)
        reordered += order(ranked) != order(fast)
        leaders += bool(names) and order(ranked)[0] != order(fast)[0]
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                pairs += 1
                swapped += np.sign(ranked[a] - ranked[b]) != np.sign(fast[a] - fast[b])
    return RankingChange(len(groups), reordered, pairs, int(swapped), leaders)


def _mean(records: Sequence[Any], key: str) -> float:
    values = np.array([r.metric(key) for r in records], dtype=float)
    values = values[np.isfinite(values)]
    return float(values.mean()) if values.size else math.nan


# --- protocols ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Protocol:
    """What two runs must share to be compared: problem, gait model, simulator and its step,
    fitness, budget and world (read from the run's params, ``schema.RUN_PARAMS``; an
    unrecorded part is empty)."""

    problem: str
    gait: str
    sim: str
    time_step: str
    fitness: str
    budget: str
    world: str

    def describe(self) -> str:
        """The protocol in words, its unrecorded parts left out."""
        step = f" at {_ms(self.time_step)}" if self.time_step else ""
        parts = [
            f"problem `{self.problem}`",
            f"gait model `{self.gait}`" if self.gait else "",
            f"simulator `{self.sim}`{step}" if self.sim else "",
            f"fitness `{self.fitness}`" if self.fitness else "",
            f"budget {self.budget} evaluations" if self.budget else "",
            f"world {self.world}" if self.world else "",
        ]
        return ", ".join(p for p in parts if p)


def _ms(seconds: str) -> str:
    try:
        return f"{float(seconds) * 1000:g} ms"
    except ValueError:
        return seconds


def protocol(record: Any) -> Protocol:
    """The protocol of one run."""
    from gaitbench.analysis.runs import problem_name

    params = record.params
    gait = params.get("gait.plugin", "")
    if params.get("gait.parameterisation"):
        gait += f" ({params['gait.parameterisation']})"
    budget = params.get("budget.evaluations", "")
    if not budget and record.pop_size.isdigit() and record.generations.isdigit():
        budget = str(int(record.pop_size) * int(record.generations))
    world = " ".join(
        f"{key.split('.')[1]} {params[key]}"
        for key in ("world.samples", "world.aggregate")
        if params.get(key)
    )
    return Protocol(
        problem=problem_name(record),
        gait=gait,
        sim=params.get("sim.plugin") or record.sim,
        time_step=params.get("sim.time_step", ""),
        fitness=params.get("fitness.plugin") or record.fitness,
        budget=budget,
        world=world,
    )


def labels(protocols: Sequence[Protocol]) -> dict[Protocol, str]:
    """A short name per protocol: its problem, and the parts in which it differs from another
    protocol of the same problem in brackets (``paper [gait model cpg]``)."""
    out = {}
    for p in dict.fromkeys(protocols):
        same = [q for q in dict.fromkeys(protocols) if q.problem == p.problem and q != p]
        differing = [
            f.name
            for f in fields(Protocol)
            if any(getattr(q, f.name) != getattr(p, f.name) for q in same)
        ]
        shown = ", ".join(f"{_FIELD_NAMES[name]} {getattr(p, name) or '?'}" for name in differing)
        out[p] = f"{p.problem} [{shown}]" if shown else p.problem
    return out


_FIELD_NAMES = {
    "problem": "problem",
    "gait": "gait model",
    "sim": "simulator",
    "time_step": "step",
    "fitness": "fitness",
    "budget": "budget",
    "world": "world",
}


def split(records: Sequence[Any]) -> dict[Protocol, list[Any]]:
    """Runs by protocol, in first-seen order."""
    out: dict[Protocol, list[Any]] = {}
    for record in records:
        out.setdefault(protocol(record), []).append(record)
    return out
