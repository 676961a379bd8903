"""mkdocs hook: writes reference/config.md, the configuration reference, at every build from the
structured configs (gaitbench/config_reference.py), so that the page cannot drift from them."""

from __future__ import annotations

from typing import Any

from mkdocs.structure.files import File, Files


def on_files(files: Files, config: Any) -> Files:
    from gaitbench.config_reference import markdown

    files.append(File.generated(config, "reference/config.md", content=markdown()))
    return files
