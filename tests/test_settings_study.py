"""benchmarks/settings_study.py's table on hand-worked score rows: only complete paired blocks
count, the optimism is as optimised minus true, the paired effect size and the rankings' tau
are those worked out by hand. (Its scoring path is the runs' own true value or
gaitbench.final's pipeline; the study itself is docs/results/settings/.)"""

import argparse
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).parents[1] / "benchmarks" / "settings_study.py"


@pytest.fixture(scope="module")
def study():
    spec = importlib.util.spec_from_file_location("settings_study", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_matched_pairs_rank_biserial_by_hand(study):
    # |d| ranks 1, 2, 3 (zero dropped): R+ = 2 + 3, R- = 1 -> (5 - 1) / 6.
    assert study.rank_biserial(np.array([-0.1, 0.2, 0.0, 0.3])) == pytest.approx(4 / 6)
    assert study.rank_biserial(np.array([0.5, 0.1])) == 1.0


def test_the_table_pairs_seeds_and_ranks_optimisers(study, tmp_path):
    rows = []
    true = {"ga2": 0.5, "ga4": 0.4, "de": 0.3, "resample": 0.2}
    for candidate, shift in (("d8", 0.0), ("d4", 0.1)):
        for optimizer, value in true.items():
            for seed in (0, 1, 2):
                rows.append(
                    {
                        "candidate": candidate,
                        "optimizer": optimizer,
                        "seed": seed,
                        "true": value + shift + 0.01 * seed,
                        "survival": 1.0,
                        # as optimised: the reverse order under d4, the same under d8
                        "as_optimised": (value if candidate == "d8" else 1 - value) + 0.2,
                        "core_seconds": 100.0 * (2 if candidate == "d4" else 1),
                        "anytime": [[1.0, 0.1], [2.0, 0.2]],
                    }
                )
    # seed 3 of d4 has one optimiser only: not a complete block, left out everywhere
    rows.append({**rows[-1], "seed": 3, "true": 9.0})
    path = tmp_path / "scores.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    args = argparse.Namespace(
        scores=str(path), seeds=None, figure=str(tmp_path / "f.png"), pairs=None
    )
    text = study.table(args)
    assert study.complete_seeds(rows, "d4", list(true)) == [0, 1, 2]
    line = next(x for x in text.splitlines() if x.startswith("| Drake 8 ms (default) | ga2 |"))
    # mean true 0.51, optimism 0.7 - 0.51, 100 core-s, 0.51 / (100/3600) per core-hour
    assert "| 3 | 0.510 [" in line and "| +0.190 | 100 | 18.4 |" in line
    taus = {x.split("|")[1].strip(): x for x in text.splitlines() if "ga2 > ga4 > de" in x}
    assert taus["Drake 8 ms (default)"].split("|")[4].strip() == "+1.00"
    assert taus["Drake 4 ms"].split("|")[4].strip() == "-1.00"
    pooled = next(
        x for x in text.splitlines() if x.startswith("| Drake 4 ms | Drake 8 ms (default) | all |")
    )
    assert "| 12 | +0.100 | +0.100 |" in pooled and "| +1.00 |" in pooled
    assert "| 2.00x |" in pooled
    # A declared comparison the other way round: the baseline's side of every pair.
    args.pairs = "d8:d4"
    reverse = next(
        x
        for x in study.table(args).splitlines()
        if x.startswith("| Drake 8 ms (default) | Drake 4 ms | all |")
    )
    assert "| 12 | -0.100 | -0.100 |" in reverse and "| 0.50x |" in reverse
    assert (tmp_path / "f.png").stat().st_size > 0
