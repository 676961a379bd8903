"""``python -m gaitbench verify DIR --runs K``: does an archive still hold on this machine?

Re-runs K of the archive's runs, drawn reproducibly (``--seed``), from the configs they ran
with, and compares what they find with what was recorded: every final metric but the wall
clocks, every evaluation's fitness and termination, the best chromosome; bit for bit. Prints
each difference and by how much, and the versions recorded beside this machine's
(docs/archive.md). Exit 0 if all are identical, 1 if any differ, 2 on a user error.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from gaitbench.commands import fail


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: give a whole number of runs, at least 1")
    return value


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m gaitbench verify",
        description="Re-run archived runs and compare them with the record, bit for bit.",
    )
    parser.add_argument("archive", type=Path, help="an archive folder (gaitbench archive)")
    parser.add_argument("--runs", type=_positive, default=1, help="how many runs (default 1)")
    parser.add_argument("--seed", type=int, default=0, help="draws the runs (default 0)")
    return parser


def drawn(run_ids: list[str], count: int, seed: int) -> list[str]:
    """``count`` of ``run_ids`` (all if fewer), the same for the same seed, in id order."""
    ids = sorted(run_ids)
    picked = np.random.default_rng(seed).choice(len(ids), size=min(count, len(ids)), replace=False)
    return [ids[i] for i in sorted(picked)]


def _timed(name: str) -> bool:
    """A metric that measures the machine, not the run: never compared."""
    return name.startswith("time/") or name.endswith("wall_seconds")


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def compare(record: Any, genes: dict[str, float], result: Any, names: list[str]) -> list[str]:
    """What differs between an archived run (its record and best genes) and its re-run
    (``result``, a RunResult, whose genes are named ``names``), one line per field."""
    from gaitbench.results import schema

    out = []
    found = schema.summary_metrics(result)
    for name in sorted(set(found) & set(record.final)):
        was, now = record.final[name], found[name]
        if not _timed(name) and not _same(was, now):
            out.append(f"{name}: {was!r} recorded, {now!r} here (difference {now - was:+.3g})")
    was_rows = sorted(record.evaluations, key=lambda r: r["chromosome_id"])
    now_rows = [schema.evaluation_row(e) for e in result.evaluations]
    if len(was_rows) != len(now_rows):
        out.append(f"evaluations: {len(was_rows)} recorded, {len(now_rows)} here")
    pairs = list(zip(was_rows, now_rows, strict=False))
    differ = [i for i, (a, b) in enumerate(pairs) if not _same(a["fitness"], b["fitness"])]
    if differ:
        largest = max(abs(pairs[i][1]["fitness"] - pairs[i][0]["fitness"]) for i in differ)
        out.append(
            f"evaluations: {len(differ)} of {len(pairs)} fitness values differ, the first at "
            f"chromosome_id {differ[0]}, largest |difference| {largest:.3g}"
        )
    ended = sum(a["termination"] != b["termination"] for a, b in pairs)
    if ended:
        out.append(f"evaluations: {ended} of {len(pairs)} end differently (termination)")
    now_genes = dict(zip(names, map(float, result.best_chromosome), strict=True))
    moved = {n: abs(now_genes.get(n, math.nan) - v) for n, v in genes.items()}
    moved = {n: d for n, d in moved.items() if d != 0}
    if moved:
        out.append(
            f"best chromosome: {len(moved)} of {len(genes)} genes differ, largest "
            f"|difference| {max(moved.values()):.3g} ({max(moved, key=lambda n: moved[n])})"
        )
    return out


def rerun(config: dict, folder: Path, name: str) -> tuple[Any, list[str], dict[str, str]]:
    """The run of ``config`` again, tracked into a throwaway store in ``folder`` (its files in
    ``folder/name``): its
    RunResult, its gene names and the versions it ran under."""
    from omegaconf import OmegaConf

    from gaitbench import plugins, versions
    from gaitbench.config import upgraded_run_config
    from gaitbench.run import run

    cfg = upgraded_run_config(OmegaConf.create(config))
    cfg.resume = None
    cfg.output_dir = str(folder / name)
    cfg.tracker.tracking_uri = f"sqlite:///{folder}/mlflow.db"
    cfg.finish = {**cfg.get("finish", {}), "replay": False, "figures": "never"}
    result = run(cfg)
    gait = plugins.get("gait_model", cfg.gait.plugin)(cfg.gait)
    here = versions.of_run(plugins.get("optimizer", cfg.optimizer.plugin))
    return result, list(gait.layout.names), here


def side_by_side(recorded: dict[str, str], here: dict[str, str]) -> list[str]:
    """The versions recorded beside this machine's, the differing ones marked."""
    names = sorted(set(recorded) | set(here))
    width = max((len(n) for n in names), default=0)
    lines = []
    for name in names:
        was, now = recorded.get(name, "unrecorded"), here.get(name, "unrecorded")
        mark = "" if was == now else "   <- differs"
        lines.append(f"  {name:<{width}}  {was} | {now}{mark}")
    return lines


def main(argv: list[str] | None = None) -> None:
    """Exit 0 if every drawn run re-ran bit-identically, 1 if one differs, 2 on a user error."""
    from gaitbench.archive import ArchiveStore
    from gaitbench.results.store import StoreError

    args = _parser().parse_args(argv)
    try:
        archive = ArchiveStore(args.archive)
    except StoreError as error:
        fail("verify", error)
    chosen = drawn(list(archive.rows()), args.runs, args.seed)
    print(f"Re-running {len(chosen)} of {len(archive.rows())} archived runs (--seed {args.seed})")
    differing = 0
    with tempfile.TemporaryDirectory() as tmp:
        for run_id in chosen:
            differing += _verify(archive, run_id, Path(tmp))
    if differing:
        print(f"{differing} of {len(chosen)} runs differ from the archive.")
        raise SystemExit(1)
    print(f"All {len(chosen)} runs re-ran bit-identically.")


def _verify(archive: Any, run_id: str, folder: Path) -> bool:
    """Re-run one archived run and print how it compares; True if it differs."""
    from gaitbench.config import ConfigError
    from gaitbench.run import RunFailed

    record = archive.records()[run_id]
    try:
        result, names, here = rerun(archive.config(run_id), folder, run_id)
    except ConfigError as error:
        fail("verify", f"run {run_id}: {error}")
    except RunFailed as error:
        fail("verify", f"run {run_id} did not finish here: {error}", status=1)
    found = compare(record, archive.genes(run_id), result, names)
    what = f"run {run_id} ({record.optimizer} seed {record.seed})"
    if found:
        print(f"{what}: differs from the record:")
        for line in found:
            print(f"  {line}")
    else:
        print(
            f"{what}: bit-identical ({len(record.evaluations)} evaluations, final metrics, "
            "best chromosome)"
        )
    print("  versions (recorded | here):")
    for line in side_by_side(record.versions, here):
        print(f"  {line}")
    return bool(found)
