"""The versions a run's numbers depend on, recorded with every run and compared by the report.

A chaotic gait amplifies a last-bit difference between two releases of an engine or a library
into another episode, so two runs are paired only knowing what made each. Read from the
installed distributions' metadata: nothing here imports an engine.
"""

from __future__ import annotations

import importlib.metadata
import platform
import re
import subprocess
from collections.abc import Iterable, Mapping
from pathlib import Path

from gaitbench import __version__

#: The distributions every run records, beside Python and gaitbench itself.
PACKAGES = ("numpy", "scipy", "pymoo", "drake", "mujoco")
#: How the versions are stored among a run's tags: ``versions.<name>``.
TAG_PREFIX = "versions."
COMMIT = "gaitbench.commit"
DIRTY = "gaitbench.dirty"
#: Keys that differ between runs of one study without changing its physics or its library
#: code (a sweep run over two commits): shown, not warned about.
PROVENANCE = (COMMIT, DIRTY)


def installed(distribution: str) -> str:
    """The installed version of ``distribution``, or ``absent``."""
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "absent"


def source_state() -> tuple[str, str]:
    """The git commit gaitbench runs from and whether its tracked files differ from it
    (``true``/``false``); ``unknown`` for both outside a checkout (an installed wheel)."""
    here = Path(__file__).parent
    try:
        commit = _git(here, "rev-parse", "HEAD")
        changed = _git(here, "status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "unknown", "unknown"
    if not commit:
        return "unknown", "unknown"
    return commit, "true" if changed else "false"


def _git(folder: Path, *args: str) -> str:
    out = subprocess.run(
        ["git", *args], cwd=folder, capture_output=True, text=True, timeout=10, check=True
    )
    return out.stdout.strip()


def library_of(obj: object) -> dict[str, str]:
    """The distribution that provides ``obj`` (e.g. an optimiser's factory) and the
    distributions it requires, by version; empty for gaitbench's own plugins, whose
    libraries are in :data:`PACKAGES`."""
    package = getattr(obj, "__module__", "").split(".")[0]
    dists = importlib.metadata.packages_distributions().get(package, [])
    out: dict[str, str] = {}
    for dist in dists:
        if dist == "gaitbench":
            continue
        out[dist] = installed(dist)
        for requirement in importlib.metadata.requires(dist) or []:
            if ";" in requirement:  # an extra's or a platform's requirement
                continue
            name = re.split(r"[\s<>=!~\[(]", requirement, maxsplit=1)[0]
            if name.lower() != "gaitbench":
                out[name] = installed(name)
    return out


def of_run(optimizer_factory: object = None) -> dict[str, str]:
    """Everything a run records: Python, gaitbench (version, commit, dirty), the
    :data:`PACKAGES`, and the optimiser's own library where it comes from one."""
    commit, dirty = source_state()
    versions = {
        "python": platform.python_version(),
        "gaitbench": __version__,
        COMMIT: commit,
        DIRTY: dirty,
    }
    versions.update({name: installed(name) for name in PACKAGES})
    if optimizer_factory is not None:
        versions.update(library_of(optimizer_factory))
    return versions


def as_tags(versions: Mapping[str, str]) -> dict[str, str]:
    """``versions`` as tags: ``versions.<name>``."""
    return {f"{TAG_PREFIX}{name}": value for name, value in versions.items()}


def from_tags(tags: Mapping[str, str]) -> dict[str, str]:
    """The versions among a run's tags; empty for a run logged before they were recorded."""
    return {key[len(TAG_PREFIX) :]: v for key, v in tags.items() if key.startswith(TAG_PREFIX)}


def differing(runs: Iterable[Mapping[str, str]]) -> dict[str, list[str]]:
    """Name -> the sorted distinct versions, for every name whose version differs between
    ``runs`` (a run that did not record a name counts as ``unrecorded``), leaving out
    :data:`PROVENANCE`."""
    runs = list(runs)
    names = sorted({name for run in runs for name in run} - set(PROVENANCE))
    seen = {name: sorted({run.get(name, "unrecorded") for run in runs}) for name in names}
    return {name: values for name, values in seen.items() if len(values) > 1}


def describe(differences: Mapping[str, list[str]]) -> str:
    """One line naming what differs, e.g. ``mujoco 4.0.1 / 4.2.0; numpy 2.4.6 / 2.5.5``."""
    return "; ".join(f"{name} {' / '.join(values)}" for name, values in differences.items())
