"""What recording the lineage costs: time per generation, and lineage.parquet bytes.

Drives each GA on the real gait layout (87 genes) and an analytic landscape (pymoo's Sphere
mapped onto the gene bounds: no episodes, so nothing hides the recording), twice per
repetition: as the core does with lineage (ids set on the asked individuals, the labels
collected, survivors marked) and with none (pymoo's own Mating of the same operators, which
passes no record to them). Prints the median time per generation of both, their difference,
the time to write the file, and per 1,000 evaluations the file's size (Parquet, zstd; and
the CSV view) and what the lineage adds to the checkpoint.

    python benchmarks/lineage_cost.py [--pop 20] [--generations 50] [--repeats 5]
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from gaitbench_plugins.genetic.algorithms import build_genetic
from omegaconf import OmegaConf
from pymoo.core.mating import Mating
from pymoo.problems.single import Sphere

from gaitbench import lineage, plugins
from gaitbench.config import compose
from gaitbench.evaluation import Evaluation
from gaitbench.run import GaitProblem


def sphere_fitness(layout):
    benchmark = Sphere(n_var=layout.size)
    zl, zu = benchmark.bounds()

    def fitness(X):
        Z = zl + (X - layout.lower) / (layout.upper - layout.lower) * (zu - zl)
        return -benchmark.evaluate(Z)[:, 0]

    return fitness


def drive(name, layout, initial, generations, record, seed=0):
    """Seconds per generation (ask, bookkeeping, tell) and the Lineage, if recorded."""
    cfg = compose([f"optimizer={name}", f"optimizer.pop_size={len(initial)}"]).optimizer
    algorithm = build_genetic(cfg, layout, initial, seed)
    if not record:
        paper = algorithm.mating
        algorithm.mating = Mating(paper.selection, paper.crossover, paper.mutation)
    algorithm.setup(GaitProblem(layout), seed=seed, verbose=False)
    fitness, table, asked = sphere_fitness(layout), lineage.Lineage(layout), 0
    seconds = []
    for generation in range(1, generations + 1):
        start = time.perf_counter()
        pop = algorithm.ask()
        X = pop.get("X")
        if record:
            pop.set(lineage.ID_KEY, np.arange(asked, asked + len(pop)))
            table.add(generation, pop, X)
        pop.set("F", -fitness(X)[:, None])
        algorithm.tell(infills=pop)
        if record:
            table.survived(algorithm.pop.get(lineage.ID_KEY), generation)
        seconds.append(time.perf_counter() - start)
        asked += len(pop)
    return seconds, table if record else None


def evaluations_for(table: lineage.Lineage, layout) -> list[Evaluation]:
    """Episode figures of the shape the core records (values from the analytic fitness)."""
    distinct = np.frombuffer(b"".join(table.genomes)).reshape(-1, layout.size)
    f = sphere_fitness(layout)(distinct[table.genome_of])
    return [
        Evaluation(
            fitness=float(v),
            termination="fell",
            distance=float(v) / 10,
            lateral_drift=0.01,
            sim_seconds=1.5,
            wall_seconds=0.1,
            fall_time=1.5,
            tracking_rms=0.05,
            generation=int(row["generation"]),
            chromosome_id=i,
        )
        for i, (v, row) in enumerate(zip(f, table.rows, strict=True))
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pop", type=int, default=20)
    parser.add_argument("--generations", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    cfg = compose([])
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    layout = gait.layout
    print(f"layout: {layout.size} genes; pop {args.pop}, {args.generations} generations")
    print(OmegaConf.to_yaml(cfg.gait.init).strip().replace("\n", ", "))
    for name in ("ga1", "ga3", "ga4"):
        with_, without = [], []
        for repeat in range(args.repeats):
            initial = gait.initial_population(args.pop, np.random.default_rng(repeat))
            plain, _ = drive(name, layout, initial, args.generations, record=False, seed=repeat)
            timed, table = drive(name, layout, initial, args.generations, record=True, seed=repeat)
            without.append(statistics.median(plain[1:]))
            with_.append(statistics.median(timed[1:]))
        evaluations = evaluations_for(table, layout)
        pickled = len(pickle.dumps(table, protocol=pickle.HIGHEST_PROTOCOL)) * 1000 / len(table)
        with tempfile.TemporaryDirectory() as folder:
            start = time.perf_counter()
            parquet, csv = lineage.write(table, evaluations, Path(folder))
            write = time.perf_counter() - start
            per_1000 = 1000 / len(evaluations)
            size, csv_size = parquet.stat().st_size * per_1000, csv.stat().st_size * per_1000
        without_ms, with_ms = 1e3 * statistics.median(without), 1e3 * statistics.median(with_)
        print(
            f"{name}: per generation {without_ms:.2f} ms without, {with_ms:.2f} ms with "
            f"lineage (+{with_ms - without_ms:.2f} ms); write {len(evaluations)} rows "
            f"{1e3 * write:.0f} ms; per 1,000 evaluations: parquet {size / 1e3:.0f} kB, "
            f"csv {csv_size / 1e3:.0f} kB, in the checkpoint {pickled / 1e3:.0f} kB"
        )


if __name__ == "__main__":
    main()
