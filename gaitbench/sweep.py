"""The Hydra callback of every multirun (``conf/config.yaml``): it names no tracker, and hands
the sweep's start and end to the plugins (``gaitbench_sweep_start`` / ``gaitbench_sweep_end``),
e.g. the MLflow tracker's parent run.

The sweep's answer is computed here, once, from the tracker's run store
(:meth:`gaitbench.results.store.RunStore.sweep_of`), and handed to the trackers through
``gaitbench_sweep_summary``: after a job finishes, at most every :data:`PUBLISH_EVERY` seconds,
from the finished jobs' final metrics, and at the end from the jobs whole, with the benchmark
section's full verdict, when the answer is also printed.

Hydra calls ``on_multirun_end`` only when every job returned: a job that stops the sweep (a
config error, a failed run, Ctrl-C) skips it. The CLI runs every launch inside
:func:`ending_stopped_sweeps`, which ends such a sweep all the same, so that its parent run
does not stay RUNNING.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from gaitbench import plugins

if TYPE_CHECKING:
    from gaitbench.analysis.headline import Headline

#: A finished job refreshes its sweep's summary at most this often (s): the refresh reads every
#: finished job, so after each of hundreds of short jobs it would be the per-job cost.
PUBLISH_EVERY = 30.0

#: The configs of the multiruns of this process that started and have not ended.
_open: list[DictConfig] = []
#: Sweep folder -> when a job of this process last refreshed its summary (time.monotonic()).
_published: dict[str, float] = {}


@dataclass(frozen=True)
class SweepSummary:
    """The sweep's answer from the jobs finished so far."""

    #: The sentence, winner, summary metrics and, at the sweep's end, the benchmark section's
    #: full verdict.
    answer: Headline
    #: Finished jobs the answer was computed from.
    finished: int
    #: Jobs that did not finish (the store's ``skipped``).
    unfinished: int


def summarise(config: DictConfig, final: bool) -> SweepSummary | None:
    """The summary of the sweep launched into ``config.hydra.sweep.dir``, read from the store of
    ``config.tracker``: its jobs' final metrics alone while it runs, the jobs whole and the full
    verdict when ``final``; None if that store has no such sweep or no finished job yet."""
    from gaitbench.analysis.benchmark_analysis import analyse
    from gaitbench.analysis.data import ReportData
    from gaitbench.analysis.headline import headline
    from gaitbench.results.store import StoreError, open_store

    try:
        sweep = open_store(config.tracker).sweep_of(Path(config.hydra.sweep.dir), light=not final)
    except StoreError:
        return None
    if sweep is None:
        return None
    data = ReportData.of(sweep)
    answer = headline(data, analyse(data) if final else None)
    return SweepSummary(answer, finished=len(data.runs), unfinished=len(data.skipped))


def _end(config: DictConfig, stopped: str | None) -> None:
    """Print the sweep's final answer and hand it to the trackers, then end the sweep (always,
    so that no parent run stays RUNNING because its summary could not be made)."""
    hook = plugins.plugin_manager().hook
    try:
        summary = summarise(config, final=True)
        if summary is not None:
            from rich.console import Console

            from gaitbench.analysis.headline import answer_table

            Console().print(answer_table(summary.answer))
            print(summary.answer.sentence.replace("**", ""))
            hook.gaitbench_sweep_summary(config=config, summary=summary, final=True)
    finally:
        hook.gaitbench_sweep_end(config=config, stopped=stopped)


class SweepCallback(Callback):
    """Calls the sweep hooks once per multirun, in the launching process, and the summary
    hook after each job too, in the job's process."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        plugins.plugin_manager().hook.gaitbench_sweep_start(config=config)
        _open.append(config)

    def on_job_end(self, config: DictConfig, job_return: Any, **kwargs: Any) -> None:
        """Refresh the summary of a multirun's sweep after a job that returned, at most every
        :data:`PUBLISH_EVERY` seconds; a failure there is one line, and the job stays as it
        ended (the sweep's end publishes again, always)."""
        from hydra.core.utils import JobStatus
        from hydra.types import RunMode

        if config.hydra.mode != RunMode.MULTIRUN or job_return.status != JobStatus.COMPLETED:
            return
        folder = str(Path(config.hydra.sweep.dir).resolve())
        now = time.monotonic()
        if now - _published.get(folder, -math.inf) < PUBLISH_EVERY:
            return
        _published[folder] = now
        try:
            summary = summarise(config, final=False)
            if summary is not None:
                plugins.plugin_manager().hook.gaitbench_sweep_summary(
                    config=config, summary=summary, final=False
                )
        except Exception as error:  # noqa: BLE001 - any store or analysis error: one line
            print(f"sweep summary not updated in {folder}: {error}".splitlines()[0])

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        _open[:] = [c for c in _open if c is not config]
        _end(config, stopped=None)


@contextmanager
def ending_stopped_sweeps() -> Iterator[None]:
    """End, as ``KILLED`` after an interrupt and ``FAILED`` otherwise, every multirun that a
    job's exception (``SystemExit`` included) stopped, with the answer of its finished jobs;
    the exception then goes on as it was."""
    try:
        yield
    except BaseException as error:
        stopped = "KILLED" if isinstance(error, KeyboardInterrupt) else "FAILED"
        while _open:
            config = _open.pop()
            try:
                _end(config, stopped)
            except Exception as failure:  # e.g. the store that stopped the sweep is still away
                print(f"gaitbench: the stopped sweep was not ended: {failure}", file=sys.stderr)
        raise
