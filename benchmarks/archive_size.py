"""What an archive costs: bytes per run, and the time of ``report --against`` at suite size.

Builds the benchmark suite's shape (4 problems x 7 optimisers x ``--seeds`` seeds, the
problems' own budgets, 87 genes of the real gait model, every final metric a real run logs) as
synthetic runs in the in-memory run store, with each run's composed config, archives it with
``gaitbench archive``'s writer, and prints the bytes per file and per run. Then one new
optimiser's runs on ``paper`` (the archived seeds) are reported against the archive, timed.

    python benchmarks/archive_size.py [--seeds 15] [--out DIR] [--no-report]

The fitness values are random draws, which compress worse than a real run's repeats (elitist
survivors, cached duplicates): an upper bound for the evaluations table.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from gaitbench import archive, plugins, versions
from gaitbench.commands import report
from gaitbench.config import compose
from gaitbench.results import schema
from gaitbench.results.memory import MemoryRun, MemoryRunStore
from gaitbench.results.schema import RunRecord

PROBLEMS = ("paper", "uniform", "wide", "speed")
OPTIMIZERS = ("ga1", "ga2", "ga3", "ga4", "resample", "cmaes", "de")
#: The final metrics of a real run (a run's summary, its final re-evaluation and true value).
METRICS = (
    *schema.CURVES,
    schema.ANYTIME,
    schema.FINAL_BEST,
    schema.DISTANCE,
    schema.SPEED,
    schema.LATERAL_DRIFT,
    schema.REACHED_GOAL,
    schema.WORLDS_SURVIVED,
    schema.EVALUATIONS_REQUESTED,
    schema.EPISODES_SIMULATED,
    schema.RUN_SECONDS,
    schema.EPISODE_SECONDS,
    schema.FINAL_TIME_STEP,
    schema.FINAL_EPISODES,
    schema.FINAL_WALL_SECONDS,
    schema.FAITHFUL_BEST_FITNESS,
    schema.FAITHFUL_BEST_DISTANCE,
    schema.FAITHFUL_TOP_FITNESS,
    schema.FAITHFUL_GAP,
    schema.TRUE_FITNESS,
    schema.TRUE_SURVIVAL,
    schema.TRUE_TIME_STEP,
    schema.TRUE_WORLDS,
    schema.TRUE_EPISODES,
    schema.TRUE_WALL_SECONDS,
)


def synthetic_run(cfg, genes: list[str], run_id: str, parent: str, rng) -> MemoryRun:
    """A finished run of ``cfg``, its evaluations and metrics drawn at random."""
    budget, pop = int(cfg.budget.evaluations), int(cfg.optimizer.pop_size)
    fitness = rng.uniform(0, 1, budget)
    rows = [
        {
            "fitness": float(f),
            "termination": "goal" if f > 0.95 else "timeout",
            "generation": i // pop + 1,
            "chromosome_id": i,
        }
        for i, f in enumerate(fitness)
    ]
    best = np.maximum.accumulate(fitness)
    generations = budget // pop
    curves = {name: rng.uniform(0, 1, generations) for name in schema.CURVES}
    steps = np.arange(1, generations + 1, dtype=float) * pop
    flat = {
        k: str(v) for k, v in archive.flatten(OmegaConf.to_container(cfg, resolve=True)).items()
    }
    tags = {
        "optimizer": cfg.optimizer.name,
        "seed": str(cfg.seed),
        "problem": cfg.problem.name,
        **versions.as_tags(versions.of_run()),
    }
    record = RunRecord(
        run_id=run_id,
        optimizer=str(cfg.optimizer.name),
        seed=str(cfg.seed),
        fitness=str(cfg.fitness.plugin),
        sim=str(cfg.sim.plugin),
        pop_size=str(pop),
        generations=str(generations),
        commit="0" * 40,
        final={name: float(rng.uniform()) for name in METRICS},
        curves=curves,
        anytime=(steps, best[pop - 1 :: pop][:generations]),
        evaluations=rows,
        start_ms=0,
        end_ms=1000,
        params=schema.run_params(flat),
        tags=tags,
    )
    best_genes = {"genes": dict(zip(genes, rng.uniform(-1, 1, len(genes)).tolist(), strict=True))}
    return MemoryRun(
        run_id,
        "suite",
        record=record,
        parent=parent,
        artifacts={
            schema.CONFIG: OmegaConf.to_yaml(cfg).encode(),
            schema.BEST_CHROMOSOME: json.dumps(best_genes).encode(),
        },
    )


def configs(optimizers, seeds: int) -> list:
    out = []
    for problem in PROBLEMS:
        for optimizer in optimizers:
            cfg = compose(["experiment=suite", f"problem={problem}", f"optimizer={optimizer}"])
            for seed in range(seeds):
                one = cfg.copy()
                one.seed = seed
                out.append(one)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=15)
    parser.add_argument("--out", type=Path, help="keep the archive (and the report) here")
    parser.add_argument("--no-report", action="store_true", help="measure the archive only")
    args = parser.parse_args()
    cfg = compose([])
    genes = list(plugins.get("gait_model", cfg.gait.plugin)(cfg.gait).layout.names)
    rng = np.random.default_rng(0)
    store = MemoryRunStore([MemoryRun("suite-parent", "suite"), MemoryRun("new-parent", "suite")])
    for i, one in enumerate(configs(OPTIMIZERS, args.seeds)):
        store.add(synthetic_run(one, genes, f"run{i:04d}", "suite-parent", rng))
    new = [c for c in configs(["pso"], args.seeds) if c.problem.name == "paper"]
    for i, one in enumerate(new):
        store.add(synthetic_run(one, genes, f"new{i:04d}", "new-parent", rng))
    with tempfile.TemporaryDirectory() as tmp:
        where = args.out or Path(tmp)
        folder = where / "archive"
        start = time.perf_counter()
        archive.write(store, ["suite-parent"], folder, "benchmarks/archive_size.py")
        written = time.perf_counter() - start
        print(f"archive written in {written:.1f} s: {archive.sizes(folder)}")
        start = time.perf_counter()
        runs = len(archive.ArchiveStore(folder).records())
        print(f"read back (checksums, {runs} RunRecords) in {time.perf_counter() - start:.2f} s")
        if args.no_report:
            return
        start = time.perf_counter()
        argv = ["new-parent", "--against", str(folder), "--out", str(where / "report")]
        report.main(argv, store=store)
        print(
            f"report new-parent ({len(new)} runs) --against the archive: "
            f"{time.perf_counter() - start:.1f} s"
        )


if __name__ == "__main__":
    main()
