"""Is the default time step faithful? Default settings against a 4x smaller time step.

Runs the gait model's reference walk and ``--gaits`` perturbed copies of it (Gaussian noise of
``--sigma`` times each gene's bound width, clipped to the bounds, seeded) for the full 15 s
(no goal stop) with the default settings and with ``time_step / 4``. A gait is faithful when
both settings agree on fall/no-fall, and, when it walks, the forward distance differs by at
most 2 % and the lateral drift by at most 2 cm.

    python benchmarks/drake_fidelity.py [--gaits 20] [--sigma 0.1] [--seed 0] [sim overrides]
"""

import argparse

import numpy as np
from gaitbench_plugins.drake import default_sim_config
from gaitbench_plugins.drake.simulator import DrakeSimulator
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

SECONDS = 15.0
DISTANCE_TOLERANCE = 0.02
LATERAL_TOLERANCE = 0.02


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--gaits", type=int, default=20)
    parser.add_argument("--sigma", type=float, default=0.1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("overrides", nargs="*", help="sim settings as key=value")
    args = parser.parse_args()
    overrides = dict(item.split("=", 1) for item in args.overrides)

    coarse_cfg = default_sim_config(**{"goal_distance": 1e3, "max_seconds": SECONDS, **overrides})
    fine_cfg = default_sim_config(**{**coarse_cfg, "time_step": coarse_cfg.time_step / 4})
    coarse, fine = DrakeSimulator(coarse_cfg), DrakeSimulator(fine_cfg)

    gait = make_gait_model(default_gait_config())
    layout, reference = gait.layout, gait.reference()
    rng = np.random.default_rng(args.seed)
    width = layout.upper - layout.lower
    chromosomes = [reference] + [
        np.clip(
            reference + rng.normal(0.0, args.sigma, reference.size) * width,
            layout.lower,
            layout.upper,
        )
        for _ in range(args.gaits)
    ]

    print(f"time step {coarse_cfg.time_step} s vs {fine_cfg.time_step} s, sigma {args.sigma}")
    print(" gait | fell (coarse, fine) | distance coarse / fine (m) | lateral diff | faithful")
    faithful_count, fall_agreements, walkers = 0, 0, 0
    distance_errors = []
    for index, chromosome in enumerate(chromosomes):
        trajectory = gait.trajectory(chromosome, SECONDS)
        a, b = coarse.run_episode(trajectory), fine.run_episode(trajectory)
        same_fall = a.fell == b.fell and "failed" not in (a.termination, b.termination)
        relative = abs(a.distance - b.distance) / max(abs(b.distance), 1e-3)
        lateral = abs(a.lateral_drift - b.lateral_drift)
        walked = same_fall and not b.fell
        faithful = same_fall and (
            not walked or (relative <= DISTANCE_TOLERANCE and lateral <= LATERAL_TOLERANCE)
        )
        fall_agreements += same_fall
        faithful_count += faithful
        if walked:
            walkers += 1
            distance_errors.append((a.distance - b.distance) / b.distance)
        name = "ref " if index == 0 else f"{index:4d}"
        print(
            f" {name} | {str(a.fell):5s} {str(b.fell):5s}         | "
            f"{a.distance:6.3f} / {b.distance:6.3f} ({100 * relative:4.1f} %)   | "
            f"{100 * lateral:5.1f} cm     | {'yes' if faithful else 'NO'}"
        )
    print(
        f"fall/no-fall agree {fall_agreements}/{len(chromosomes)}, faithful "
        f"{faithful_count}/{len(chromosomes)}, {walkers} walk 15 s; distance error of walkers: "
        f"median {100 * np.median(distance_errors) if distance_errors else float('nan'):+.2f} %, "
        f"max |{100 * np.max(np.abs(distance_errors)) if distance_errors else float('nan'):.2f}| %"
    )


if __name__ == "__main__":
    main()
