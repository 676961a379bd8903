"""The sweeper composes each job once and still refuses a bad job before the first one runs."""

from pathlib import Path

import pytest
from omegaconf import OmegaConf


@pytest.mark.slow
def test_a_bad_later_job_stops_the_sweep_before_the_first_job(cli, quick, tmp_path, store):
    """Validation of the whole batch is kept: no job folder, exit status non-zero."""
    out = cli(
        [
            "--multirun",
            "optimizer.pop_size=4,many",
            *quick[1:],
            f"tracker.tracking_uri={store}",
            f"hydra.sweep.dir={tmp_path}/sweep",
        ],
        tmp_path,
    )
    assert out.returncode != 0
    assert "optimizer.pop_size" in out.stderr and "many" in out.stderr
    assert not (tmp_path / "sweep" / "0").exists()


@pytest.mark.slow
def test_each_job_runs_the_config_it_was_validated_with(cli, quick, tmp_path, store):
    """Each job's saved config carries its own overrides and job number (the kept config is
    handed to the right job, once)."""
    out = cli(
        [
            "--multirun",
            "seed=3,4",
            "optimizer=ga1,ga4",
            *quick,
            f"tracker.tracking_uri={store}",
            f"hydra.sweep.dir={tmp_path}/sweep",
        ],
        tmp_path,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    seen = set()
    for job in range(4):
        folder = Path(tmp_path / "sweep" / str(job) / ".hydra")
        config = OmegaConf.load(folder / "config.yaml")
        hydra = OmegaConf.load(folder / "hydra.yaml").hydra
        assert hydra.job.num == job
        assert {f"seed={config.seed}", f"optimizer={config.optimizer.name}"} <= set(
            hydra.overrides.task
        )
        seen.add((config.seed, config.optimizer.name))
    assert seen == {(3, "ga1"), (3, "ga4"), (4, "ga1"), (4, "ga4")}
