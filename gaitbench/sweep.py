"""The Hydra callback of every multirun (``conf/config.yaml``): it names no tracker, and hands
the sweep's start and end to the plugins (``gaitbench_sweep_start`` / ``gaitbench_sweep_end``),
e.g. the MLflow tracker's parent run.

Hydra calls ``on_multirun_end`` only when every job returned: a job that stops the sweep (a
config error, a failed run, Ctrl-C) skips it. The CLI runs every launch inside
:func:`ending_stopped_sweeps`, which ends such a sweep all the same, so that its parent run
does not stay RUNNING.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from gaitbench import plugins

#: The configs of the multiruns of this process that started and have not ended.
_open: list[DictConfig] = []


class SweepCallback(Callback):
    """Calls the sweep hooks once per multirun, in the launching process."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        plugins.plugin_manager().hook.gaitbench_sweep_start(config=config)
        _open.append(config)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        _open[:] = [c for c in _open if c is not config]
        plugins.plugin_manager().hook.gaitbench_sweep_end(config=config, stopped=None)


@contextmanager
def ending_stopped_sweeps() -> Iterator[None]:
    """End, as ``KILLED`` after an interrupt and ``FAILED`` otherwise, every multirun that a
    job's exception (``SystemExit`` included) stopped; the exception then goes on as it was."""
    try:
        yield
    except BaseException as error:
        stopped = "KILLED" if isinstance(error, KeyboardInterrupt) else "FAILED"
        while _open:
            config = _open.pop()
            try:
                plugins.plugin_manager().hook.gaitbench_sweep_end(config=config, stopped=stopped)
            except Exception as failure:  # e.g. the store that stopped the sweep is still away
                print(f"gaitbench: the stopped sweep was not ended: {failure}", file=sys.stderr)
        raise
