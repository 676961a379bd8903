"""docs/img/replay.png from the current code: the reference gait's walk to the goal, rendered
as ``python -m gaitbench replay`` renders a run's best gait, opened near its end
(``replay.html#t=<seconds>``) in headless Chromium with the flags docs/replay.md gives.

    python docs/img/replay_screenshot.py [seconds]    # default 11: the goal line in view
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
HERE = Path(__file__).parent
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--window-size=1200,650",
    "--timeout=6000",
]


def main(argv: list[str]) -> None:
    from gaitbench import replay
    from gaitbench.config import compose
    from gaitbench.evaluation import EvaluationPipeline

    seconds = float(argv[0]) if argv else 11.0
    cfg = compose(["optimizer.name=reference"])  # the caption names the gait: no optimiser made it
    chromosome = EvaluationPipeline(cfg).gait.reference()
    with tempfile.TemporaryDirectory() as folder:
        rendered = replay.render(cfg, chromosome, Path(folder), joints=False)
        out = HERE / "replay.png"
        subprocess.run(
            [
                CHROMIUM,
                *FLAGS,
                f"--user-data-dir={Path(folder) / 'profile'}",
                f"--screenshot={out}",
                f"{rendered.html.as_uri()}#t={seconds:g}",
            ],
            check=True,
            capture_output=True,
        )
    print(f"{out}: the reference gait at {seconds:g} s of {rendered.evaluation.sim_seconds:.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
