"""Cost of the Drake simulator at its default settings, on one core.

Prints the real-time factor of 15-s episodes (standing in the walk-ready posture, and the
gait model's reference walk, run to 15 s without the goal stop), the diagram build time, the
Context reset time, the trajectory update time (first-order-hold B-spline and
UpdateTrajectory) and the resident memory of the process. Episode timings are medians and
bests over ``--repeats``; CPU time is reported beside wall time because other processes on a
shared 2-core machine slow the wall clock.

    python benchmarks/drake_speed.py [--cpu 1] [--repeats 5] [sim overrides, e.g. time_step=0.01]
"""

import argparse
import os
import statistics
import time

import numpy as np
from gaitbench_plugins.drake import default_sim_config
from gaitbench_plugins.drake.simulator import DrakeSimulator
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

from gaitbench.robot import WALK_READY
from gaitbench.trajectory import JointTrajectory

SECONDS = 15.0


def rss_megabytes() -> float:
    """Current resident set size of this process (Linux)."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return float(line.split()[1]) / 1024
    return float("nan")


def standing_trajectory() -> JointTrajectory:
    times = np.arange(0.0, SECONDS + 1e-9, 0.01)
    positions = np.tile(WALK_READY, (times.size, 1))
    return JointTrajectory(times, positions, np.zeros_like(positions), 0.96)


def time_call(function, repeats: int) -> float:
    """Median wall seconds of ``function()``."""
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def episode_speed(simulator: DrakeSimulator, trajectory: JointTrajectory, repeats: int) -> str:
    walls, cpus = [], []
    for _ in range(repeats):
        cpu_start = time.process_time()
        episode = simulator.run_episode(trajectory)
        cpus.append(time.process_time() - cpu_start)
        walls.append(episode.wall_seconds)
    seconds = episode.sim_seconds
    steps = seconds / float(simulator.cfg.time_step)
    return (
        f"{seconds / statistics.median(walls):5.1f}x real time median wall "
        f"(best {seconds / min(walls):5.1f}x, CPU {seconds / statistics.median(cpus):5.1f}x), "
        f"{statistics.median(cpus) / steps * 1e6:4.0f} us CPU per step; {episode.termination}, "
        f"{episode.distance:.3f} m forward, {episode.lateral_drift:+.3f} m lateral"
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cpu", type=int, default=None, help="pin the process to this core")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("overrides", nargs="*", help="sim settings as key=value")
    args = parser.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})

    overrides = {}
    for item in args.overrides:
        key, value = item.split("=", 1)
        overrides[key] = value
    # No goal stop: every episode runs the full 15 s, so the speeds compare like with like.
    cfg = default_sim_config(**{"goal_distance": 1e3, "max_seconds": SECONDS, **overrides})

    rss_before = rss_megabytes()
    simulator = DrakeSimulator(cfg)
    gait = make_gait_model(default_gait_config())
    reference = gait.trajectory(gait.reference(), SECONDS)
    rss_after_build = rss_megabytes()
    build = time_call(lambda: DrakeSimulator(cfg), args.repeats)

    update_seconds = time_call(lambda: simulator.set_trajectory(reference), 20)
    reset_seconds = time_call(lambda: simulator.reset(WALK_READY), 200)

    print(f"settings: {dict(cfg)}")
    print(f"standing : {episode_speed(simulator, standing_trajectory(), args.repeats)}")
    print(f"reference: {episode_speed(simulator, reference, args.repeats)}")
    print(f"diagram build      {build * 1e3:7.2f} ms")
    print(f"context reset      {reset_seconds * 1e3:7.3f} ms")
    print(f"trajectory update  {update_seconds * 1e3:7.2f} ms ({reference.times.size} knots)")
    print(
        f"memory (RSS)       {rss_megabytes():7.1f} MB per process "
        f"({rss_after_build - rss_before:.1f} MB of it for the simulator and gait model)"
    )


if __name__ == "__main__":
    main()
