"""Which time step does the true value need? Optimised gaits re-simulated at a ladder of steps.

Takes the best gaits of real runs (an IOHprofiler export: each run's best ``x``; or a run
store: each finished run's ``best_chromosome.json`` and config) and simulates each at every
step of ``--steps`` (ms), as the single nominal episode and in the first ``--worlds`` of the
run's held-out worlds (``gaitbench.world.held_out_worlds``: the worlds the true value uses).
Every episode is appended to ``--out`` (JSON lines) as it ends, so a cut run continues where it
stopped. The table compares every step with the finest: fall agreement, the fitness difference
(mean, median |d|, share within 0.05) of the single episode and of the mean over the worlds,
and each optimiser's mean at each step (the ranking).

    python benchmarks/step_convergence.py --ioh docs/results/suite_paper/ioh --out e.jsonl \\
        [--gaits 15] [--worlds 4] [--steps 8,4,2,1,0.5] [overrides, e.g. problem=paper]
    python benchmarks/step_convergence.py --store sqlite:///mlflow.db --target gaitbench \\
        --out e.jsonl
    python benchmarks/step_convergence.py --table e.jsonl
"""

import argparse
import json
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from gaitbench.config import compose
from gaitbench.evaluation import EvaluationPipeline
from gaitbench.records import SURVIVED
from gaitbench.world import NOMINAL, held_out_worlds

#: A true value "agrees" with the finest step's when it is within this of it.
TOLERANCE = 0.05


def ioh_gaits(folder: Path, overrides: list[str]) -> list[dict]:
    """Every run's best of an IOHprofiler export, seed-major (seed 0 of every optimiser first),
    with the config it ran under (``overrides``, its seed the run's instance)."""
    gaits = []
    for path in sorted(folder.glob("*/IOHprofiler_*.json")):
        data = json.loads(path.read_text())
        for scenario in data["scenarios"]:
            for run in scenario["runs"]:
                seed = int(run["instance"])
                gaits.append(
                    {
                        "optimizer": data["algorithm"]["name"],
                        "seed": seed,
                        "logged": float(run["best"]["y"]),
                        "x": [float(v) for v in run["best"]["x"]],
                        "cfg": compose([*overrides, f"seed={seed}"]),
                    }
                )
    return sorted(gaits, key=lambda g: (g["seed"], g["optimizer"]))


def store_gaits(location: str, target: str) -> list[dict]:
    """The best gait of every finished run of ``target`` in the MLflow store at ``location``."""
    from gaitbench.results.store import command_store, load_best

    store = command_store(None, location)
    gaits = []
    with tempfile.TemporaryDirectory() as folder:
        for record in store.sweep(target).runs:
            cfg, best = load_best(store, record.run_id, Path(folder) / record.run_id)
            gaits.append(
                {
                    "optimizer": str(cfg.optimizer.get("name", cfg.optimizer.plugin)),
                    "seed": int(cfg.seed),
                    "logged": float(best["fitness"]),
                    "x": [float(v) for v in best["genes"].values()],
                    "cfg": cfg,
                }
            )
    return sorted(gaits, key=lambda g: (g["seed"], g["optimizer"]))


def simulate(gaits: list[dict], steps: list[float], worlds: int, out: Path) -> None:
    """Append every (gait, step, world) episode not yet in ``out``; world -1 is the nominal."""
    done = set()
    if out.exists():
        for line in out.read_text().splitlines():
            row = json.loads(line)
            done.add((row["optimizer"], row["seed"], row["step_ms"], row["world"]))
    pipelines: dict[str, EvaluationPipeline] = {}
    with out.open("a") as file:
        for gait in gaits:
            cfg = gait["cfg"]
            held_out = held_out_worlds(compose_final(cfg, worlds))
            for step_ms in steps:
                at_step = merge(cfg, {"sim": {"time_step": step_ms / 1e3}})
                key = OmegaConf.to_yaml({k: at_step[k] for k in ("sim", "gait", "fitness")})
                if key not in pipelines:
                    pipelines[key] = EvaluationPipeline(at_step)
                pipeline = pipelines[key]
                for index, world in [(-1, NOMINAL), *enumerate(held_out)]:
                    if (gait["optimizer"], gait["seed"], step_ms, index) in done:
                        continue
                    e = pipeline.evaluate(np.array(gait["x"]), world)
                    row = {
                        "optimizer": gait["optimizer"],
                        "seed": gait["seed"],
                        "logged": gait["logged"],
                        "step_ms": step_ms,
                        "world": index,
                        "fitness": e.fitness,
                        "termination": e.termination,
                        "distance": e.distance,
                        "wall_seconds": e.wall_seconds,
                    }
                    file.write(json.dumps(row) + "\n")
                    file.flush()
                    print(
                        f"{gait['optimizer']} seed {gait['seed']} {step_ms:g} ms world {index}: "
                        f"{e.fitness:.4f} {e.termination} ({e.wall_seconds:.1f} s)",
                        flush=True,
                    )


def merge(cfg, changes: dict):
    return OmegaConf.merge(cfg, changes)


def compose_final(cfg, worlds: int):
    """``cfg`` with ``final.worlds`` set: the first ``worlds`` of its held-out worlds."""
    return merge(cfg, {"final": {"worlds": worlds}})


def table(path: Path) -> str:
    """The Markdown tables of an ``--out`` file (gaits with every step and world only)."""
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    cells: dict[tuple, dict] = defaultdict(dict)
    for row in rows:
        cells[(row["optimizer"], row["seed"])][(row["step_ms"], row["world"])] = row
    steps = sorted({row["step_ms"] for row in rows}, reverse=True)
    worlds = sorted({row["world"] for row in rows if row["world"] >= 0})
    complete = {
        gait: c
        for gait, c in cells.items()
        if all((s, w) in c for s in steps for w in [-1, *worlds])
    }
    finest = steps[-1]

    def single(c, step):
        return c[(step, -1)]["fitness"], c[(step, -1)]["termination"] == "fell"

    def mean(c, step):
        values = [c[(step, w)]["fitness"] for w in worlds]
        up = [c[(step, w)]["termination"] in SURVIVED for w in worlds]
        return float(np.mean(values)), float(np.mean(up))

    lines = [
        f"{len(complete)} gaits, {len(worlds)} held-out worlds each, steps {steps} ms; "
        f"against the finest step ({finest:g} ms). Single: the one nominal episode; mean: the "
        f"mean over the worlds (the true value).",
        "",
        "| step (ms) | single: falls | single: same fall/no-fall | single: mean d | single: "
        "median abs d | single: within 0.05 | mean: survival | mean: mean d | mean: median abs d"
        " | mean: within 0.05 | mean: within 0.05 of next finer |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    gaits = list(complete.values())
    for index, step in enumerate(steps):
        s = np.array([single(c, step)[0] - single(c, finest)[0] for c in complete.values()])
        fell = [single(c, step)[1] for c in complete.values()]
        agree = np.mean([single(c, step)[1] == single(c, finest)[1] for c in complete.values()])
        m = np.array([mean(c, step)[0] - mean(c, finest)[0] for c in complete.values()])
        survival = np.mean([mean(c, step)[1] for c in complete.values()])
        if index + 1 < len(steps):
            finer = steps[index + 1]
            near = [abs(mean(c, step)[0] - mean(c, finer)[0]) <= TOLERANCE for c in gaits]
            next_finer = f"{np.mean(near):.0%} (vs {finer:g})"
        else:
            next_finer = ""
        lines.append(
            f"| {step:g} | {sum(fell)} | {agree:.0%} | {s.mean():+.3f} | "
            f"{np.median(np.abs(s)):.3f} | {np.mean(np.abs(s) <= TOLERANCE):.0%} | "
            f"{survival:.0%} | {m.mean():+.3f} | {np.median(np.abs(m)):.3f} | "
            f"{np.mean(np.abs(m) <= TOLERANCE):.0%} | {next_finer} |"
        )
    lines += [
        "",
        "Every episode (each gait in each held-out world and the nominal one) against the same "
        f"episode at {finest:g} ms:",
        "",
        "| step (ms) | episodes | same fall/no-fall | median abs d | within 0.05 |",
        "|---|---|---|---|---|",
    ]
    for step in steps:
        pairs = [(c[(step, w)], c[(finest, w)]) for c in gaits for w in [-1, *worlds]]
        d = np.array([a["fitness"] - b["fitness"] for a, b in pairs])
        same = np.mean(
            [(a["termination"] == "fell") == (b["termination"] == "fell") for a, b in pairs]
        )
        lines.append(
            f"| {step:g} | {len(pairs)} | {same:.0%} | {np.median(np.abs(d)):.3f} | "
            f"{np.mean(np.abs(d) <= TOLERANCE):.0%} |"
        )
    spread = [
        np.std([c[(finest, w)]["fitness"] for w in worlds], ddof=1) / np.sqrt(len(worlds))
        for c in complete.values()
    ]
    lines += [
        "",
        f"Standard error of one gait's mean over the worlds at {finest:g} ms: median "
        f"{np.median(spread):.3f} (the noise floor of the mean's differences).",
        "",
        "Each optimiser's mean (logged value, then single episode / mean over the worlds):",
        "",
        "| optimiser | gaits | logged | " + " | ".join(f"{s:g} ms" for s in steps) + " |",
        "|---|---|---|" + "---|" * len(steps),
    ]
    by_optimizer = defaultdict(list)
    for (optimizer, _), c in complete.items():
        by_optimizer[optimizer].append(c)
    for optimizer, group in sorted(by_optimizer.items()):
        logged = np.mean([c[(finest, -1)]["logged"] for c in group])
        values = [
            f"{np.mean([single(c, s)[0] for c in group]):.3f} / "
            f"{np.mean([mean(c, s)[0] for c in group]):.3f}"
            for s in steps
        ]
        lines.append(f"| {optimizer} | {len(group)} | {logged:.3f} | " + " | ".join(values) + " |")
    cost = defaultdict(list)
    for row in rows:
        cost[row["step_ms"]].append(row["wall_seconds"])
    lines += [
        "",
        "Wall seconds per episode (mean): "
        + ", ".join(f"{s:g} ms {np.mean(cost[s]):.2f}" for s in steps)
        + ".",
        "",
        *paired_lines(complete, finest, mean),
    ]
    return "\n".join(lines)


def paired_lines(complete: dict, finest: float, mean) -> list[str]:
    """The optimisers' paired Wilcoxon tests on the seeds every optimiser has, Holm over all
    pairs (the family), by the mean over the worlds at the finest step (the true value) and by
    the logged value as optimised; with the resampled power of the most powerful pair."""
    from gaitbench.analysis.power import resampled_power
    from gaitbench.analysis.significance import paired_tests
    from gaitbench.analysis.stats import ALPHA

    optimizers = sorted({optimizer for optimizer, _ in complete})
    seeds = sorted(
        seed
        for seed in {seed for _, seed in complete}
        if all((o, seed) in complete for o in optimizers)
    )
    if len(optimizers) < 2 or len(seeds) < 2:
        return []
    lines = [
        f"Paired two-sided Wilcoxon tests over the {len(seeds)} seeds every optimiser has "
        f"({seeds[0]}–{seeds[-1]}), Holm over all {len(optimizers) * (len(optimizers) - 1) // 2}"
        " pairs (the family):",
        "",
        "| value | A | B | median A − B | p | p (Holm) | rank-biserial r | power at α/m |",
        "|---|---|---|---|---|---|---|---|",
    ]
    values = {
        f"true ({finest:g} ms, worlds)": lambda c: mean(c, finest)[0],
        "as optimised (logged)": lambda c: c[(finest, -1)]["logged"],
    }
    for label, value in values.items():
        table_ = {o: [value(complete[(o, seed)]) for seed in seeds] for o in optimizers}
        tests = paired_tests("paper", table_)
        alpha = ALPHA / len(tests)
        for t in sorted(tests, key=lambda t: t.p):
            power = resampled_power(np.subtract(table_[t.a], table_[t.b]), len(seeds), alpha)
            lines.append(
                f"| {label} | {t.a} | {t.b} | {t.median_difference:+.3f} | {t.p:.3g} | "
                f"{t.p_holm:.3g} | {t.rank_biserial:+.2f} | {power:.2f} |"
            )
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--ioh", type=Path, help="an IOHprofiler export's folder")
    source.add_argument("--store", help="an MLflow tracking URI (with --target)")
    source.add_argument("--table", type=Path, help="print the tables of an --out file")
    parser.add_argument("--target", default="gaitbench", help="experiment, parent or run id")
    parser.add_argument("--out", type=Path, help="JSON lines, appended as episodes end")
    parser.add_argument("--steps", default="8,4,2,1,0.5", help="time steps (ms), any order")
    parser.add_argument("--worlds", type=int, default=4, help="held-out worlds per gait")
    parser.add_argument("--gaits", type=int, help="only the first N gaits (seed-major)")
    parser.add_argument("overrides", nargs="*", default=["problem=paper"])
    args = parser.parse_args(argv)
    if args.table:
        print(table(args.table))
        return
    if args.out is None:
        parser.error("--out is required with --ioh or --store")
    if args.ioh:
        gaits = ioh_gaits(args.ioh, args.overrides)
    else:
        gaits = store_gaits(args.store, args.target)
    steps = sorted((float(s) for s in args.steps.split(",")), reverse=True)
    simulate(gaits[: args.gaits], steps, args.worlds, args.out)
    print(table(args.out))


if __name__ == "__main__":
    main()
