"""A sweep as IOHprofiler data, the layout ``ioh.logger.Analyzer`` writes, for IOHanalyzer and
iohinspector.

One folder per optimiser (IOH's "algorithm"); in it, per problem (IOH's "function", id from
:data:`PROBLEM_IDS`), a meta file ``IOHprofiler_f<id>_<problem>.json`` and the traces
``data_f<id>_<problem>/IOHprofiler_f<id>_DIM<d>.dat``: per run (instance = seed) a header
``evaluations raw_y`` and one row per improvement of the best so far, plus the run's last
evaluation, as the Analyzer logs them. Maximisation. No ``ioh`` import: the files are plain.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gaitbench.analysis.runs import ProblemRun

#: The ``version`` field: the ioh release whose Analyzer output this layout mirrors.
FORMAT_VERSION = "0.4.2"
SUITE = "gaitbench"
ATTRIBUTES = ["evaluations", "raw_y"]
#: Fixed function ids for the known problems, so exports of different sweeps line up.
PROBLEM_IDS = {"paper": 1, "uniform": 2, "wide": 3, "speed": 4}
#: Genes of the poly_tfs gait model: the dimension of a run whose best chromosome is unknown.
DEFAULT_DIMENSION = 87


def function_ids(problems: Sequence[str]) -> dict[str, int]:
    """Known problems keep their ids; others follow in name order."""
    ids = {p: PROBLEM_IDS[p] for p in problems if p in PROBLEM_IDS}
    following = max(PROBLEM_IDS.values()) + 1
    for problem in sorted(set(problems) - set(ids)):
        ids[problem] = following
        following += 1
    return ids


def trace(fitness: Sequence[float]) -> list[tuple[int, float]]:
    """(evaluations, raw_y) rows: each evaluation that strictly improved the best so far, and
    the last evaluation whatever its value (IOHanalyzer takes the best so far itself)."""
    rows, best = [], -math.inf
    values = np.asarray(fitness, dtype=float)
    for evaluation, value in enumerate(values, start=1):
        if value > best:
            rows.append((evaluation, float(value)))
            best = value
    if values.size and rows[-1][0] != values.size:
        rows.append((values.size, float(values[-1])))
    return rows


def _instance(seed: str, fallback: int) -> int:
    try:
        return int(seed)
    except ValueError:
        return fallback


def _safe(name: str) -> str:
    return re.sub(r"[^\w.-]", "_", name)


def write(
    runs: Sequence[ProblemRun], out_dir: Path, positions: dict[str, Sequence[float]] | None = None
) -> list[Path]:
    """Write every run that has a fitness trace; ``positions`` maps run ids to their best
    chromosome (the ``x`` of the meta file, and the dimension). Returns the meta files."""
    positions = positions or {}
    traced = [r for r in runs if r.fitness.size]
    ids = function_ids(list(dict.fromkeys(r.problem for r in traced)))
    groups: dict[tuple[str, str], list[ProblemRun]] = {}
    for run in traced:
        groups.setdefault((run.optimizer, run.problem), []).append(run)
    written = []
    for (optimizer, problem), members in groups.items():
        fid, name = ids[problem], _safe(problem)
        folder = Path(out_dir) / _safe(optimizer)
        data_dir = folder / f"data_f{fid}_{name}"
        data_dir.mkdir(parents=True, exist_ok=True)
        by_dimension: dict[int, list[ProblemRun]] = {}
        for run in members:
            x = positions.get(run.run_id)
            by_dimension.setdefault(len(x) if x else DEFAULT_DIMENSION, []).append(run)
        scenarios = []
        for dimension, dim_runs in sorted(by_dimension.items()):
            dat = data_dir / f"IOHprofiler_f{fid}_DIM{dimension}.dat"
            lines, meta_runs = [], []
            for index, run in enumerate(dim_runs, start=1):
                lines.append(" ".join(ATTRIBUTES))
                lines += [f"{evals} {value:.10f}" for evals, value in trace(run.fitness)]
                best_index = int(np.argmax(np.where(np.isnan(run.fitness), -np.inf, run.fitness)))
                best = {"evals": best_index + 1, "y": float(run.fitness[best_index])}
                if positions.get(run.run_id):
                    best["x"] = [float(v) for v in positions[run.run_id]]
                meta_runs.append(
                    {
                        "instance": _instance(run.seed, index),
                        "evals": int(run.fitness.size),
                        "best": best,
                    }
                )
            dat.write_text("\n".join(lines) + "\n")
            scenarios.append(
                {
                    "dimension": dimension,
                    "path": f"{data_dir.name}/{dat.name}",
                    "runs": meta_runs,
                }
            )
        meta = {
            "version": FORMAT_VERSION,
            "suite": SUITE,
            "function_id": fid,
            "function_name": problem,
            "maximization": True,
            "algorithm": {"name": optimizer, "info": "gaitbench"},
            "attributes": ATTRIBUTES,
            "scenarios": scenarios,
        }
        path = folder / f"IOHprofiler_f{fid}_{name}.json"
        path.write_text(json.dumps(meta, indent=1) + "\n")
        written.append(path)
    return written
