"""How long the poly_tfs gait model takes to turn a chromosome into 15 s of joint targets
(CPU time; it is vectorised and should stay far below an episode's wall time, about a second).
Moved out of the tests: a timing is a figure to watch, not a pass/fail assertion."""

import statistics
import time

from gaitbench_plugins.poly_tfs import default_gait_config, make_gait_model


def main(repeats: int = 10) -> None:
    model = make_gait_model(default_gait_config())
    model.trajectory(model.reference(), 15.0)  # warm-up: the first call builds caches
    times = []
    for _ in range(repeats):
        start = time.process_time()
        model.trajectory(model.reference(), 15.0)
        times.append(time.process_time() - start)
    print(
        f"trajectory(reference, 15 s): median {1000 * statistics.median(times):.1f} ms CPU "
        f"(min {1000 * min(times):.1f}, max {1000 * max(times):.1f}, n={repeats})"
    )


if __name__ == "__main__":
    main()
