"""Drake against MuJoCo on the same episode: cost and outcome, each at its default step.

The gait model's reference walk for 15 s (no goal stop) in Drake and in MuJoCo at their
default time steps (8 ms, 2 ms), each also against itself at a 4x smaller step. Prints µs per step
and the real-time factor (median wall and CPU over ``--repeats``; the machine is shared, so
wall time is noisy and CPU time is given beside it), distance, lateral drift and fall.
With ``--perturbed N``, also N copies of the reference with Gaussian noise (``--sigma`` of each
gene's bound width, seed 0) in Drake and MuJoCo at their defaults and in MuJoCo at a 4x
smaller step: how often the engines agree on falling, and how far apart the walkers'
distances are.

    python benchmarks/engines.py [--cpu 1] [--repeats 3] [--seconds 15] [--perturbed 10]
"""

import argparse
import os
import statistics
import time

import numpy as np
from gaitbench_plugins.drake import default_sim_config as drake_config
from gaitbench_plugins.drake.simulator import DrakeSimulator
from gaitbench_plugins.mujoco import default_sim_config as mujoco_config
from gaitbench_plugins.mujoco.simulator import MujocoSimulator
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model


def settings() -> list[tuple]:
    """(label, simulator class, config factory, time step): each engine's default step, then
    4x smaller."""
    rows = []
    for engine, simulator_class, config in (
        ("drake", DrakeSimulator, drake_config),
        ("mujoco", MujocoSimulator, mujoco_config),
    ):
        step = float(config().time_step)
        rows.append((f"{engine} {step * 1e3:g} ms (default)", simulator_class, config, step))
        rows.append((f"{engine} {step * 250:g} ms", simulator_class, config, step / 4))
    return rows


def measure(simulator, trajectory, repeats: int) -> tuple[object, float, float]:
    """The last episode, median wall seconds and median CPU seconds over ``repeats``."""
    walls, cpus = [], []
    for _ in range(repeats):
        cpu_start = time.process_time()
        episode = simulator.run_episode(trajectory)
        cpus.append(time.process_time() - cpu_start)
        walls.append(episode.wall_seconds)
    return episode, statistics.median(walls), statistics.median(cpus)


def perturbed(gait, seconds: float, count: int, sigma: float) -> None:
    """Fall agreement and distance differences of perturbed gaits across engines and steps."""
    rng = np.random.default_rng(0)
    layout = gait.layout
    noise = rng.normal(0.0, sigma, (count, layout.lower.size)) * (layout.upper - layout.lower)
    chromosomes = np.clip(gait.reference() + noise, layout.lower, layout.upper)
    drake_default, _, mujoco_default, mujoco_fine = (row[0] for row in settings())
    simulators = {
        label: simulator_class(config(time_step=step, max_seconds=seconds, goal_distance=100.0))
        for label, simulator_class, config, step in settings()
        if label in (drake_default, mujoco_default, mujoco_fine)
    }
    outcomes = {label: [] for label in simulators}
    for x in chromosomes:
        trajectory = gait.trajectory(x, seconds)
        for label, simulator in simulators.items():
            episode = simulator.run_episode(trajectory)
            outcomes[label].append((episode.fell, episode.distance))
    mujoco = outcomes[mujoco_default]
    print(f"\n{count} perturbed gaits (sigma {sigma}), {mujoco_default} against:")
    print("| against | fall/no-fall agree | walkers' distance difference (median, max abs) |")
    print("|---|---|---|")
    for label in (drake_default, mujoco_fine):
        pairs = list(zip(mujoco, outcomes[label], strict=True))
        agree = sum(a[0] == b[0] for a, b in pairs)
        walkers = [(a[1] - b[1]) / b[1] for a, b in pairs if not (a[0] or b[0]) and b[1] > 0.1]
        summary = (
            f"{np.median(walkers) * 100:+.1f} %, {np.max(np.abs(walkers)) * 100:.1f} %"
            if walkers
            else "no walkers"
        )
        print(f"| {label} | {agree}/{count} | {summary} ({len(walkers)} walkers) |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cpu", type=int, help="pin this process to one core")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--perturbed", type=int, default=0, help="also this many noisy gaits")
    parser.add_argument("--sigma", type=float, default=0.05)
    args = parser.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    gait = make_gait_model(default_gait_config())
    trajectory = gait.trajectory(gait.reference(), args.seconds)
    print(
        "| setting | µs per step (wall / CPU) | × real time (wall / CPU) "
        "| distance | lateral drift | fell |"
    )
    print("|---|---|---|---|---|---|")
    for label, simulator_class, config, time_step in settings():
        simulator = simulator_class(
            config(time_step=time_step, max_seconds=args.seconds, goal_distance=100.0)
        )
        episode, wall, cpu = measure(simulator, trajectory, args.repeats)
        steps = episode.sim_seconds / time_step
        print(
            f"| {label} | {wall / steps * 1e6:.0f} / {cpu / steps * 1e6:.0f} "
            f"| {episode.sim_seconds / wall:.0f} / {episode.sim_seconds / cpu:.0f} "
            f"| {episode.distance:.3f} m | {episode.lateral_drift * 100:+.1f} cm "
            f"| {'yes' if episode.fell else 'no'} |"
        )
    if args.perturbed:
        perturbed(gait, args.seconds, args.perturbed, args.sigma)


if __name__ == "__main__":
    main()
