"""How long `python -m gaitbench --help` takes (target <= 1.5 s: heavy imports are lazy)."""

import statistics
import subprocess
import sys
import time


def main(repeats: int = 5) -> None:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "gaitbench", "--help"], check=True, capture_output=True
        )
        times.append(time.perf_counter() - start)
    print(
        f"python -m gaitbench --help: median {statistics.median(times):.2f} s "
        f"(min {min(times):.2f}, max {max(times):.2f}, n={repeats})"
    )


if __name__ == "__main__":
    main()
