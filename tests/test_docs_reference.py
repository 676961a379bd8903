"""The configuration reference (docs/reference/config.md, written at `mkdocs build`) against the
configs Hydra composes: every option of every group has a section, and every leaf key of it a
row. Composes only; nothing is simulated."""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import Any

import pytest
from omegaconf import DictConfig, OmegaConf

from gaitbench import config_reference
from gaitbench.config import CONFIG_MODULE, CONFIG_NAME, SCHEMA_SUFFIX, register_schemas


def leaf_paths(node: Any, prefix: str) -> Iterator[str]:
    """Every leaf of a plain config mapping: scalars, lists and empty mappings."""
    if isinstance(node, dict) and node:
        for key, value in node.items():
            yield from leaf_paths(value, f"{prefix}.{key}" if prefix else str(key))
    else:
        yield prefix


def sections(page: str) -> dict[str, list[str]]:
    """The key column of every table, by the heading above it (``sim=drake``, ``Top-level
    keys``)."""
    found: dict[str, list[str]] = {}
    heading = ""
    for line in page.splitlines():
        if line.startswith("## ") or line.startswith("### "):
            heading = line.split(" ", 1)[1]
            found[heading] = []
        match = re.match(r"\| `([^`]+)` \|", line)
        if match:
            found[heading].append(match.group(1))
    return found


@pytest.fixture(scope="module")
def composed() -> Iterator[dict[str, Any]]:
    """Every option of every group composed as ``python -m gaitbench <group>=<option>`` would,
    by ``group=option``, with the option's own config and the default config under ``""``."""
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    register_schemas()
    GlobalHydra.instance().clear()
    configs: dict[str, Any] = {}
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        loader: Any = GlobalHydra.instance().config_loader()  # its `repository` below
        configs[""] = compose(config_name=CONFIG_NAME)
        configs["groups"] = sorted(g for g in loader.list_groups("") if g != "hydra")
        for group in configs["groups"]:
            for name in loader.get_group_options(group):
                if name.endswith(SCHEMA_SUFFIX):
                    continue
                own = loader.repository.load_config(f"{group}/{name}")
                cfg = compose(
                    config_name=CONFIG_NAME,
                    overrides=[f"{group}={name}"],
                    return_hydra_config=True,
                )
                configs[f"{group}={name}"] = (cfg, own)
    GlobalHydra.instance().clear()
    yield configs


@pytest.fixture(scope="module")
def page() -> str:
    return config_reference.markdown()


class TestConfigReference:
    def test_covers_every_config_group(self, composed: dict[str, Any]) -> None:
        """Lists exactly the groups Hydra offers, so a new group needs a place on the page."""
        assert sorted(config_reference.GROUPS) == composed["groups"]

    def test_has_a_section_for_every_option(self, composed: dict[str, Any], page: str) -> None:
        """Gives every option of every group, plugin packages' included, its own section."""
        options = {key for key in composed if "=" in key}
        headed = {heading for heading in sections(page) if "=" in heading}
        assert options == headed

    def test_lists_every_leaf_key_of_every_option(
        self, composed: dict[str, Any], page: str
    ) -> None:
        """Has one row for each leaf key of an option's section, or, for an option that sets
        keys anywhere (problem, experiment), for each key its file sets, and no other rows."""
        rows = sections(page)
        for option, (cfg, own) in ((k, v) for k, v in composed.items() if "=" in k):
            group = option.split("=")[0]
            if (own.header or {}).get("package") == "_global_":
                expected = list(leaf_paths(OmegaConf.to_container(own.config), ""))
                absent = object()
                for path in expected:
                    assert OmegaConf.select(cfg, path, default=absent) is not absent, path
            else:
                expected = list(leaf_paths(OmegaConf.to_container(cfg[group]), group))
            assert sorted(rows[option]) == sorted(expected), option

    def test_lists_every_top_level_key(self, composed: dict[str, Any], page: str) -> None:
        """Has a row for every leaf key outside the groups' sections (seed, budget, final...)."""
        base: DictConfig = composed[""]
        plain = OmegaConf.to_container(base)
        assert isinstance(plain, dict)
        top = {k: v for k, v in plain.items() if k not in config_reference.SECTION_GROUPS}
        assert sorted(sections(page)["Top-level keys"]) == sorted(leaf_paths(top, ""))

    def test_describes_a_key_from_its_schema(self, page: str) -> None:
        """Takes a key's type, declared range and meaning from its schema field."""
        row = next(line for line in page.splitlines() if line.startswith("| `budget.evaluations`"))
        assert "int or None" in row and "null or >= 1" in row and "Evaluations asked for" in row

    def test_describes_a_shared_key_from_the_groups_base_config(self, page: str) -> None:
        """Describes a key the option's schema leaves bare by the group's base in gaitbench.api."""
        drake = page.split("### sim=drake", 1)[1].split("### ", 1)[0]
        row = next(line for line in drake.splitlines() if line.startswith("| `sim.max_seconds`"))
        assert "time limit" in row

    def test_says_what_every_key_means(self) -> None:
        """Gives every leaf key of every option a meaning: a ``#:`` comment on its schema field
        (or its base's), or a comment beside it in the option's YAML file."""
        bare = {
            f"{option.group}={option.name}: {key.path}"
            for option in config_reference.compose_all()
            for key in option.keys
            if not key.meaning
        }
        assert not bare

    def test_lists_experimental_keys_apart(self, page: str) -> None:
        """Keys marked experimental (gaitbench.checks.experimental) follow the option's other
        keys in a table of their own, said to be for simulator studies."""
        drake = page.split("### sim=drake", 1)[1].split("### ", 1)[0]
        main, studies = drake.split("**Experimental keys** of `sim=drake`", 1)
        assert "| `sim.time_step` |" in main and "| `sim.servo` |" not in main
        assert "| `sim.servo` |" in studies and "| `sim.integration_scheme` |" in studies
        assert "simulator studies" in studies
