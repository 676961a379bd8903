"""Screen CENIC's point contact: stiffness x Hunt-Crossley dissipation at the step and 4x below.

For each pair of ``sim.point_contact_stiffness`` and ``sim.hunt_crossley_dissipation`` (and
first Drake's defaults, which the keys' null keeps), runs a few gaits of ``fidelity.py``'s set
(the reference walk and the perturbed copies listed in ``--gaits``) for the full 15 s under
``integration_scheme=cenic`` at ``time_step`` and at ``time_step / --divisor``, and prints one
table row per pair: the reference walk's distance at both steps and its error, how many of the
other gaits agree on fall/no-fall, the walkers' largest distance error and how many are within
2 %, and the CPU seconds of the episodes at both steps. The line above the table gives the
reference walk of today's default (discrete SAP) at the fine step: a re-tune that walks far
from it changed the robot, not just the integration. The full criterion is
``fidelity.py --jitter 4`` with the chosen pair.

    python benchmarks/cenic_contact.py [--stiffness 3e4 1e5 5e5 2e6] [--dissipation 10 50 250]
        [--gaits 1 2 4 6 8] [--divisor 4] [sim overrides, e.g. time_step=0.008]
"""

import argparse
import time

from fidelity import DISTANCE_TOLERANCE, SECONDS, perturbed_chromosomes, sim_configs
from gaitbench_plugins.drake import make_simulator
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model


def episodes(cfg, trajectories) -> tuple[list, float]:
    """One episode per trajectory at ``cfg``, and their CPU seconds."""
    simulator = make_simulator(cfg)
    start = time.process_time()
    results = [simulator.run_episode(trajectory) for trajectory in trajectories]
    return results, time.process_time() - start


def relative(coarse, fine) -> float:
    return (coarse.distance - fine.distance) / max(abs(fine.distance), 1e-3)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--stiffness", type=float, nargs="+", default=[3e4, 1e5, 5e5, 2e6])
    parser.add_argument("--dissipation", type=float, nargs="+", default=[10.0, 50.0, 250.0])
    parser.add_argument("--gaits", type=int, nargs="+", default=[1, 2, 4, 6, 8])
    parser.add_argument("--divisor", type=float, default=4.0)
    parser.add_argument("overrides", nargs="*", help="sim settings as key=value")
    args = parser.parse_args()
    overrides = dict(item.split("=", 1) for item in args.overrides)
    gait = make_gait_model(default_gait_config())
    chromosomes = perturbed_chromosomes(gait, max(args.gaits), 0.05, 0)
    picked = [0, *args.gaits]
    trajectories = [gait.trajectory(chromosomes[i], SECONDS) for i in picked]

    _, discrete_fine = sim_configs("drake", args.divisor, overrides)
    (reference,), _ = episodes(discrete_fine, trajectories[:1])
    print(
        f"default discrete SAP at {discrete_fine.time_step} s: reference walk "
        f"{reference.distance:.3f} m ({reference.termination})"
    )
    print(
        f"CENIC at time_step vs time_step / {args.divisor:g}; gaits {picked} of fidelity.py's "
        "set (sigma 0.05, seed 0)"
    )
    print(
        "| stiffness (N/m) | dissipation (s/m) | reference coarse / fine (m) | error | vs discrete "
        "| others fall/no-fall agree | walkers' max error, within 2 % | CPU s coarse / fine |"
    )
    print("|---|---|---|---|---|---|---|---|")
    pairs = [(None, None)] + [(k, d) for k in args.stiffness for d in args.dissipation]
    for stiffness, dissipation in pairs:
        contact = {
            **overrides,
            "integration_scheme": "cenic",
            "point_contact_stiffness": stiffness,
            "hunt_crossley_dissipation": dissipation,
        }
        coarse_cfg, fine_cfg = sim_configs("drake", args.divisor, contact)
        coarse, coarse_cpu = episodes(coarse_cfg, trajectories)
        fine, fine_cpu = episodes(fine_cfg, trajectories)
        agree = sum(a.fell == b.fell for a, b in zip(coarse[1:], fine[1:], strict=True))
        walkers = [
            abs(relative(a, b))
            for a, b in zip(coarse, fine, strict=True)
            if not a.fell and not b.fell
        ]
        within = sum(error <= DISTANCE_TOLERANCE for error in walkers)
        worst = (
            f"{100 * max(walkers):.1f} %, {within}/{len(walkers)} within 2 %"
            if walkers
            else "none walk"
        )
        print(
            f"| {stiffness or 'null'} | {dissipation or 'null'} | {coarse[0].distance:.3f} / "
            f"{fine[0].distance:.3f} | {100 * relative(coarse[0], fine[0]):+.2f} % | "
            f"{100 * (fine[0].distance / reference.distance - 1):+.1f} % | "
            f"{agree}/{len(picked) - 1} | {worst} | {coarse_cpu:.1f} / {fine_cpu:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
