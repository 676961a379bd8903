"""Cost of the Drake simulator at its default settings, on one core.

Prints the real-time factor of 15-s episodes (standing in the walk-ready posture, and the
gait model's reference walk, run to 15 s without the goal stop), the diagram build time, the
Context reset time, the trajectory update time (first-order-hold B-spline and
UpdateTrajectory) and the resident memory of the process. Episode timings are medians and
bests over ``--repeats``; CPU time is reported beside wall time because other processes on a
shared 2-core machine slow the wall clock.

``--compare`` instead measures today's default and each per-core speed candidate
(``servo=spring_damper``, ``integration_scheme=cenic``) side by side in this one process: the
reference walk's CPU time per candidate, the candidates taken in turn within every repeat so
that they share the VM's phase; ``--candidate key=value,key=value`` adds one (e.g. CENIC with
re-tuned contact), once per use. ``--callgrind N`` adds, per candidate, valgrind's instruction
count per step over N steps of walking (after 2 s of it; valgrind must be on PATH), which
does not depend on the phase.

    python benchmarks/drake_speed.py [--cpu 1] [--repeats 5] [sim overrides, e.g. time_step=0.01]
    python benchmarks/drake_speed.py --compare [--callgrind 25] [--cpu 1] [--repeats 5]
        [--candidate integration_scheme=cenic,point_contact_stiffness=1e5]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from gaitbench_plugins.drake import default_sim_config
from gaitbench_plugins.drake.simulator import DrakeSimulator
from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model

from gaitbench.robot import WALK_READY
from gaitbench.trajectory import JointTrajectory

SECONDS = 15.0
#: Drake's per-core speed candidates beside today's default, as sim overrides.
CANDIDATES = {
    "default (pd_constraint, discrete SAP)": {},
    "servo=spring_damper": {"servo": "spring_damper"},
    "integration_scheme=cenic": {"integration_scheme": "cenic"},
}
#: Walking time (s) before the instructions of ``--callgrind`` steps are counted.
WARM_SECONDS = 2.0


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


def walking_config(overrides: dict):
    """The sim config without the goal stop: every episode runs the full 15 s."""
    return default_sim_config(**{"goal_distance": 1e3, "max_seconds": SECONDS, **overrides})


def compare(repeats: int, candidates: dict[str, dict]) -> None:
    """The reference walk's CPU cost per candidate, side by side, one candidate after the
    other within each repeat."""
    gait = make_gait_model(default_gait_config())
    reference = gait.trajectory(gait.reference(), SECONDS)
    simulators = {name: DrakeSimulator(walking_config(o)) for name, o in candidates.items()}
    cpus: dict[str, list[float]] = {name: [] for name in candidates}
    episodes = {}
    for _ in range(repeats):
        for name, simulator in simulators.items():
            start = time.process_time()
            episodes[name] = simulator.run_episode(reference)
            cpus[name].append(time.process_time() - start)
    base = statistics.median(next(iter(cpus.values())))
    print(f"reference walk, {SECONDS:g} s, median CPU of {repeats} interleaved repeats:")
    print("| candidate | x real time per core | us CPU per step | vs default | distance |")
    print("|---|---|---|---|---|")
    for name, simulator in simulators.items():
        cpu = statistics.median(cpus[name])
        steps = SECONDS / float(simulator.cfg.time_step)
        print(
            f"| {name} | {SECONDS / cpu:.1f} | {cpu / steps * 1e6:.0f} | "
            f"{100 * (base / cpu - 1):+.0f} % | {episodes[name].distance:.3f} m |"
        )


def walk_steps(steps: int, overrides: dict) -> None:
    """Walk the reference gait for WARM_SECONDS and then ``steps`` steps more."""
    simulator = DrakeSimulator(walking_config(overrides))
    gait = make_gait_model(default_gait_config())
    reference = gait.trajectory(gait.reference(), SECONDS)
    simulator.set_trajectory(reference)
    simulator.reset(reference.positions[0])
    simulator.simulator.AdvanceTo(WARM_SECONDS)
    if steps:  # CENIC aborts on an AdvanceTo that goes nowhere
        simulator.simulator.AdvanceTo(WARM_SECONDS + steps * float(simulator.cfg.time_step))


def counted_instructions(steps: int, overrides: dict) -> int:
    """Instructions callgrind counts inside Simulator::AdvanceTo for ``walk_steps(steps)``."""
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "callgrind.out"
        command = [
            "valgrind",
            "--tool=callgrind",
            "--collect-atstart=no",
            "--toggle-collect=*Simulator*AdvanceTo*",
            f"--callgrind-out-file={out}",
            sys.executable,
            __file__,
            "--walk-steps",
            str(steps),
            *(f"{key}={value}" for key, value in overrides.items()),
        ]
        subprocess.run(command, check=True, capture_output=True)
        (total,) = [line for line in out.read_text().splitlines() if line.startswith("summary:")]
        return int(total.split()[1])


def callgrind(steps: int, candidates: dict[str, dict]) -> None:
    """Instructions per walking step of each candidate: the count of WARM_SECONDS of walking
    and ``steps`` more, minus that of WARM_SECONDS alone (the episode is deterministic), over
    ``steps``. Two valgrind processes at a time."""
    jobs = [(n, overrides) for overrides in candidates.values() for n in (0, steps)]
    with ThreadPoolExecutor(2) as pool:
        counts = list(pool.map(lambda job: counted_instructions(*job), jobs))
    print(f"callgrind, instructions per step over {steps} steps after {WARM_SECONDS:g} s walking:")
    print("| candidate | instructions per step (M) | vs default |")
    print("|---|---|---|")
    base = None
    for index, name in enumerate(candidates):
        per_step = (counts[2 * index + 1] - counts[2 * index]) / steps
        base = base or per_step
        print(f"| {name} | {per_step / 1e6:.2f} | {100 * (base / per_step - 1):+.0f} % |")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cpu", type=int, default=None, help="pin the process to this core")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--compare", action="store_true", help="the candidates side by side")
    parser.add_argument("--callgrind", type=int, default=0, help="with --compare: steps to count")
    parser.add_argument(
        "--candidate",
        action="append",
        default=[],
        help="with --compare: one more candidate, as key=value,key=value sim overrides",
    )
    parser.add_argument("--walk-steps", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("overrides", nargs="*", help="sim settings as key=value")
    args = parser.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})

    overrides = {}
    for item in args.overrides:
        key, value = item.split("=", 1)
        overrides[key] = value
    if args.walk_steps is not None:
        walk_steps(args.walk_steps, overrides)
        return
    if args.compare:
        candidates = dict(CANDIDATES)
        for extra in args.candidate:
            candidates[extra.replace(",", " ")] = dict(i.split("=", 1) for i in extra.split(","))
        compare(args.repeats, candidates)
        if args.callgrind:
            callgrind(args.callgrind, candidates)
        return
    cfg = walking_config(overrides)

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
