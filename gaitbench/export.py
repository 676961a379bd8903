"""``python -m gaitbench export <parent run id | experiment>``: a sweep in IOHprofiler format.

Reads the runs back from MLflow exactly as the report does (:func:`gaitbench.report.collect`),
and writes them with :mod:`gaitbench.analysis.ioh_export` for IOHanalyzer and iohinspector.
See docs/report.md, "Export for IOHanalyzer".
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from pathlib import Path
from typing import Any


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m gaitbench export",
        description="Write a sweep's runs in the IOHprofiler format (one folder per optimiser), "
        "read from MLflow, for IOHanalyzer or iohinspector.",
    )
    parser.add_argument("target", help="a parent run id (a multirun's sweep) or an experiment name")
    parser.add_argument(
        "--tracking-uri",
        help="MLflow store (default: $MLFLOW_TRACKING_URI, else sqlite:///<cwd>/mlflow.db)",
    )
    parser.add_argument("--out", type=Path, help="output folder (default: ./ioh/<target>)")
    return parser


def best_chromosomes(client: Any, run_ids: list[str]) -> dict[str, list[float]]:
    """Each run's best chromosome (``best_chromosome.json``), where the run logged one."""
    from mlflow.exceptions import MlflowException

    found = {}
    with tempfile.TemporaryDirectory() as folder:
        for run_id in run_ids:
            try:
                path = client.download_artifacts(run_id, "best_chromosome.json", folder)
                genes = json.loads(Path(path).read_text())["genes"]
                found[run_id] = [float(value) for value in genes.values()]
            except (MlflowException, OSError, KeyError, ValueError):
                continue
    return found


def main(argv: list[str] | None = None) -> None:
    """Exit 2 with one line for an unknown run or experiment, or a missing store."""
    from gaitbench_plugins.mlflow_tracker import resolve_tracking_uri

    from gaitbench.analysis import ioh_export
    from gaitbench.analysis.runs import problem_run
    from gaitbench.report import ReportError, _check_store, collect

    args = _parser().parse_args(argv)
    uri = resolve_tracking_uri(args.tracking_uri)
    try:
        _check_store(uri)
        from mlflow.tracking import MlflowClient

        client = MlflowClient(tracking_uri=uri)
        data = collect(client, args.target, uri)
    except ReportError as error:
        print(f"gaitbench export: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    runs = [problem_run(r) for records in data.groups().values() for r in records]
    out_dir = (args.out or Path("ioh") / re.sub(r"[^\w.-]", "_", args.target)).resolve()
    written = ioh_export.write(runs, out_dir, best_chromosomes(client, [r.run_id for r in runs]))
    exported = sum(1 for r in runs if r.fitness.size)
    print(
        f"IOHprofiler data: {out_dir} ({exported} runs, {len(written)} optimiser x problem "
        "files); load it in IOHanalyzer or with iohinspector.DataManager().add_folder(...)"
    )
    missing = [r.run_id for r in runs if not r.fitness.size]
    if missing:
        print(f"Not exported (no evaluations.csv): {', '.join(missing)}")
