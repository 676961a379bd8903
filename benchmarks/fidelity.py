"""Is a simulator's time step faithful? Its default settings against a 4x smaller time step.

Runs the gait model's reference walk and ``--gaits`` perturbed copies of it (Gaussian noise of
``--sigma`` times each gene's bound width, clipped to the bounds, seeded) for the full 15 s
(no goal stop) at the engine's settings and at ``time_step / --divisor``. The issue's
criterion: both steps agree on fall/no-fall, and for a gait that walks the 15 s the forward
distances differ by at most 2 %. Lateral drift is printed beside it, not judged.

Some gaits are chaotic: nudging their genes by a millionth of the bound width flips whether
they fall, or moves their distance by more than 2 %, at any step size. ``--jitter N`` runs N
such nudged copies at the fine step and marks a gait "sensitive" when they disagree; the
summary then also gives the criterion on the gaits that are not.

    python benchmarks/fidelity.py [--sim drake|mujoco] [--gaits 20] [--sigma 0.05] [--seed 0]
        [--divisor 4] [--jitter 4] [--jobs 2] [sim overrides, e.g. time_step=0.004]
"""

import argparse
import importlib
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

SECONDS = 15.0
DISTANCE_TOLERANCE = 0.02
JITTER = 1e-6


def perturbed_chromosomes(gait, count: int, sigma: float, seed: int) -> list[np.ndarray]:
    """The reference chromosome first, then ``count`` seeded Gaussian perturbations of it."""
    layout, reference = gait.layout, gait.reference()
    rng = np.random.default_rng(seed)
    width = layout.upper - layout.lower
    noise = [rng.normal(0.0, sigma, reference.size) * width for _ in range(count)]
    return [reference] + [np.clip(reference + n, layout.lower, layout.upper) for n in noise]


def sim_configs(sim: str, divisor: float, overrides: dict) -> tuple:
    """The coarse (engine default plus overrides) and fine sim configs."""
    plugin = importlib.import_module(f"gaitbench_plugins.{sim}")
    coarse = plugin.default_sim_config(
        **{"goal_distance": 1e3, "max_seconds": SECONDS, **overrides}
    )
    fine_overrides = {"time_step": coarse.time_step / divisor}
    if sim == "mujoco":
        # MuJoCo refuses a contact time constant below two steps: keep the coarse one.
        fine_overrides["solref_timeconst"] = coarse.solref_timeconst
    return coarse, plugin.default_sim_config(**{**coarse, **fine_overrides})


_worker: dict = {}


def start_worker(sim: str, divisor: float, overrides: dict) -> None:
    """Build the gait model and both simulators once per process."""
    plugin = importlib.import_module(f"gaitbench_plugins.{sim}")
    coarse_cfg, fine_cfg = sim_configs(sim, divisor, overrides)
    _worker["gait"] = make_gait_model(default_gait_config())
    _worker["coarse"] = plugin.make_simulator(coarse_cfg)
    _worker["fine"] = plugin.make_simulator(fine_cfg)


def compare(job: tuple[np.ndarray, int, int]) -> tuple:
    """Coarse and fine episodes of one chromosome, and fine episodes of ``jitter`` nudges of it."""
    chromosome, jitter, seed = job
    gait = _worker["gait"]
    width = gait.layout.upper - gait.layout.lower
    coarse = _worker["coarse"].run_episode(gait.trajectory(chromosome, SECONDS))
    fine = _worker["fine"].run_episode(gait.trajectory(chromosome, SECONDS))
    rng = np.random.default_rng(seed)
    nudged = [
        _worker["fine"].run_episode(
            gait.trajectory(chromosome + rng.normal(0.0, JITTER, chromosome.size) * width, SECONDS)
        )
        for _ in range(jitter)
    ]
    return coarse, fine, nudged


def is_sensitive(fine, nudged) -> bool:
    """Nudged copies disagree with the gait on falling, or spread its distance beyond 2 %."""
    if any(episode.fell != fine.fell for episode in nudged):
        return True
    if fine.fell or not nudged:
        return False
    distances = np.array([fine.distance] + [episode.distance for episode in nudged])
    return (distances.max() - distances.min()) / abs(fine.distance) > DISTANCE_TOLERANCE


def summary(rows: list[tuple], label: str) -> str:
    """The criterion over ``rows`` of (same_fall, walked, signed distance error, lateral
    difference, faithful)."""
    if not rows:
        return f"{label}: none"
    walked = [row for row in rows if row[1]]
    text = (
        f"{label}: fall/no-fall agree {sum(row[0] for row in rows)}/{len(rows)}; "
        f"{len(walked)} walk 15 s in both"
    )
    if walked:
        errors = 100 * np.array([row[2] for row in walked])
        within = int(np.sum(np.abs(errors) <= 100 * DISTANCE_TOLERANCE))
        lateral = 100 * np.median([row[3] for row in walked])
        text += (
            f", distance error median {np.median(errors):+.2f} %, max "
            f"{np.abs(errors).max():.2f} %, within 2 %: {within}/{len(walked)}; "
            f"lateral difference median {lateral:.1f} cm"
        )
    return text + f"; faithful {sum(row[4] for row in rows)}/{len(rows)}"


def verdict(rows: list[tuple]) -> str:
    """The faithful-step criterion (docs/simulator.md) on the reference and the gaits that are
    not sensitive: fall/no-fall agrees on >= 95 %, walkers' distance is within 2 % on >= 80 %
    and within 5 % on all."""
    agree = sum(row[0] for row in rows)
    errors = np.abs([row[2] for row in rows if row[1]])
    within2 = int(np.sum(errors <= DISTANCE_TOLERANCE))
    within5 = int(np.sum(errors <= 0.05))
    met = agree >= 0.95 * len(rows) and within2 >= 0.8 * errors.size and within5 == errors.size
    return (
        f"criterion on the reference and the gaits not sensitive ({len(rows)}): fall/no-fall "
        f"{agree}/{len(rows)} (>= 95 %), walkers within 2 % {within2}/{errors.size} (>= 80 %), "
        f"within 5 % {within5}/{errors.size} (all): {'FAITHFUL' if met else 'not faithful'}"
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sim", choices=("drake", "mujoco"), default="drake")
    parser.add_argument("--gaits", type=int, default=20)
    parser.add_argument("--sigma", type=float, default=0.05)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--divisor", type=float, default=4.0)
    parser.add_argument("--jitter", type=int, default=4, help="nudged fine runs per gait")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument("overrides", nargs="*", help="sim settings as key=value")
    args = parser.parse_args()
    overrides = dict(item.split("=", 1) for item in args.overrides)
    coarse_cfg, fine_cfg = sim_configs(args.sim, args.divisor, overrides)
    chromosomes = perturbed_chromosomes(
        make_gait_model(default_gait_config()), args.gaits, args.sigma, args.seed
    )
    jobs = [(c, args.jitter, args.seed + 1 + i) for i, c in enumerate(chromosomes)]
    with ProcessPoolExecutor(
        args.jobs, initializer=start_worker, initargs=(args.sim, args.divisor, overrides)
    ) as pool:
        results = list(pool.map(compare, jobs))

    print(
        f"{args.sim}: time step {coarse_cfg.time_step} s vs {fine_cfg.time_step} s, "
        f"sigma {args.sigma}, seed {args.seed}, {args.jitter} nudges of {JITTER:g} per gait"
    )
    print(
        " gait | fell (coarse, fine) | distance coarse / fine (m) | lateral diff | sensitive "
        "| faithful"
    )
    rows, robust_rows, sensitive_of = [], [], []
    for index, (a, b, nudged) in enumerate(results):
        same_fall = a.fell == b.fell and "failed" not in (a.termination, b.termination)
        signed = (a.distance - b.distance) / max(abs(b.distance), 1e-3)
        relative = abs(signed)
        lateral = abs(a.lateral_drift - b.lateral_drift)
        walked = same_fall and not b.fell
        faithful = same_fall and (not walked or relative <= DISTANCE_TOLERANCE)
        sensitive = is_sensitive(b, nudged)
        sensitive_of.append(sensitive)
        row = (same_fall, walked, signed, lateral, faithful)
        rows.append(row)
        if not sensitive:
            robust_rows.append(row)
        name = "ref " if index == 0 else f"{index:4d}"
        print(
            f" {name} | {str(a.fell):5s} {str(b.fell):5s}         | "
            f"{a.distance:6.3f} / {b.distance:6.3f} ({100 * relative:5.1f} %)  | "
            f"{100 * lateral:5.1f} cm     | {'yes' if sensitive else 'no ':9s} | "
            f"{'yes' if faithful else 'NO'}"
        )
    print(summary(rows, f"all {len(rows)} gaits"))
    if args.jitter:
        print(summary(robust_rows, f"{len(robust_rows)} gaits not sensitive"))
        judged = [row for index, row in enumerate(rows) if index == 0 or not sensitive_of[index]]
        print(verdict(judged))
        for index, (_, fine, nudged) in enumerate(results):
            if sensitive_of[index]:
                falls = sum(e.fell for e in [fine, *nudged])
                print(
                    f"sensitive gait {index}: {falls}/{len(nudged) + 1} fine copies fall; "
                    f"coarse {'falls' if results[index][0].fell else 'walks'}"
                )


if __name__ == "__main__":
    main()
