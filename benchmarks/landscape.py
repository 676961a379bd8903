"""How wide is the walking basin around the reference chromosome, per parameterisation?

For each parameterisation: the share of perturbed reference chromosomes that still walk the
whole episode (no fall in 15 s; the goal is moved out of reach so every episode runs to
the end) at Gaussian noise of 0.5/1/2/5/10 % of each gene's bound width, and for
single-gene mutants (one gene redrawn uniformly within its bounds, the paper's mutation),
with the RMS change of the commanded joint trajectories beside each level.

    python benchmarks/landscape.py --samples 20 --workers 2 > benchmarks/landscape.log 2>&1
    python benchmarks/landscape.py --reference-only   # the reference walks, 15 s and to the goal
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import yaml
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

LEVELS = (0.005, 0.01, 0.02, 0.05, 0.10)
SECONDS = 15.0

_worker: dict[str, Any] = {}


def _init_worker(gait_overrides: dict) -> None:
    """Build the simulator and model once per process (Drake systems cannot be pickled)."""
    from gaitbench_plugins.drake import default_sim_config
    from gaitbench_plugins.drake.simulator import DrakeSimulator

    _worker["sim"] = DrakeSimulator(default_sim_config(goal_distance=100.0, max_seconds=SECONDS))
    _worker["model"] = make_gait_model(default_gait_config(**gait_overrides))


def _sim_summary() -> str:
    from gaitbench_plugins.drake import default_sim_config

    cfg = default_sim_config()
    return f"time_step {cfg.time_step}, {cfg.contact_model} contact, kp {cfg.kp}, kd {cfg.kd}"


def _episode(chromosome: np.ndarray) -> dict:
    episode = _worker["sim"].run_episode(_worker["model"].trajectory(chromosome, SECONDS))
    return {
        "walked": episode.termination != "fell" and episode.termination != "failed",
        "distance": episode.distance,
        "drift": episode.lateral_drift,
        "fall_time": episode.fall_time,
    }


def _rms_change(model: Any, chromosomes: np.ndarray) -> float:
    """RMS over knots, joints and samples of the commanded positions' change (rad)."""
    reference = model.trajectory(model.reference(), SECONDS).positions
    changes = [model.trajectory(x, SECONDS).positions - reference for x in chromosomes]
    return float(np.sqrt(np.mean(np.square(changes))))


def reference_walks(parameterisation: str, extra: dict) -> None:
    """Print the reference's 15-s episode (goal out of reach) and its episode to the 1.70 m goal."""
    from gaitbench_plugins.drake import default_sim_config
    from gaitbench_plugins.drake.simulator import DrakeSimulator

    model = make_gait_model(default_gait_config(parameterisation=parameterisation, **extra))
    trajectory = model.trajectory(model.reference(), SECONDS)
    for goal in (100.0, 1.70):
        sim = DrakeSimulator(default_sim_config(goal_distance=goal, max_seconds=SECONDS))
        episode = sim.run_episode(trajectory)
        print(
            f"{parameterisation:12s} goal {goal:6.2f} m: {episode.termination}, "
            f"{episode.distance:.3f} m in {episode.sim_seconds:.2f} s "
            f"({episode.distance / episode.sim_seconds:.3f} m/s), lateral drift "
            f"{100 * episode.lateral_drift:+.1f} cm, goal time {episode.goal_time}, "
            f"wall {episode.wall_seconds:.2f} s",
            flush=True,
        )


def perturbations(model: Any, samples: int, seed: int) -> dict[str, np.ndarray]:
    """Seeded perturbed chromosomes: Gaussian levels and single-gene uniform redraws."""
    rng = np.random.default_rng(seed)
    layout, reference = model.layout, model.reference()
    width = layout.upper - layout.lower
    sets = {}
    for level in LEVELS:
        noise = rng.normal(size=(samples, layout.size)) * level * width
        sets[f"gauss {100 * level:g}%"] = np.clip(reference + noise, layout.lower, layout.upper)
    single = np.tile(reference, (2 * samples, 1))
    genes = rng.integers(layout.size, size=2 * samples)
    single[np.arange(2 * samples), genes] = rng.uniform(layout.lower[genes], layout.upper[genes])
    sets["single gene"] = single
    sets["_single_genes"] = genes
    return sets


def run(parameterisation: str, samples: int, workers: int, seed: int, extra: dict) -> dict:
    overrides = {"parameterisation": parameterisation, **extra}
    model = make_gait_model(default_gait_config(**overrides))
    sets = perturbations(model, samples, seed)
    genes = sets.pop("_single_genes")
    rows = {}
    with ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(overrides,)) as pool:
        reference = next(pool.map(_episode, [model.reference()]))
        print(f"{parameterisation} reference: {reference} (sim: {_sim_summary()})", flush=True)
        for name, chromosomes in sets.items():
            start = time.perf_counter()
            results = list(pool.map(_episode, chromosomes))
            walked = np.array([r["walked"] for r in results])
            row = {
                "walked": int(walked.sum()),
                "n": len(results),
                "rms_change_rad": _rms_change(model, chromosomes),
                "mean_distance_walkers": float(
                    np.mean([r["distance"] for r in results if r["walked"]] or [np.nan])
                ),
                "median_fall_time": float(
                    np.median([r["fall_time"] for r in results if r["fall_time"]] or [np.nan])
                ),
                "faster_than_reference": int(
                    sum(r["walked"] and r["distance"] > reference["distance"] for r in results)
                ),
            }
            if name == "single gene":
                kinds = np.array(model.layout.kinds)[genes]
                row["walked_by_kind"] = {
                    k: f"{int(walked[kinds == k].sum())}/{int((kinds == k).sum())}"
                    for k in ("poly", "A", "B", "C")
                }
            rows[name] = row
            print(
                f"{parameterisation:12s} {name:12s} walked {row['walked']:3d}/{row['n']:<3d} "
                f"rms change {1e3 * row['rms_change_rad']:7.1f} mrad  "
                f"faster {row['faster_than_reference']:3d}  "
                f"median fall {row['median_fall_time']:4.1f} s"
                f"  ({time.perf_counter() - start:.0f} s)"
                + (f"  by kind {row['walked_by_kind']}" if "walked_by_kind" in row else ""),
                flush=True,
            )
    return {"reference": reference, "rows": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20, help="per Gaussian level (2x single)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--parameterisations", nargs="+", default=["conditioned", "literal"])
    parser.add_argument("--gait", nargs="*", default=[], help="gait overrides, e.g. ramp_seconds=0")
    parser.add_argument("--json", help="also write the results here")
    parser.add_argument("--reference-only", action="store_true", help="only the reference walks")
    args = parser.parse_args()
    extra = {k: yaml.safe_load(v) for k, v in (item.split("=", 1) for item in args.gait)}
    if args.reference_only:
        for parameterisation in args.parameterisations:
            reference_walks(parameterisation, extra)
        return
    results = {
        p: run(p, args.samples, args.workers, args.seed, extra) for p in args.parameterisations
    }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
