"""The Hydra callback of every multirun (``conf/config.yaml``): it names no tracker, and hands
the sweep's start and end to the plugins (``gaitbench_sweep_start`` / ``gaitbench_sweep_end``),
e.g. the MLflow tracker's parent run."""

from __future__ import annotations

from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from gaitbench import plugins


class SweepCallback(Callback):
    """Calls the sweep hooks once per multirun, in the launching process."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        plugins.plugin_manager().hook.gaitbench_sweep_start(config=config)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        plugins.plugin_manager().hook.gaitbench_sweep_end(config=config)
