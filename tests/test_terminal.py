"""What a user reads in the terminal: the run's summary table, and no third-party INFO lines
unless asked for (``sim.verbose=true``)."""

import numpy as np
import pytest

from gaitbench.progress import FINAL_GAP_FLAG, final_rows
from gaitbench.records import Evaluation, FinalCheck

MLFLOW_INFO = "Creating initial MLflow database tables"


def _table(stderr: str) -> list[str]:
    """The summary table's lines, from its top border to its bottom one."""
    lines = stderr.splitlines()
    top = next(i for i, line in enumerate(lines) if line.startswith("┌"))
    bottom = next(i for i, line in enumerate(lines) if line.startswith("└"))
    return lines[top : bottom + 1]


@pytest.mark.slow
def test_the_summary_of_a_run(cli, quick, tmp_path, store):
    """On a fresh store: no MLflow INFO lines; the table opens on its first row (no empty
    header), counts in words, says where the budget came from and the best gait's true value
    beside its fitness as optimised."""
    out = cli([*quick, f"tracker.tracking_uri={store}", f"output_dir={tmp_path}/out"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert MLFLOW_INFO not in out.stderr and " INFO " not in out.stderr
    table = _table(out.stderr)
    assert table[1].startswith("│ best fitness ")
    text = " ".join(" ".join(line.split("│")) for line in table)
    text = " ".join(text.split())  # the cells' words, in reading order, wrapping undone
    assert "true value cost 2 episodes, " in text
    assert (
        "budget 8 evaluations: optimizer.generations=2 x pop_size 4 "
        "(budget.evaluations=400 not used)" in text
    )
    assert "true value (2 worlds at 1 ms)" in text and " as optimised at 8 ms" in text


@pytest.mark.slow
@pytest.mark.parametrize("verbose", [False, True])
def test_mlflow_info_lines_only_with_sim_verbose(cli, tmp_path, unopened_store, verbose):
    """A sweep opens a fresh store (its first job is then refused, which keeps this short):
    MLflow's INFO lines about creating it show with ``sim.verbose=true`` only."""
    out = cli(
        [
            "--multirun",
            f"sim.verbose={str(verbose).lower()}",
            "gait.step_seconds=0",
            f"tracker.tracking_uri={unopened_store}",
            f"hydra.sweep.dir={tmp_path}/sweep",
        ],
        tmp_path,
    )
    assert out.returncode == 2, out.stderr[-3000:]
    assert (MLFLOW_INFO in out.stderr) == verbose


def _evaluation(fitness: float, termination: str = "timeout") -> Evaluation:
    return Evaluation(
        fitness=fitness,
        termination=termination,
        distance=fitness * 1.7,
        lateral_drift=0.0,
        sim_seconds=12.5,
        wall_seconds=1.0,
    )


@pytest.mark.parametrize(
    "fast,true,words,flagged",
    [
        (0.17, 0.0, "0.1700 below its 0.1700 as optimised at 8 ms", True),
        (0.30, 0.30 + FINAL_GAP_FLAG + 0.001, "0.0510 above its 0.3000 as optimised at 8 ms", True),
        (0.30, 0.28, "0.0200 below its 0.3000 as optimised at 8 ms", False),
        (0.30, 0.30, "as optimised;", False),
    ],
)
def test_the_true_value_row_says_the_gap_in_words(fast, true, words, flagged):
    """The best gait's true value beside its fitness as optimised at the run's 8 ms, in words,
    and flagged (trust the true value) when they differ by more than FINAL_GAP_FLAG."""
    check = FinalCheck(
        time_step=0.001,
        worlds=1,
        chromosomes=[np.zeros(3)],
        fast=[_evaluation(fast)],
        true=[_evaluation(true, "fall" if true == 0 else "timeout")],
        wall_seconds=2.0,
        episodes=1,
    )
    (label, value), episodes = final_rows(check, run_step=0.008)
    assert label == "true value (1 world at 1 ms)"
    assert value.startswith(f"{true:.4f}, ") and words in value
    assert ("8 ms episode misjudged this gait; trust the true value" in value) == flagged
    assert episodes == ("true value cost", "1 episode, 2.0 s")
