"""Nominal vs robust optimisation on the paper problem: do gaits bred in K perturbed worlds
survive worlds no run trained on, and do they transfer to the other engine?

For each seed, one run in the nominal world and one in ``world=perturbed`` (K worlds per
evaluation, mean aggregate, the same worlds all run), the same optimiser and the same budget
in evaluations (the paper's 200: the robust run simulates K times the episodes, which is its
cost). Then every best gait on a held-out set of worlds drawn from ``--held-out-seed`` (no
run's seed), in the breeding engine, and the crosscheck in the other engine (nominal world,
and the first ``--other-worlds`` held-out worlds). Writes a JSON and prints the paired table.

    python benchmarks/robust_transfer.py --out docs/results/robust [--seeds 10] [--sim mujoco]
    python benchmarks/robust_transfer.py --table docs/results/robust/results.json

``--table`` prints the paired Markdown table of results files (runs paired by seed): per
measure the mean ± 95 % interval (Eq. 4) of each arm and of the paired difference, the seeds
robust won, the two-sided Wilcoxon signed-rank p (zsplit, exact or permutation as the suite's
tests), Holm over the measures, the matched-pairs rank-biserial r (the test's own effect size)
and Cohen's d_z (for power), and the seeds an 80 %-power design needs at α and at α/m.
"""

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import NoReturn

import numpy as np

from gaitbench import plugins
from gaitbench.analysis.power import detectable_effect, seeds_needed
from gaitbench.analysis.significance import ZERO_METHOD, wilcoxon_method
from gaitbench.analysis.stats import ALPHA, cohen_dz, confidence_interval, holm, rank_biserial
from gaitbench.config import compose
from gaitbench.records import SURVIVED
from gaitbench.run import run
from gaitbench.world import NOMINAL, draw_worlds


def train(
    sim: str, seed: int, world: str, samples: int, folder: Path, workers: int, extra: list[str]
) -> dict:
    cfg = compose(
        [
            "problem=paper",
            f"sim={sim}",
            "optimizer=ga2",
            f"seed={seed}",
            f"world={world}",
            f"world.samples={samples}",
            f"evaluator.workers={workers}",
            f"tracker.tracking_uri=sqlite:///{folder}/mlflow.db",
            "tracker.experiment=robust-transfer",
            f"output_dir={folder}/{world}-{seed}",
            *extra,
        ]
    )
    start = time.perf_counter()
    result = run(cfg)
    return {
        "seed": seed,
        "world": world,
        "best": result.best_chromosome.tolist(),
        "train_fitness": result.best_fitness,
        "episodes": result.episodes_simulated,
        "wall_seconds": time.perf_counter() - start,
    }


def evaluate(
    sim: str, gaits: list[list[float]], worlds: list, workers: int, extra: list[str]
) -> list[list]:
    """gait x world evaluations in ``sim`` (15-s paper episodes), one batch."""
    sim_keys = [o for o in extra if o.startswith("sim.")]
    cfg = compose(["problem=paper", f"sim={sim}", f"evaluator.workers={workers}", *sim_keys])
    evaluator = plugins.get("evaluator", "process")(cfg)
    try:
        batch = np.array([x for x in gaits for _ in worlds])
        out = evaluator.evaluate(batch, [w for _ in gaits for w in worlds])
    finally:
        evaluator.close()
    return [out[i * len(worlds) : (i + 1) * len(worlds)] for i in range(len(gaits))]


def summary(values: list[float]) -> str:
    mean, half = confidence_interval(values)
    return f"{mean:.3f} ± {half:.3f}"


def refuse(message: str) -> NoReturn:
    """One line and exit status 2, as every gaitbench command refuses bad input."""
    print(f"robust_transfer: error: {message}", file=sys.stderr)
    raise SystemExit(2)


def table(paths: list[Path]) -> None:
    """The paired Markdown table of one or more ``results.json`` of the same protocol."""
    from scipy import stats

    files = [json.loads(path.read_text()) for path in paths]
    saved = files[0]
    keys = ("sim", "other", "samples", "held_out", "held_out_seed", "other_worlds", "override")
    if any({k: f["args"][k] for k in keys} != {k: saved["args"][k] for k in keys} for f in files):
        refuse(f"{paths} differ in protocol ({', '.join(keys)})")
    arms: dict[str, dict[int, dict]] = {"nominal": {}, "perturbed": {}}
    for r in (r for f in files for r in f["runs"]):
        if r["seed"] in arms[r["world"]]:
            refuse(f"seed {r['seed']} ({r['world']}) appears twice in {paths}")
        arms[r["world"]][r["seed"]] = r
    if arms["nominal"].keys() != arms["perturbed"].keys():
        refuse(f"the arms' seeds differ: {sorted(arms['nominal'])} and {sorted(arms['perturbed'])}")
    seeds = sorted(arms["nominal"])
    nominal = [arms["nominal"][seed] for seed in seeds]  # paired by seed
    robust = [arms["perturbed"][seed] for seed in seeds]
    own, other = saved["args"]["sim"], saved["args"]["other"]
    measures = {
        f"{own}, nominal world: fitness": lambda r: r["nominal"]["fitness"],
        f"{own}, {saved['args']['held_out']} held-out worlds: survival": lambda r: r[
            "held_out_survival"
        ],
        f"{own}, held-out worlds: distance (m)": lambda r: r["held_out_distance"],
        f"{own}, held-out worlds: fitness": lambda r: r["held_out_fitness"],
        f"{other}, nominal world: fitness": lambda r: r["other_nominal"]["fitness"],
        f"{other} − {own} fitness, nominal world (transfer gap)": lambda r: (
            r["other_nominal"]["fitness"] - r["nominal"]["fitness"]
        ),
        f"{other}, {saved['args']['other_worlds']} held-out worlds: survival": lambda r: r[
            "other_survival"
        ],
    }
    rows, pvalues = [], []
    for name, value in measures.items():
        a = np.array([value(r) for r in nominal])
        b = np.array([value(r) for r in robust])
        d = b - a
        p = math.nan
        if np.any(d != 0):
            p = float(
                stats.wilcoxon(b, a, zero_method=ZERO_METHOD, method=wilcoxon_method(d)).pvalue
            )
        wins = f"{int(np.sum(d > 0))}/{d.size}" + (
            f" ({int(np.sum(d == 0))} tie)" if np.any(d == 0) else ""
        )
        effects = (rank_biserial(b, a), cohen_dz(b, a))
        rows.append([name, summary(a), summary(b), summary(d), wins, p, *effects])
        pvalues.append(p)
    print(
        "| per best gait | nominal optimisation | robust optimisation | robust − nominal "
        "| robust better | Wilcoxon p | p Holm | rank-biserial r | d_z | seeds for 80 % power "
        "(α, α/m) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    # The smallest p of the family is held to alpha / m by Holm: power at that level too.
    strict = ALPHA / len(rows)
    for row, p_holm in zip(rows, holm(pvalues), strict=True):
        name, a, b, d, wins, p, r, dz = row
        needed = f"{seeds_needed(dz, ALPHA):.0f}, {seeds_needed(dz, strict):.0f}"
        print(
            f"| {name} | {a} | {b} | {d} | {wins} | {p:.3g} | {p_holm:.3g} | {r:+.2f} "
            f"| {dz:+.2f} | {needed} |"
        )
    n = len(nominal)
    print(
        f"\nwith {n} paired seeds the Wilcoxon test detects, with 80 % power, d_z >= "
        f"{detectable_effect(n, ALPHA):.2f} at alpha = {ALPHA} and d_z >= "
        f"{detectable_effect(n, strict):.2f} at alpha / {len(rows)} = {strict:.4f} (Holm's "
        "level for the smallest p)"
    )
    for label, picked in (("nominal", nominal), ("robust", robust)):
        up = sum(r["other_nominal"]["termination"] in SURVIVED for r in picked)
        episodes = np.mean([r["episodes"] for r in picked])
        wall = np.mean([r["wall_seconds"] for r in picked])
        print(
            f"{label}: {other} nominal world stays up {up}/{len(picked)}; "
            f"{episodes:.0f} episodes and {wall:.0f} s a run"
        )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument(
        "--table", type=Path, nargs="+", help="print the table of these results.json (seeds joined)"
    )
    parser.add_argument("--out", type=Path)
    parser.add_argument("--sim", default="mujoco")
    parser.add_argument("--other", default="drake")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds first..first+seeds-1")
    parser.add_argument("--samples", type=int, default=4)
    parser.add_argument("--held-out", type=int, default=50)
    parser.add_argument("--held-out-seed", type=int, default=1000)
    parser.add_argument("--other-worlds", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--override", action="append", default=[], help="e.g. a smoke test's")
    args = parser.parse_args()
    if args.table is not None:
        table(args.table)
        return
    if args.out is None:
        parser.error("--out is required (or --table)")
    args.out.mkdir(parents=True, exist_ok=True)

    runs = []
    with tempfile.TemporaryDirectory() as folder:
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            for world in ("nominal", "perturbed"):
                runs.append(
                    train(
                        args.sim,
                        seed,
                        world,
                        args.samples,
                        Path(folder),
                        args.workers,
                        args.override,
                    )
                )
                r = runs[-1]
                print(
                    f"seed {seed} {world:9s}: train fitness {r['train_fitness']:.3f}, "
                    f"{r['episodes']} episodes, {r['wall_seconds']:.0f} s",
                    flush=True,
                )
    perturbed = compose(["world=perturbed", f"world.samples={args.held_out}"]).world
    seconds = [o for o in args.override if o.startswith("sim.max_seconds=")]
    if seconds:  # a smoke test's short episodes: pushes within them
        perturbed.push_time = [0.2, 0.5]
    time_step = float(compose([f"sim={args.sim}"]).sim.time_step)
    held_out = draw_worlds(perturbed, args.held_out_seed, 0, time_step)
    gaits = [r["best"] for r in runs]
    own = evaluate(args.sim, gaits, [NOMINAL, *held_out], args.workers, args.override)
    other_step = float(compose([f"sim={args.other}"]).sim.time_step)
    other_worlds = draw_worlds(perturbed, args.held_out_seed, 0, other_step)[: args.other_worlds]
    other = evaluate(args.other, gaits, [NOMINAL, *other_worlds], args.workers, args.override)
    for r, mine, theirs in zip(runs, own, other, strict=True):
        r["nominal"] = {"fitness": mine[0].fitness, "termination": mine[0].termination}
        r["held_out_survival"] = float(np.mean([e.termination in SURVIVED for e in mine[1:]]))
        r["held_out_distance"] = float(np.mean([e.distance for e in mine[1:]]))
        r["held_out_fitness"] = float(np.mean([e.fitness for e in mine[1:]]))
        r["other_nominal"] = {"fitness": theirs[0].fitness, "termination": theirs[0].termination}
        r["other_survival"] = float(np.mean([e.termination in SURVIVED for e in theirs[1:]]))
    (args.out / "results.json").write_text(
        json.dumps({"args": vars(args) | {"out": str(args.out)}, "runs": runs}, indent=1)
    )

    print(f"\nbred in {args.sim}; held-out: {args.held_out} worlds (seed {args.held_out_seed})")
    for world in ("nominal", "perturbed"):
        picked = [r for r in runs if r["world"] == world]
        up = sum(r["other_nominal"]["termination"] in SURVIVED for r in picked)
        print(
            f"{world:9s}: train {summary([r['train_fitness'] for r in picked])}, "
            f"held-out survival {summary([r['held_out_survival'] for r in picked])}, "
            f"distance {summary([r['held_out_distance'] for r in picked])} m, "
            f"{args.other} nominal stays up {up}/{len(picked)}, "
            f"{args.other} held-out survival {summary([r['other_survival'] for r in picked])}, "
            f"episodes {np.mean([r['episodes'] for r in picked]):.0f}, "
            f"wall {np.mean([r['wall_seconds'] for r in picked]):.0f} s"
        )
    pairs = [(a, b) for a, b in zip(runs[::2], runs[1::2], strict=True)]
    for key in ("held_out_survival", "held_out_distance", "other_survival"):
        print(f"paired robust - nominal {key}: {summary([b[key] - a[key] for a, b in pairs])}")


if __name__ == "__main__":
    main()
