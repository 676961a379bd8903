"""What a perturbed world costs per episode, and whether K worlds keep the workers busy.

Per engine, side by side in one process: the start of an episode (load the targets, reset)
in the nominal world and in drawn ``world=perturbed`` worlds (applied to the built model at
reset: Drake's Context and plant, MuJoCo's model fields), against building a new simulator,
which is what a world would cost without the context reset, and a whole nominal episode. Then one
generation of ``--pop`` chromosomes in K worlds (K x pop tasks) through the process evaluator
against the serial one: the parallel efficiency with K = 1 and with K.

    python benchmarks/worlds.py [--seconds 4] [--episodes 6] [--pop 8] [--samples 4]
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


def generation(engine: str, seconds: float, pop: int, samples: int, workers: int) -> None:
    base = [f"sim={engine}", f"sim.max_seconds={seconds}"]
    gait_cfg = compose(base)
    gait = plugins.get("gait_model", gait_cfg.gait.plugin)(gait_cfg.gait)
    population = gait.initial_population(pop, np.random.default_rng(0))
    for k in (1, samples):
        world = ["world=perturbed", f"world.samples={k}", "world.push_time=[0.5,1.5]"]
        cfg = compose([*base, *world])
        worlds = generation_worlds(cfg, 1)
        batch = np.repeat(population, k, axis=0)
        tasks = worlds * pop
        times = {}
        for name in ("serial", "process"):
            evaluator = plugins.get("evaluator", name)(
                compose([*base, *world, f"evaluator={name}", f"evaluator.workers={workers}"])
            )
            try:
                evaluator.evaluate(batch[:workers], tasks[:workers])  # warm: workers build
                start = time.perf_counter()
                evaluator.evaluate(batch, tasks)
                times[name] = time.perf_counter() - start
            finally:
                evaluator.close()
        speedup = times["serial"] / times["process"]
        print(
            f"{engine:7s} K={k}: {len(batch)} tasks, serial {times['serial']:6.2f} s, process "
            f"{times['process']:6.2f} s, efficiency {speedup / workers:.2f} ({workers} workers)"
        )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=4.0)
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--pop", type=int, default=8)
    parser.add_argument("--samples", type=int, default=4)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    for engine in ("mujoco", "drake"):
        per_episode(engine, args.seconds, args.episodes)
    for engine in ("mujoco", "drake"):
        generation(engine, args.seconds, args.pop, args.samples, args.workers)


if __name__ == "__main__":
    main()
