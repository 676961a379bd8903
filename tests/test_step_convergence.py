"""benchmarks/step_convergence.py on a real run in a real MLflow store: every (step, world)
episode of its best gait is written once, a second call adds nothing, and the table compares
each step with the finest."""

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).parents[1] / "benchmarks" / "step_convergence.py"


@pytest.mark.slow
def test_a_stored_runs_best_gait_at_two_steps_in_its_held_out_worlds(cli, tmp_path, store):
    run = cli(
        [
            "sim=mujoco",
            "optimizer.pop_size=4",
            "optimizer.generations=1",
            "sim.max_seconds=1",
            "evaluator=serial",
            "final.worlds=2",
            f"tracker.tracking_uri={store}",
            f"output_dir={tmp_path}/run",
        ],
        tmp_path,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    spec = importlib.util.spec_from_file_location("step_convergence", SCRIPT)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    out = tmp_path / "episodes.jsonl"
    arguments = ["--store", store, "--out", str(out), "--steps", "2,1", "--worlds", "2"]
    script.main(arguments)
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert sorted((r["step_ms"], r["world"]) for r in rows) == [
        (s, w) for s in (1.0, 2.0) for w in (-1, 0, 1)
    ]
    best = json.loads((tmp_path / "run" / "best_chromosome.json").read_text())
    nominal_2ms = next(r for r in rows if (r["step_ms"], r["world"]) == (2.0, -1))
    # The run's own step is 2 ms and its world nominal: its logged best episode again.
    assert nominal_2ms["fitness"] == best["fitness"] == nominal_2ms["logged"]
    script.main(arguments)
    assert len(out.read_text().splitlines()) == 6
    table = script.table(out)
    assert "1 gaits, 2 held-out worlds each" in table
    assert "| 1 | 0 | 100% | +0.000 | 0.000 | 100% |" in table
