"""Command line: ``python -m gaitbench [overrides]``, and ``plugins [--check]``, ``new-plugin``,
``report``, ``replay``, ``crosscheck``, ``export``, ``robustness``, ``archive``, ``verify``,
``rescore`` sub-commands.

The Hydra entry point is thin: it hands the composed config to
:func:`gaitbench.run.run`. Heavy modules (pydrake, mlflow, pymoo) are imported
only once a command needs them, so ``--help`` stays fast.
"""

from __future__ import annotations

import importlib
import os
import secrets
import signal
import sys

import hydra
from omegaconf import DictConfig, OmegaConf

from gaitbench.config import CONFIG_MODULE, CONFIG_NAME, moved_overrides, register_schemas

#: Named in every run and sweep folder (conf/config.yaml), fresh for every launch, so that runs
#: started in the same second never share a folder; a joblib launcher's workers inherit it.
LAUNCH_ID_ENV = "GAITBENCH_LAUNCH_ID"

#: ``python -m gaitbench <command> ...``: modules whose ``main(argv)`` runs the command.
SUBCOMMANDS = {
    "report": "gaitbench.commands.report",
    "replay": "gaitbench.commands.replay",
    "crosscheck": "gaitbench.commands.crosscheck",
    "export": "gaitbench.commands.export",
    "robustness": "gaitbench.commands.robustness",
    "archive": "gaitbench.commands.archive",
    "verify": "gaitbench.commands.verify",
    "rescore": "gaitbench.commands.rescore",
}

#: Every sub-command with the one line ``--help`` lists it with (no command module is imported
#: for it: ``--help`` stays fast).
COMMANDS = {
    "report": "compare the optimisers of a sweep: Table 3, Fig. 5, Fig. 6, report.md and .html",
    "replay": "re-simulate a run's best gait: an HTML animation and pictures",
    "crosscheck": "re-evaluate a run's best gait in the other simulator and log the gap",
    "export": "write a sweep's runs in the IOHprofiler format (IOHanalyzer, iohinspector)",
    "robustness": "a run's best gait over friction x push, payload and slope: map, sweeps, CSV",
    "archive": "write sweeps as Parquet tables with a manifest of sha256 checksums",
    "verify": "re-run an archive's runs and compare them with the record, bit for bit",
    "rescore": "score an archive's runs by their true value into a new archive",
    "plugins": "list every plugin and what it provides (--check: clashes and contracts too)",
    "new-plugin": "write an installable plugin package (optimizer, fitness, simulator, gait_model)",
}


def commands_listing() -> str:
    """``--help``'s sub-command lines: the ``${gaitbench_commands:}`` resolver of
    ``hydra.help.template`` (conf/config.yaml)."""
    width = max(map(len, COMMANDS))
    return "\n".join(f"{name:<{width}}  {line}" for name, line in COMMANDS.items())


def _user_error(message: str, status: int = 2) -> None:
    print(f"gaitbench: error: {message}", file=sys.stderr)
    sys.exit(status)


def _plugin_problems() -> str | None:
    """The installation's plugin problems as one line, or None."""
    from gaitbench.plugins import problems

    found = problems()
    return "; ".join(found) if found else None


@hydra.main(config_path=f"pkg://{CONFIG_MODULE}", config_name=CONFIG_NAME, version_base="1.3")
def _hydra_main(cfg: DictConfig) -> float:
    from gaitbench.config import ConfigError
    from gaitbench.hookspecs import TrackerUnavailable
    from gaitbench.progress import ProgressReporter
    from gaitbench.run import RunFailed, run

    try:
        result = run(cfg, extra_plugins=[ProgressReporter()])
    except ConfigError as error:
        _user_error(str(error))
    except (RunFailed, TrackerUnavailable) as error:
        _user_error(str(error), status=1)
    return result.best_fitness


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _plugins_arguments(argv: list[str]) -> bool:
    """Parse ``plugins [--check]``; True for ``--check``. Anything else is refused in one line."""
    from gaitbench.commands import ArgumentParser

    parser = ArgumentParser(
        prog="python -m gaitbench plugins",
        description="List every discovered plugin and what it provides.",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="also find clashes and forgotten @hookimpl, and run each option's contract tests",
    )
    return parser.parse_args(argv).check


def plugins_command() -> None:
    """List every discovered plugin and what it provides."""
    from rich.console import Console
    from rich.table import Table

    from gaitbench.plugins import KINDS, registry

    table = Table(title="gaitbench plugins")
    for column in ("kind", "name", "provided by"):
        table.add_column(column)
    entries = registry().entries
    for kind in KINDS:
        for name in sorted(entries[kind]):
            table.add_row(kind, name, entries[kind][name].provider)
    Console().print(table)


def main() -> None:
    """Dispatch the sub-commands; everything else is a Hydra run or multirun."""
    if sys.argv[1:2] == ["new-plugin"]:  # works on a broken installation too
        from gaitbench.scaffold import main as new_plugin

        sys.exit(new_plugin(sys.argv[2:]))
    if sys.argv[1:2] == ["plugins"] and _plugins_arguments(sys.argv[2:]):
        from gaitbench.plugin_check import main as check_plugins

        sys.exit(check_plugins())
    if sys.argv[1:2] == ["plugins"]:
        plugins_command()
        problems = _plugin_problems()
        if problems:
            _user_error(problems)
        return
    problems = _plugin_problems()
    if problems:
        _user_error(f"{problems} (python -m gaitbench plugins lists what did register)")
    command = sys.argv[1] if len(sys.argv) > 1 else ""
    if command in SUBCOMMANDS:
        module = importlib.import_module(SUBCOMMANDS[command])
        module.main(sys.argv[2:])
        return
    sys.argv[1:], moved = moved_overrides(sys.argv[1:])
    for note in moved:
        print(f"gaitbench: {note}", file=sys.stderr)
    # One BLAS thread per process: each evaluator worker already owns a core, and CMA-ES's
    # 87x87 linear algebra was ~100x slower with threads fighting over 2 cores.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    signal.signal(signal.SIGTERM, _raise_interrupt)
    os.environ[LAUNCH_ID_ENV] = secrets.token_hex(3)
    register_schemas()
    OmegaConf.register_new_resolver("gaitbench_commands", commands_listing, replace=True)
    from gaitbench.sweep import ending_stopped_sweeps

    try:
        with ending_stopped_sweeps():
            _hydra_main()
    except KeyboardInterrupt:  # the run and the sweep were ended KILLED and said so
        print(
            "gaitbench: interrupted; resume=<run id> continues a run, "
            "hydra.sweeper.skip_finished=[<parent run id>] a sweep",
            file=sys.stderr,
        )
        sys.exit(130)
