"""A results archive: the raw data of finished sweeps in a folder of Parquet tables, checked
by sha256, that anyone compares against without the store it came from (docs/archive.md).

Four tables and a manifest:

- ``runs.parquet``: one row per run: its protocol (:data:`PROTOCOL` sections of its config,
  headline keys as columns, the whole as a hash), optimiser and a hash of its section, seed,
  evaluations to each target, and the run's ``metrics.*``, ``params.*`` and ``tags.*`` (the
  columns of ``mlflow.search_runs``; versions are ``tags.versions.*``), and its config;
- ``evaluations.parquet``: every evaluation's fitness, termination, generation (what the
  report's runtimes and distributions read; the best so far follows from it);
- ``curves.parquet``: the per-generation curves and the best so far by evaluations;
- ``chromosomes.parquet``: each run's best chromosome, gene by gene name;
- ``manifest.json``: each file's sha256 and size, the commands, the date and the versions.

Reading needs pyarrow only: no network, no tracker.
"""

from __future__ import annotations

import hashlib
import json
import math
import shlex
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from gaitbench import __version__, versions
from gaitbench.results import schema
from gaitbench.results.schema import RunRecord, Sweep
from gaitbench.results.store import RunStore, StoreError

MANIFEST = "manifest.json"
RUNS = "runs.parquet"
EVALUATIONS = "evaluations.parquet"
CURVES = "curves.parquet"
CHROMOSOMES = "chromosomes.parquet"
TABLES = (RUNS, EVALUATIONS, CURVES, CHROMOSOMES)
#: Written into the manifest; a reader refuses another.
FORMAT = "gaitbench-archive/1"

#: The config sections that make a run's protocol: two runs pair only if these are equal.
PROTOCOL = ("problem", "budget", "fitness", "gait", "sim", "world")
#: Keys of those sections that decide how a finished run's result is scored or shown, not how
#: its optimisation ran: runs that differ only in them pair (the report ranks by a value only
#: when every run has it, and says which).
SCORING_KEYS = ("sim.final_time_step", "sim.final_top_k", "sim.verbose")
#: Protocol keys shown as their own columns of ``runs.parquet`` (column name -> config key).
PROTOCOL_COLUMNS = {
    "problem": "problem.name",
    "gait": "gait.plugin",
    "gait_parameterisation": "gait.parameterisation",
    "sim": "sim.plugin",
    "time_step": "sim.time_step",
    "final_time_step": "sim.final_time_step",
    "max_seconds": "sim.max_seconds",
    "fitness": "fitness.plugin",
    "budget": "budget.evaluations",
    "budget_target": "budget.target",
    "world_samples": "world.samples",
    "world_aggregate": "world.aggregate",
}
#: The columns of evaluations.csv an archive keeps: what the report and ``verify`` read.
EVALUATION_COLUMNS = ("chromosome_id", "generation", "fitness", "termination")
#: Tags that name a machine's folders, not the run: left out.
LOCAL_TAGS = ("mlflow.", "gaitbench.output_dir", "gaitbench.checkpoint")


class ArchiveError(StoreError):
    """A user error about an archive (missing, altered, another format): one line, exit 2."""


# --- what a job is ------------------------------------------------------------------------------


def _container(cfg: Any, keys: Sequence[str] | None = None) -> dict:
    """``cfg`` (a DictConfig or a dict) as a plain dict, resolved; only ``keys`` if given (a
    job's composed config holds Hydra's section, which resolves only inside the job)."""
    from omegaconf import DictConfig, OmegaConf

    if not isinstance(cfg, DictConfig):
        return {k: v for k, v in cfg.items() if keys is None or k in keys}
    return {
        k: OmegaConf.to_container(v, resolve=True) if isinstance(v, DictConfig) else v
        for k, v in cfg.items()
        if keys is None or k in keys
    }


def flatten(section: Any, prefix: str = "") -> dict[str, Any]:
    """Nested mappings as ``a.b.c`` keys; lists stay values."""
    out: dict[str, Any] = {}
    for key, value in section.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def protocol_of(cfg: Any) -> dict[str, Any]:
    """The :data:`PROTOCOL` keys of a run's config, flattened, without :data:`SCORING_KEYS`."""
    container = _container(cfg, PROTOCOL)
    flat = flatten({name: container.get(name) or {} for name in PROTOCOL})
    return {key: value for key, value in flat.items() if key not in SCORING_KEYS}


def digest(values: Mapping[str, Any]) -> str:
    """A short sha256 of ``values`` as sorted JSON: equal configs, equal digests."""
    text = json.dumps(values, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Job:
    """What a sweep's job is, whatever run made it: (protocol, optimiser, seed)."""

    protocol: str
    optimizer_hash: str
    seed: str


def job_of(cfg: Any) -> Job:
    """The :class:`Job` of a composed or logged config."""
    container = _container(cfg, (*PROTOCOL, "optimizer", "seed"))
    return Job(
        protocol=digest(protocol_of(container)),
        optimizer_hash=digest(flatten(container.get("optimizer") or {})),
        seed=str(container.get("seed")),
    )


# --- writing ----------------------------------------------------------------------------------


def sha256(path: Path) -> str:
    digest_ = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest_.update(block)
    return digest_.hexdigest()


def _run_row(
    record: RunRecord, cfg: dict, target: str, parent: str | None, experiment: str
) -> dict:
    from gaitbench.analysis.runs import problem_run

    protocol = protocol_of(cfg)
    sections = flatten(_container(cfg, PROTOCOL))
    problem = problem_run(record)
    row: dict[str, Any] = {
        "run_id": record.run_id,
        "sweep": target,
        "parent_id": parent,
        "experiment": experiment,
        "optimizer": record.optimizer,
        "optimizer_plugin": str((cfg.get("optimizer") or {}).get("plugin")),
        "optimizer_hash": job_of(cfg).optimizer_hash,
        "seed": record.seed,
        "protocol": digest(protocol),
        **{column: _text(sections.get(key)) for column, key in PROTOCOL_COLUMNS.items()},
        "pop_size": record.pop_size,
        "generations": record.generations,
        "targets": [float(t) for t in problem.targets],
        "evaluations_to_targets": [float(r) for r in problem.runtimes()],
        "start_ms": record.start_ms,
        "end_ms": record.end_ms,
        "commit": record.commit,
        "config": json.dumps(cfg, sort_keys=True, default=str),
    }
    row.update({f"metrics.{k}": float(v) for k, v in record.final.items()})
    row.update({f"params.{k}": v for k, v in record.params.items()})
    kept = {k: v for k, v in record.tags.items() if not k.startswith(LOCAL_TAGS)}
    row.update({f"tags.{k}": v for k, v in kept.items()})
    return row


def _text(value: Any) -> str | None:
    return None if value is None else str(value)


def _load_config(store: RunStore, run_id: str, folder: Path) -> dict:
    from omegaconf import OmegaConf

    path = store.fetch(run_id, schema.CONFIG, folder)
    if path is None:
        raise ArchiveError(f"run {run_id} has no {schema.CONFIG} artifact: it cannot be archived")
    return _container(OmegaConf.load(path))


def _best_genes(store: RunStore, run_id: str, folder: Path) -> dict[str, float]:
    path = store.fetch(run_id, schema.BEST_CHROMOSOME, folder)
    if path is None:
        raise ArchiveError(f"run {run_id} has no {schema.BEST_CHROMOSOME}: it cannot be archived")
    return {name: float(v) for name, v in json.loads(path.read_text())["genes"].items()}


def _write_table(table: Any, path: Path) -> None:
    """One of the archive's tables, written as every archive writes them."""
    import pyarrow.parquet as pq

    pq.write_table(table, path, compression="zstd", compression_level=19, write_statistics=False)


def _files(out: Path) -> dict[str, dict]:
    """The manifest's ``files``: each table's sha256 and size."""
    return {
        name: {"sha256": sha256(out / name), "bytes": (out / name).stat().st_size}
        for name in TABLES
    }


def write(store: RunStore, targets: Sequence[str], out: Path, command: str) -> dict:
    """Archive the sweeps ``targets`` names (as ``report`` reads them) into ``out``; returns
    the manifest. Raises :class:`StoreError` on a target the store does not have."""
    import tempfile

    import pyarrow as pa

    rows, evaluations, curves, genes, sweeps = [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for target in targets:
            sweep = store.sweep(target)
            for record in sweep.runs:
                folder = Path(tmp) / record.run_id
                cfg = _load_config(store, record.run_id, folder)
                rows.append(_run_row(record, cfg, target, sweep.parent_id, sweep.experiment))
                evaluations += [
                    {"run_id": record.run_id, **{k: e[k] for k in EVALUATION_COLUMNS}}
                    for e in sorted(record.evaluations, key=lambda e: e["chromosome_id"])
                ]
                curves += _curve_rows(record)
                best = _best_genes(store, record.run_id, folder)
                genes += [
                    {"run_id": record.run_id, "rank": 0, "gene": name, "value": value}
                    for name, value in best.items()
                ]
            sweeps.append(
                {
                    "target": target,
                    "parent_id": sweep.parent_id,
                    "experiment": sweep.experiment,
                    "location": sweep.location,
                    "runs": len(sweep.runs),
                    "skipped": [list(s) for s in sweep.skipped],
                    "sweep_seconds": sweep.sweep_seconds,
                    "command": store.sweep_command(sweep.parent_id) if sweep.parent_id else None,
                }
            )
    out.mkdir(parents=True, exist_ok=True)
    columns = sorted({key for row in rows for key in row}, key=_column_order)
    evaluations_schema, curves_schema, chromosomes_schema = _schemas()
    tables = {
        RUNS: pa.Table.from_pylist(rows, schema=_runs_schema(columns)),
        EVALUATIONS: pa.Table.from_pylist(evaluations, schema=evaluations_schema),
        CURVES: pa.Table.from_pylist(curves, schema=curves_schema),
        CHROMOSOMES: pa.Table.from_pylist(genes, schema=chromosomes_schema),
    }
    for name, table in tables.items():
        _write_table(table, out / name)
    recorded = [versions.from_tags(r) for r in _tags_of(rows)]
    manifest = {
        "format": FORMAT,
        "created": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "written_by": f"gaitbench {__version__}",
        "command": command,
        "sweeps": sweeps,
        "versions": {
            name: sorted({v.get(name, "unrecorded") for v in recorded})
            for name in sorted({n for v in recorded for n in v})
        },
        "files": _files(out),
    }
    (out / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest


def with_metrics(
    source: Path, out: Path, metrics: Mapping[str, Mapping[str, float]], step: dict
) -> dict:
    """A copy of the archive ``source`` in ``out`` whose runs carry ``metrics`` (run id ->
    name -> value, as ``metrics.<name>`` columns of ``runs.parquet``), its manifest listing
    ``step`` (what added them: command, date, versions) under ``"rescored"``; returns the
    manifest. The other tables are copied byte for byte."""
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq

    manifest = read_manifest(source)
    out.mkdir(parents=True, exist_ok=True)
    rows = pq.read_table(source / RUNS).to_pylist()
    for row in rows:
        row.update({f"metrics.{k}": float(v) for k, v in metrics.get(row["run_id"], {}).items()})
    columns = sorted({key for row in rows for key in row}, key=_column_order)
    table = pa.Table.from_pylist(rows, schema=_runs_schema(columns))
    _write_table(table, out / RUNS)
    for name in TABLES:
        if name != RUNS:
            shutil.copyfile(source / name, out / name)
    manifest["rescored"] = [*manifest.get("rescored", []), step]
    manifest["files"] = _files(out)
    (out / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest


def command_line(argv: Sequence[str]) -> str:
    """How a command was typed, for the manifest."""
    return shlex.join(["python", "-m", "gaitbench", *argv])


def _tags_of(rows: Iterable[dict]) -> list[dict[str, str]]:
    return [{k[len("tags.") :]: v for k, v in row.items() if k.startswith("tags.")} for row in rows]


def _curve_rows(record: RunRecord) -> list[dict]:
    out = []
    for name, values in record.curves.items():
        out += [
            {"run_id": record.run_id, "metric": name, "step": g, "value": float(v)}
            for g, v in enumerate(values, start=1)
        ]
    steps, values = record.anytime
    out += [
        {"run_id": record.run_id, "metric": schema.ANYTIME, "step": int(s), "value": float(v)}
        for s, v in zip(steps, values, strict=True)
    ]
    return out


_FIRST = (
    "run_id",
    "sweep",
    "parent_id",
    "experiment",
    "optimizer",
    "optimizer_plugin",
    "optimizer_hash",
)


def _column_order(name: str) -> tuple[int, str]:
    """Identity first, then the protocol, the rest, and metrics, params, tags last."""
    for rank, prefix in enumerate(("metrics.", "params.", "tags.")):
        if name.startswith(prefix):
            return 3 + rank, name
    if name in _FIRST:
        return 0, f"{_FIRST.index(name):02d}"
    return (1, name) if name in PROTOCOL_COLUMNS or name in ("seed", "protocol") else (2, name)


def _runs_schema(columns: list[str]) -> Any:
    import pyarrow as pa

    def kind(name: str) -> Any:
        if name.startswith("metrics."):
            return pa.float64()
        if name in ("targets", "evaluations_to_targets"):
            return pa.list_(pa.float64())
        if name in ("start_ms", "end_ms"):
            return pa.int64()
        if name.startswith(("params.", "tags.")) or name in _DICTIONARY:
            return pa.dictionary(pa.int32(), pa.string())
        return pa.string()

    return pa.schema([(name, kind(name)) for name in columns])


_DICTIONARY = (
    "sweep",
    "parent_id",
    "experiment",
    "optimizer",
    "optimizer_plugin",
    *PROTOCOL_COLUMNS,
)


def _schemas() -> tuple[Any, Any, Any]:
    import pyarrow as pa

    text = pa.dictionary(pa.int32(), pa.string())
    return (
        pa.schema(
            [
                ("run_id", text),
                ("chromosome_id", pa.int32()),
                ("generation", pa.int32()),
                ("fitness", pa.float64()),
                ("termination", text),
            ]
        ),
        pa.schema(
            [("run_id", text), ("metric", text), ("step", pa.int32()), ("value", pa.float64())]
        ),
        pa.schema(
            [("run_id", text), ("rank", pa.int16()), ("gene", text), ("value", pa.float64())]
        ),
    )


# --- reading ----------------------------------------------------------------------------------


def is_archive(path: str | Path) -> bool:
    """Whether ``path`` is a folder holding an archive's manifest."""
    return (Path(path) / MANIFEST).is_file()


def read_manifest(folder: Path) -> dict:
    """The manifest of ``folder``, once every file it lists has its recorded size and sha256;
    :class:`ArchiveError` naming the first file that does not."""
    path = folder / MANIFEST
    if not path.is_file():
        raise ArchiveError(f"{folder} is not an archive: it has no {MANIFEST}")
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise ArchiveError(f"{path}: not JSON ({error})") from None
    if manifest.get("format") != FORMAT:
        raise ArchiveError(f"{path}: format {manifest.get('format')!r}; this reads {FORMAT!r}")
    for name, recorded in manifest["files"].items():
        file = folder / name
        if not file.is_file():
            raise ArchiveError(f"{folder}: {name} is missing (the manifest lists it)")
        found = sha256(file)
        if found != recorded["sha256"]:
            raise ArchiveError(
                f"{file}: sha256 {found[:12]}… is not the manifest's {recorded['sha256'][:12]}… "
                "(the file changed after it was archived)"
            )
    return manifest


class ArchiveStore:
    """A :class:`gaitbench.results.store.RunStore` over an archive folder: its sweeps' runs
    as they were stored (read-only). A target is the folder (every run) or an archived sweep's
    parent run id or target."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder).expanduser().resolve()
        self.location = str(self.folder)
        self.manifest = read_manifest(self.folder)
        self._records: dict[str, RunRecord] | None = None
        self._rows: dict[str, dict] = {}

    def rows(self) -> dict[str, dict]:
        """run id -> its row of ``runs.parquet`` (null columns left out)."""
        if not self._rows:
            import pyarrow.parquet as pq

            table = pq.read_table(self.folder / RUNS)
            self._rows = {
                row["run_id"]: {k: v for k, v in row.items() if v is not None}
                for row in table.to_pylist()
            }
        return self._rows

    def records(self) -> dict[str, RunRecord]:
        """run id -> its :class:`RunRecord`, in the archive's order."""
        if self._records is None:
            self._records = _records(self.folder, self.rows())
        return self._records

    def config(self, run_id: str) -> dict:
        """The run's whole config, as it ran."""
        self.check_run(run_id)
        return dict(json.loads(self.rows()[run_id]["config"]))

    def jobs(self) -> set[Job]:
        return {
            Job(row["protocol"], row["optimizer_hash"], row["seed"]) for row in self.rows().values()
        }

    def sweep(self, target: str) -> Sweep:
        sweeps = self.manifest["sweeps"]
        if Path(target).expanduser().resolve() == self.folder:
            chosen = sweeps
        else:
            chosen = [s for s in sweeps if target in (s["parent_id"], s["target"])]
            if not chosen:
                names = ", ".join(s["parent_id"] or s["target"] for s in sweeps)
                raise ArchiveError(
                    f"{target!r} is not a sweep of the archive {self.folder} (its sweeps: {names})"
                )
        targets = {s["target"] for s in chosen}
        rows = self.rows()
        runs = [r for run_id, r in self.records().items() if rows[run_id]["sweep"] in targets]
        experiments = sorted({s["experiment"] for s in chosen if s["experiment"]})
        return Sweep(
            target=" + ".join(sorted(targets)),
            location=self.location,
            experiment_id=" + ".join(experiments),
            parent_id=None,
            runs=runs,
            skipped=[tuple(s) for c in chosen for s in c["skipped"]],  # type: ignore[misc]
            sweep_seconds=float(sum(c["sweep_seconds"] for c in chosen)),
            experiment=" + ".join(experiments),
        )

    def sweep_of(self, folder: Path, light: bool = False) -> Sweep | None:
        """None: an archive holds ended sweeps, none launched into a folder."""
        return None

    def check_run(self, run_id: str) -> None:
        if run_id not in self.rows():
            raise ArchiveError(f"no run {run_id!r} in the archive {self.folder}")

    def fetch(self, run_id: str, name: str, folder: Path) -> Path | None:
        """``config.yaml`` and ``best_chromosome.json`` (genes and fitness) of an archived run;
        None for any other artifact (an archive keeps the data, not the files)."""
        from omegaconf import OmegaConf

        self.check_run(run_id)
        record = self.records()[run_id]
        if name == schema.CONFIG:
            text = OmegaConf.to_yaml(OmegaConf.create(self.config(run_id)))
        elif name == schema.BEST_CHROMOSOME:
            best = {"fitness": record.metric(schema.FINAL_BEST), "genes": self.genes(run_id)}
            text = json.dumps(best, indent=1)
        else:
            return None
        path = Path(folder) / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        return path

    def genes(self, run_id: str) -> dict[str, float]:
        """The run's best chromosome by gene name."""
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        table = pq.read_table(self.folder / CHROMOSOMES)
        mine = table.filter(pc.and_(pc.equal(table["run_id"], run_id), pc.equal(table["rank"], 0)))
        return dict(zip(mine["gene"].to_pylist(), mine["value"].to_pylist(), strict=True))

    def log_metrics(self, run_id: str, values: dict[str, float]) -> None:
        raise ArchiveError(f"the archive {self.folder} is read-only: nothing is logged to it")

    def log_artifacts(self, run_id: str, path: Path, artifact_path: str) -> None:
        raise ArchiveError(f"the archive {self.folder} is read-only: nothing is logged to it")

    def find_checkpoint(self, run_id: str, workdir: Path) -> Path | None:
        return None

    def browse_hint(self, experiment_id: str) -> str | None:
        return None

    def sweep_command(self, parent_id: str) -> str | None:
        return next(
            (s["command"] for s in self.manifest["sweeps"] if s["parent_id"] == parent_id), None
        )


def _records(folder: Path, rows: dict[str, dict]) -> dict[str, RunRecord]:
    import pyarrow.parquet as pq

    evaluations: dict[str, list[dict]] = {run_id: [] for run_id in rows}
    for row in pq.read_table(folder / EVALUATIONS).to_pylist():
        evaluations[row.pop("run_id")].append(row)
    curves: dict[str, dict[str, list[tuple[int, float]]]] = {run_id: {} for run_id in rows}
    for row in pq.read_table(folder / CURVES).to_pylist():
        curves[row["run_id"]].setdefault(row["metric"], []).append((row["step"], row["value"]))
    out = {}
    for run_id, row in rows.items():
        named = curves[run_id]
        per_generation = {}
        for name in schema.CURVES:
            points = named.get(name, [])
            values = np.full(max((s for s, _ in points), default=0), np.nan)
            for step, value in points:
                values[step - 1] = value
            per_generation[name] = values
        anytime = sorted(named.get(schema.ANYTIME, []))
        out[run_id] = RunRecord(
            run_id=run_id,
            optimizer=row["optimizer"],
            seed=row["seed"],
            fitness=row.get("fitness", "?"),
            sim=row.get("sim", "?"),
            pop_size=row["pop_size"],
            generations=row["generations"],
            commit=row["commit"],
            final={k[len("metrics.") :]: v for k, v in row.items() if k.startswith("metrics.")},
            curves=per_generation,
            anytime=(
                np.array([s for s, _ in anytime], dtype=float),
                np.array([v for _, v in anytime], dtype=float),
            ),
            evaluations=evaluations[run_id],
            start_ms=row["start_ms"],
            end_ms=row.get("end_ms"),
            params={k[len("params.") :]: v for k, v in row.items() if k.startswith("params.")},
            tags={k[len("tags.") :]: v for k, v in row.items() if k.startswith("tags.")},
        )
    return out


class Sources:
    """One :class:`RunStore` over archives and a tracker's store: a target that is an archive
    folder is read from it, any other from the tracker's store (opened only then), which is
    also where a report is logged back to."""

    def __init__(self, archives: Mapping[str, ArchiveStore], tracker: Any) -> None:
        self.archives = dict(archives)
        self._tracker = tracker
        self.location = " + ".join(a.location for a in self.archives.values())

    @property
    def tracker(self) -> RunStore:
        """The tracker's store; ``tracker`` may be a callable that opens it."""
        if callable(self._tracker):
            self._tracker = self._tracker()
        return self._tracker

    def _of(self, run_id: str) -> RunStore:
        for archive in self.archives.values():
            if run_id in archive.rows():
                return archive
        return self.tracker

    def sweep(self, target: str) -> Sweep:
        if target in self.archives:
            return self.archives[target].sweep(target)
        return self.tracker.sweep(target)

    def sweep_of(self, folder: Path, light: bool = False) -> Sweep | None:
        return self.tracker.sweep_of(folder, light)

    def check_run(self, run_id: str) -> None:
        self._of(run_id).check_run(run_id)

    def fetch(self, run_id: str, name: str, folder: Path) -> Path | None:
        return self._of(run_id).fetch(run_id, name, folder)

    def log_metrics(self, run_id: str, values: dict[str, float]) -> None:
        self._of(run_id).log_metrics(run_id, values)

    def log_artifacts(self, run_id: str, path: Path, artifact_path: str) -> None:
        self._of(run_id).log_artifacts(run_id, path, artifact_path)

    def find_checkpoint(self, run_id: str, workdir: Path) -> Path | None:
        return self._of(run_id).find_checkpoint(run_id, workdir)

    def browse_hint(self, experiment_id: str) -> str | None:
        return None if callable(self._tracker) else self.tracker.browse_hint(experiment_id)

    def sweep_command(self, parent_id: str) -> str | None:
        return self._of(parent_id).sweep_command(parent_id)


# --- new runs against an archive ----------------------------------------------------------------


def _differences(ours: Mapping[str, Any], theirs: Mapping[str, Any]) -> list[str]:
    keys = sorted(set(ours) | set(theirs))
    return [
        f"{key} {ours.get(key, 'unset')!r} here, {theirs.get(key, 'unset')!r} archived"
        for key in keys
        if ours.get(key, "unset") != theirs.get(key, "unset")
    ]


def check_against(store: RunStore, new: Sequence[RunRecord], archive: ArchiveStore) -> str | None:
    """Refuse (:class:`ArchiveError`, one line naming the keys) new runs whose protocol differs
    from the archived runs' of the same problem, or that share no problem with the archive;
    return a line naming the versions that differ between the two, or None."""
    import tempfile

    archived: dict[str, dict[str, Any]] = {}
    for run_id in archive.rows():
        protocol = protocol_of(archive.config(run_id))
        archived.setdefault(str(protocol.get("problem.name")), protocol)
    ours: dict[str, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for record in new:
            protocol = protocol_of(_load_config(store, record.run_id, Path(tmp) / record.run_id))
            problem = str(protocol.get("problem.name"))
            if problem in ours and digest(ours[problem]) != digest(protocol):
                continue  # the report itself says when a sweep mixes protocols
            ours.setdefault(problem, protocol)
    common = sorted(set(ours) & set(archived))
    if not common:
        raise ArchiveError(
            f"no problem in common with the archive: here {', '.join(sorted(ours))}, archived "
            f"{', '.join(sorted(archived))}"
        )
    for problem in common:
        differ = _differences(ours[problem], archived[problem])
        if differ:
            raise ArchiveError(
                f"problem {problem!r}: the protocol differs from the archive's: {'; '.join(differ)}"
            )
    return versions_against(
        [r.versions for r in new], [r.versions for r in archive.records().values()]
    )


def versions_against(
    ours: Sequence[Mapping[str, str]], theirs: Sequence[Mapping[str, str]]
) -> str | None:
    """One line naming the versions (:data:`versions.PROVENANCE` aside) whose values differ
    between two sets of runs, or None."""
    names = sorted({n for v in [*ours, *theirs] for n in v} - set(versions.PROVENANCE))
    differ = []
    for name in names:
        here = sorted({v.get(name, "unrecorded") for v in ours})
        there = sorted({v.get(name, "unrecorded") for v in theirs})
        if here != there:
            differ.append(f"{name} {'/'.join(here)} here, {'/'.join(there)} archived")
    return "versions differ from the archive's: " + "; ".join(differ) if differ else None


# --- jobs already done --------------------------------------------------------------------------


def finished_jobs(sources: Iterable[str], tracker_cfg: Any) -> set[Job]:
    """The jobs finished in ``sources``: archive folders, or targets (a sweep's parent run id,
    an experiment) of the store ``tracker_cfg`` names."""
    import tempfile

    from gaitbench.results.store import open_store

    done: set[Job] = set()
    store: RunStore | None = None
    for source in sources:
        if is_archive(source):
            done |= ArchiveStore(source).jobs()
            continue
        store = store or open_store(tracker_cfg)
        sweep = store.sweep(source)
        with tempfile.TemporaryDirectory() as tmp:
            for record in sweep.runs:
                done.add(job_of(_load_config(store, record.run_id, Path(tmp) / record.run_id)))
    return done


def sizes(folder: Path) -> str:
    """Bytes per file and per run of an archive, as a line."""
    manifest = read_manifest(folder)
    runs = sum(s["runs"] for s in manifest["sweeps"])
    total = sum(f["bytes"] for f in manifest["files"].values())
    per_file = ", ".join(f"{n} {f['bytes']:,} B" for n, f in manifest["files"].items())
    per_run = total / runs if runs else math.nan
    return f"{runs} runs, {total:,} B ({per_run:,.0f} B per run): {per_file}"
