"""The interface every command reads tracked runs through: ``report``, ``export``, ``replay``,
``crosscheck`` and ``resume=<run id>`` never import a tracker.

A tracker plugin that can read its runs back registers a store under the tracker's own name
(``gaitbench_register_run_stores``), so the store of a command is the one its ``tracker``
config names. :class:`gaitbench.results.memory.MemoryRunStore` is the reference
implementation.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

from gaitbench.results.schema import Sweep


class StoreError(Exception):
    """A user error (unknown run, missing store, store down): one line, exit status 2."""


class RunStore(Protocol):
    """Read runs back, and add what a command derives from them (a report, crosscheck metrics).

    Every method raises :class:`StoreError` with one line naming the problem.
    """

    #: Where the store is, as the user would name it (shown in reports).
    location: str

    def sweep(self, target: str) -> Sweep:
        """The finished job runs of ``target``: a parent run id (its children; the report is
        logged back to it), a run id without children (that run alone), or an experiment name
        (its top-level job runs; nothing is logged back)."""

    def sweep_of(self, folder: Path, light: bool = False) -> Sweep | None:
        """The finished job runs of the multirun launched into ``folder`` (its
        ``hydra.sweep.dir``), for the sweep's summary; None if this store has no sweep there.
        ``light`` reads each run's final metrics, params and tags alone (no curves, no
        artifacts)."""

    def check_run(self, run_id: str) -> None:
        """Raise ``StoreError("no run '<id>' in this store")`` unless the run exists."""

    def fetch(self, run_id: str, name: str, folder: Path) -> Path | None:
        """Download the run's artifact ``name`` into ``folder``; None if the run has none."""

    def log_metrics(self, run_id: str, values: dict[str, float]) -> None:
        """Add metrics (step 0) to a run."""

    def log_artifacts(self, run_id: str, path: Path, artifact_path: str) -> None:
        """Add a file, or a folder's files, to a run's artifacts under ``artifact_path``."""

    def find_checkpoint(self, run_id: str, workdir: Path) -> Path | None:
        """The checkpoint of a run, for ``resume=<run id>``: the file the run wrote if it is on
        this machine, else the copy logged to the run, downloaded into ``workdir``; None if the
        store has no such run or it logged no checkpoint."""

    def browse_hint(self, experiment_id: str) -> str | None:
        """How to look at the experiment's runs in the tracker's own UI, or None."""

    def sweep_command(self, parent_id: str) -> str | None:
        """The command line that launched the sweep of parent run ``parent_id`` (for an
        archive's manifest), or None if the store does not know it."""


def open_store(tracker_cfg: Any, location: str | None = None) -> RunStore:
    """The run store of the tracker ``tracker_cfg`` names (``tracker_cfg.plugin``);
    ``location`` (e.g. a command's ``--tracking-uri``) overrides where the config says it is."""
    from gaitbench import plugins

    try:
        factory = plugins.get("run_store", tracker_cfg.plugin)
    except plugins.PluginError as error:
        raise StoreError(f"tracker {tracker_cfg.plugin!r} cannot read runs back: {error}") from None
    return factory(tracker_cfg, location)


def command_store(tracker: str | None, location: str | None) -> RunStore:
    """The store of a command: the tracker named (default: the one ``conf/config.yaml`` picks),
    configured as a run would be, at ``location`` if given."""
    from gaitbench.config import compose

    overrides = [f"tracker={tracker}"] if tracker else []
    try:
        tracker_cfg = compose(overrides).tracker
    except Exception as error:  # noqa: BLE001 - Hydra's errors name the unknown option
        raise StoreError(str(error).splitlines()[0]) from None
    return open_store(tracker_cfg, location)


def load_best(store: RunStore, run_id: str, folder: Path) -> tuple[Any, dict]:
    """A finished run's config (with the keys it predates filled in as it ran, so that it
    simulates again what it did) and its ``best_chromosome.json``."""
    import json

    from omegaconf import OmegaConf

    from gaitbench.config import upgraded_run_config
    from gaitbench.results.schema import BEST_CHROMOSOME, CONFIG

    store.check_run(run_id)
    files = {}
    for name in (CONFIG, BEST_CHROMOSOME):
        files[name] = store.fetch(run_id, name, folder)
        if files[name] is None:
            raise StoreError(f"run {run_id} has no {name} artifact (did it finish?)")
    cfg = upgraded_run_config(OmegaConf.load(files[CONFIG]))
    return cfg, json.loads(files[BEST_CHROMOSOME].read_text())
