"""Hydra's basic sweeper, composing each job's config once instead of twice.

Hydra's ``BasicSweeper`` composes every job of a batch to validate it (a bad override fails the
sweep before its first job), and its launcher then composes each job again to run it: two
compositions per job, about a third of a second each on this project's config. This sweeper
validates the same way, keeps what it composed, and hands it to the launcher (any launcher that
composes through the sweep's config loader: the basic and the joblib one), so each job's config
is composed once. ``gaitbench.config.register_schemas`` stores it as ``hydra/sweeper=gaitbench``,
which ``conf/config.yaml`` selects; it lives in ``hydra_plugins`` because Hydra instantiates
sweepers from there only.

``hydra.sweeper.skip_finished=[<parent run id | experiment | archive folder>,...]`` leaves out
the jobs whose (protocol, optimiser, seed) already finished there (gaitbench.archive.Job), so
that an interrupted sweep goes on and a long one runs in chunks, archived together.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


class _ComposedOnce:
    """The sweep's config loader, except that a job's config composed to validate the batch is
    handed out (once) instead of being composed again."""

    def __init__(self, loader: Any) -> None:
        self.loader = loader
        self.composed: dict[tuple[str, ...], DictConfig] = {}

    def load_sweep_config(self, master_config: DictConfig, sweep_overrides: list[str]) -> Any:
        kept = self.composed.pop(tuple(sweep_overrides), None)
        if kept is not None:
            return kept
        return self.loader.load_sweep_config(master_config, sweep_overrides)

    def __getattr__(self, name: str) -> Any:
        if name in ("loader", "composed"):  # not set yet: being unpickled
            raise AttributeError(name)
        return getattr(self.loader, name)

    def __reduce__(self) -> tuple[Any, ...]:
        """A launcher that sends the context to its workers (joblib) sends the loader alone,
        not every job's kept config."""
        return (_ComposedOnce, (self.loader,))


def _finished(sources: list[str], config: DictConfig) -> set[Any]:
    """The jobs finished in ``sources`` (before the sweep opens its parent run); one line and
    exit 2 if one cannot be read."""
    from gaitbench.archive import finished_jobs
    from gaitbench.results.store import StoreError

    try:
        return finished_jobs(sources, config.tracker)
    except StoreError as error:
        print(f"gaitbench: error: hydra.sweeper.skip_finished: {error}", file=sys.stderr)
        raise SystemExit(2) from None


class GaitbenchSweeper(BasicSweeper):
    """``BasicSweeper`` (same overrides, batches and checks) with one composition per job, and
    without the jobs that already finished in ``skip_finished``."""

    def __init__(
        self,
        max_batch_size: int | None,
        params: dict[str, str] | None = None,
        skip_finished: Sequence[str] | str | None = None,
    ) -> None:
        super().__init__(max_batch_size, params)
        if isinstance(skip_finished, str):
            skip_finished = [skip_finished]
        self.skip_finished = [str(source) for source in skip_finished or ()]
        self.finished: set[Any] = set()

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        if self.skip_finished:
            self.finished = _finished(self.skip_finished, config)
        loader = _ComposedOnce(hydra_context.config_loader)
        super().setup(
            hydra_context=replace(hydra_context, config_loader=loader),  # type: ignore[arg-type]
            task_function=task_function,
            config=config,
        )

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Compose every job of the batch, as Hydra does, and keep the configs for the launch."""
        assert self.hydra_context is not None and self.config is not None
        loader = self.hydra_context.config_loader
        assert isinstance(loader, _ComposedOnce)
        for overrides in batch:
            if tuple(overrides) not in loader.composed:
                loader.composed[tuple(overrides)] = loader.loader.load_sweep_config(
                    self.config, list(overrides)
                )

    def get_job_batch(self) -> Sequence[Sequence[str]]:
        """The next batch, less its jobs that finished in ``skip_finished`` (composed here,
        once, to know what each job is)."""
        batch = super().get_job_batch()
        if not self.skip_finished:
            return batch
        from gaitbench.archive import job_of

        assert self.hydra_context is not None and self.config is not None
        loader = self.hydra_context.config_loader
        assert isinstance(loader, _ComposedOnce)
        kept = []
        for overrides in batch:
            cfg = loader.loader.load_sweep_config(self.config, list(overrides))
            if job_of(cfg) in self.finished:
                print(f"gaitbench: skipped, finished already: {' '.join(overrides)}")
                continue
            loader.composed[tuple(overrides)] = cfg
            kept.append(overrides)
        return kept
