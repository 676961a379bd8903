"""What a perturbed world costs per episode, and whether K worlds keep the workers busy.

Per engine, side by side in one process: the start of an episode (load the targets, reset)
in the nominal world and in drawn ``world=perturbed`` worlds (applied to the built model at
reset: Drake's Context and plant, MuJoCo's model fields), against building a new simulator,
which is what a world would cost without the context reset, and a whole nominal episode. Then one
generation of ``--pop`` chromosomes in K worlds (K x pop tasks) through the process evaluator
against the serial one: the parallel efficiency (serial time / (workers x process time)) with
K = 1 and with K, the median of ``--repeats``, for two populations: ``random`` (a first
generation: most fall within a second, so the hand-over weighs) and ``walking`` (the reference
gait nudged by 0.1 % of each gene's range: a late generation whose episodes run their length).

    python benchmarks/worlds.py [--seconds 4] [--episodes 6] [--pop 8] [--samples 4] [--repeats 3]
"""

import argparse
import time

import numpy as np

from gaitbench import plugins
from gaitbench.config import compose
from gaitbench.evaluation import EvaluationPipeline
from gaitbench.run import generation_worlds
from gaitbench.world import NOMINAL


def per_episode(engine: str, seconds: float, episodes: int) -> None:
    """The cost a world adds to an episode's start (load + reset) against a rebuild."""
    from gaitbench.robot import LEG_JOINTS
    from gaitbench.simulation import stop_times

    cfg = compose([f"sim={engine}", f"sim.max_seconds={seconds}", "world=perturbed"])
    pipeline = EvaluationPipeline(cfg)
    simulator = pipeline.simulator
    x = pipeline.gait.reference()
    trajectory = pipeline.gait.trajectory(x, seconds).in_order(LEG_JOINTS)
    stops = stop_times(seconds, float(cfg.sim.path_rate), trajectory.cycle_seconds)
    worlds = generation_worlds(cfg, 1)

    def start(world) -> None:
        simulator.world = world
        simulator.load(trajectory, stops)
        simulator.reset(world.start_posture(trajectory.positions[0]))

    def timed(run) -> float:
        begin = time.perf_counter()
        for i in range(episodes):
            run(worlds[i % len(worlds)])
        return (time.perf_counter() - begin) / episodes

    start(NOMINAL)  # warm
    nominal = timed(lambda world: start(NOMINAL))
    perturbed = timed(start)
    rebuild = timed(lambda world: plugins.get("simulator", engine)(cfg.sim))
    whole = timed(lambda world: pipeline.episode(x, NOMINAL))
    print(
        f"{engine:7s} episode start: nominal {nominal * 1e3:6.2f} ms, in a perturbed world "
        f"{perturbed * 1e3:6.2f} ms; a rebuild {rebuild * 1e3:7.1f} ms; a whole nominal "
        f"{seconds:g}-s episode {whole * 1e3:7.1f} ms"
    )


def populations(engine: str, seconds: float, pop: int) -> dict[str, np.ndarray]:
    cfg = compose([f"sim={engine}", f"sim.max_seconds={seconds}"])
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    rng = np.random.default_rng(0)
    spread = 1e-3 * (gait.layout.upper - gait.layout.lower)
    walking = gait.reference() + rng.normal(0.0, 1.0, (pop, spread.size)) * spread
    return {
        "random": gait.initial_population(pop, rng),
        "walking": np.clip(walking, gait.layout.lower, gait.layout.upper),
    }


def generation(
    engine: str, seconds: float, pop: int, samples: int, workers: int, repeats: int
) -> None:
    base = [f"sim={engine}", f"sim.max_seconds={seconds}"]
    for kind, population in populations(engine, seconds, pop).items():
        for k in (1, samples):
            world = ["world=perturbed", f"world.samples={k}", "world.push_time=[0.5,1.5]"]
            cfg = compose([*base, *world])
            batch = np.repeat(population, k, axis=0)
            tasks = generation_worlds(cfg, 1) * pop
            times: dict[str, list[float]] = {"serial": [], "process": []}
            for name in times:
                evaluator = plugins.get("evaluator", name)(
                    compose([*base, *world, f"evaluator={name}", f"evaluator.workers={workers}"])
                )
                try:
                    evaluator.evaluate(batch[:workers], tasks[:workers])  # warm: workers build
                    for _ in range(repeats):
                        start = time.perf_counter()
                        evaluator.evaluate(batch, tasks)
                        times[name].append(time.perf_counter() - start)
                finally:
                    evaluator.close()
            serial, process = (float(np.median(times[n])) for n in ("serial", "process"))
            print(
                f"{engine:7s} {kind:7s} K={k}: {len(batch):3d} tasks, serial {serial:6.2f} s, "
                f"process {process:6.2f} s, efficiency {serial / process / workers:.2f} "
                f"({workers} workers, median of {repeats})",
                flush=True,
            )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=4.0)
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--pop", type=int, default=8)
    parser.add_argument("--samples", type=int, default=4)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    for engine in ("mujoco", "drake"):
        per_episode(engine, args.seconds, args.episodes)
    for engine in ("mujoco", "drake"):
        generation(engine, args.seconds, args.pop, args.samples, args.workers, args.repeats)


if __name__ == "__main__":
    main()
