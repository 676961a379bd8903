"""``python -m gaitbench rescore DIR --out NEW [key=value ...]``: an archive's results scored by
their true value.

Runs made before the true value existed (or at another step) carry only their value as
optimised. This scores each archived run's best gait as a run now does at its end
(:func:`gaitbench.final.score`: the mean fitness and survival share over the run's held-out
worlds, ``final.*``, at ``sim.final_time_step``), with today's defaults for those keys unless
overridden, and writes a copy of the archive whose runs carry the ``true/*`` metrics, so that
``gaitbench report NEW`` ranks by them. The manifest names the command and the versions that
scored them. Exit 0, or 2 on a user error.
"""

from __future__ import annotations

import argparse
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from gaitbench.commands import ArgumentParser, fail, plural

#: The keys of a run's config that say how its true value is scored: taken from today's
#: defaults (or the overrides), not from the archived config.
TRUE_VALUE_KEYS = ("final", "sim.final_time_step")


def _parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(
        prog="python -m gaitbench rescore",
        description="Score every archived run's best gait by its true value (held-out worlds "
        "at the converged step); write a copy of the archive that carries them.",
    )
    parser.add_argument("archive", type=Path, help="an archive folder (gaitbench archive)")
    parser.add_argument("--out", type=Path, required=True, help="the new archive's folder")
    parser.add_argument(
        "overrides",
        nargs="*",
        metavar="key=value",
        help="of final.* and sim.final_time_step (default: today's, e.g. final.worlds=8)",
    )
    return parser


def scoring_config(config: dict, overrides: list[str]) -> Any:
    """The archived run's ``config`` with today's true-value keys for its simulator (their
    defaults, then ``overrides``), as the run would have them were it run now."""
    from omegaconf import OmegaConf

    from gaitbench.config import compose, upgraded_run_config

    cfg = upgraded_run_config(OmegaConf.create(config))
    today = compose([f"sim={cfg.sim.plugin}", *overrides])
    for key in TRUE_VALUE_KEYS:
        OmegaConf.update(cfg, key, OmegaConf.select(today, key), merge=False)
    return cfg


def _check(overrides: list[str]) -> None:
    for override in overrides:
        key = override.split("=", 1)[0]
        if "=" not in override or not key.startswith(("final.", "sim.final_time_step")):
            fail(
                "rescore",
                f"{override!r}: give key=value of final.* or sim.final_time_step "
                "(the keys that say how a true value is scored)",
            )


def main(argv: list[str] | None = None) -> None:
    """Score each run, then write the new archive."""
    import numpy as np

    from gaitbench import versions
    from gaitbench.archive import ArchiveStore, command_line, with_metrics
    from gaitbench.final import score
    from gaitbench.results import schema
    from gaitbench.results.store import StoreError

    args = _parser().parse_intermixed_args(argv)
    _check(args.overrides)
    try:
        archive = ArchiveStore(args.archive)
    except StoreError as error:
        fail("rescore", error)
    if args.out.resolve() == archive.folder:
        fail("rescore", f"--out {args.out}: give a new folder; the archive itself stays as it is")
    records = archive.records()
    scored_by = versions.of_run()
    started = time.perf_counter()
    metrics: dict[str, dict[str, float]] = {}
    for number, (run_id, record) in enumerate(records.items(), start=1):
        cfg = scoring_config(archive.config(run_id), args.overrides)
        if cfg.sim.final_time_step is None:
            fail("rescore", "sim.final_time_step=null: a true value needs a step")
        genes = archive.genes(run_id)
        best = np.array([genes[name] for name in _gene_names(cfg)])
        check = score(cfg, [best], [])
        metrics[run_id] = schema.true_metrics(check)
        print(
            f"[{number}/{len(records)}] {record.optimizer} seed {record.seed}: "
            f"{record.metric(schema.FINAL_BEST):.4f} as optimised, "
            f"{metrics[run_id][schema.TRUE_FITNESS]:.4f} true ({check.worlds} worlds at "
            f"{check.time_step * 1e3:g} ms, {check.wall_seconds:.1f} s)",
            flush=True,
        )
    step = {
        "command": command_line(["rescore", *(argv if argv is not None else [])]),
        "created": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "metrics": sorted({name for values in metrics.values() for name in values}),
        "versions": scored_by,
        "seconds": round(time.perf_counter() - started, 1),
    }
    with_metrics(archive.folder, args.out, metrics, step)
    print(f"{plural(len(metrics), 'run')} scored by their true value: {args.out}")


def _gene_names(cfg: Any) -> list[str]:
    """The gene order of the run's gait model."""
    from gaitbench import plugins

    return list(plugins.get("gait_model", cfg.gait.plugin)(cfg.gait).layout.names)
