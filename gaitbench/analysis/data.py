"""What the report reads: :class:`ReportData`, a sweep as a run store gives it back
(``gaitbench.results.schema.Sweep``), with its runs grouped by optimiser and split by protocol.

Every part of the report reads it (the module map is in docs/architecture.md); :mod:`.writer`
puts the parts together as one document.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from gaitbench.analysis.paper import paper_key, uses_eq3
from gaitbench.analysis.ranking import Protocol, labels, order, ranking_key, split
from gaitbench.results.schema import RunRecord, Sweep
from gaitbench.results.store import RunStore

#: The paper's gait model (its Eq. 1 polynomials and TFS), the one its Webots numbers used.
PAPER_GAIT = "poly_tfs"


@dataclass
class ReportData(Sweep):
    """Everything the report shows: the sweep, read once from the run store."""

    #: The value every ranking reads, fixed for the whole report (its protocol sections
    #: included); None: chosen from the runs (gaitbench.analysis.ranking.ranking_key).
    ranked_by: str | None = None

    @classmethod
    def of(cls, sweep: Sweep) -> ReportData:
        return cls(**{f.name: getattr(sweep, f.name) for f in fields(Sweep)})

    @property
    def key(self) -> str:
        return self.ranked_by or ranking_key(self.runs)

    def groups(self) -> dict[str, list[RunRecord]]:
        """Runs by optimiser, best mean ranked value first (ties: the paper's GA-1..GA-4, then
        the rest alphabetically)."""
        groups: dict[str, list[RunRecord]] = {}
        for record in self.runs:
            groups.setdefault(record.optimizer, []).append(record)
        for records in groups.values():
            records.sort(key=lambda r: (not r.seed.lstrip("-").isdigit(), _int_or(r.seed), r.seed))
        named = dict(sorted(groups.items(), key=lambda item: (paper_key(item[0]) is None, item[0])))
        means = {name: _mean(records, self.key) for name, records in named.items()}
        return {name: named[name] for name in order(means)}

    def sections(self) -> dict[str, ReportData]:
        """The report's runs split by protocol (gaitbench.analysis.ranking.Protocol), each
        section by its name, the paper's protocol first; one section for a single protocol."""
        from dataclasses import replace

        parts = split(self.runs)
        names = labels(list(parts))
        chosen = sorted(parts, key=lambda p: (not is_paper_protocol(p), names[p]))
        return {names[p]: replace(self, runs=parts[p], ranked_by=self.key) for p in chosen}


def _mean(records: Sequence[RunRecord], key: str) -> float:
    values = np.array([r.metric(key) for r in records], dtype=float)
    values = values[np.isfinite(values)]
    return float(values.mean()) if values.size else math.nan


def is_paper_protocol(protocol: Protocol) -> bool:
    """The paper's protocol, the only one its Webots columns belong beside: the ``paper``
    problem (or a run logged before problems, on Eq. 3), the paper's gait model (or none
    recorded) and Eq. 3 fitness."""
    from gaitbench.analysis.runs import PAPER_PROBLEM

    problem = protocol.problem in (PAPER_PROBLEM, protocol.fitness)
    return problem and protocol.gait in ("", PAPER_GAIT) and uses_eq3([protocol.fitness])


def collect(store: RunStore, target: str) -> ReportData:
    """The sweep ``target`` names (see :meth:`RunStore.sweep`), for the report."""
    return ReportData.of(store.sweep(target))


def collect_many(store: RunStore, targets: Sequence[str]) -> ReportData:
    """Several sweeps of one store as one report's runs: runs with the same problem and seed
    pair across sweeps (a later sweep adds optimisers to an earlier one's seeds). Raises
    :class:`StoreError` if two sweeps hold the same (problem, optimiser, seed)."""
    from dataclasses import replace

    from gaitbench.analysis.runs import problem_name
    from gaitbench.results.store import StoreError

    parts = [collect(store, target) for target in targets]
    if len(parts) == 1:
        return parts[0]
    seen: dict[tuple[str, str, str], str] = {}
    for part in parts:
        for record in part.runs:
            key = (problem_name(record), record.optimizer, record.seed)
            if key in seen:
                raise StoreError(
                    f"runs {seen[key]} and {record.run_id} are both {key[1]} seed {key[2]} on "
                    f"{key[0]}: report those sweeps separately"
                )
            seen[key] = record.run_id
    return replace(
        parts[0],
        target=" + ".join(targets),
        parent_id=None,
        runs=[r for part in parts for r in part.runs],
        skipped=[s for part in parts for s in part.skipped],
        sweep_seconds=sum(part.sweep_seconds for part in parts),
        parents=[p.parent_id for p in parts if p.parent_id],
    )


def _int_or(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        return 0
