"""The configuration reference (``docs/reference/config.md``), written from the configs themselves.

Every option of every config group is composed as ``python -m gaitbench <group>=<option>``
would compose it, and every leaf key of it is described from its structured config: the type
of the schema field, the range the schema declares (:func:`gaitbench.checks.ranged`), the value
the option gives it, and the ``#:`` comment above the field. A key whose field has no such
comment is described by the comment beside it in the option's YAML file, if any. The docs build
(``docs/_hooks/config_reference.py``) writes the page at every ``mkdocs build``, so it cannot
drift from the code; ``tests/test_docs_reference.py`` checks that it lists every leaf key.

Options that set keys elsewhere (``problem``, ``experiment``: ``# @package _global_``) are
listed by the keys their own file sets, and the groups they select.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

from omegaconf import DictConfig, OmegaConf

from gaitbench import api
from gaitbench.checks import EXPERIMENTAL, RANGE
from gaitbench.config import CONFIG_MODULE, CONFIG_NAME, SCHEMA_SUFFIX, register_schemas

#: The groups whose option fills one section of the config, in the order of conf/config.yaml.
SECTION_GROUPS = ("sim", "gait", "fitness", "optimizer", "evaluator", "tracker", "world")
#: The groups whose options set keys anywhere (``# @package _global_``).
GLOBAL_GROUPS = ("problem", "experiment")
GROUPS = SECTION_GROUPS + GLOBAL_GROUPS

#: What each group chooses, for the page's group headings.
GROUP_SUMMARIES = {
    "sim": "the simulator: engine, time step, servo and episode rules",
    "gait": "the gait model: how a chromosome becomes joint trajectories",
    "fitness": "the fitness function that scores an episode",
    "optimizer": "the optimiser and its operators",
    "evaluator": "where and how many episodes run at once",
    "tracker": "where runs are logged",
    "world": "the worlds each evaluation's episodes run in",
    "problem": "what is optimised: initial distribution, box, fitness, budget and targets",
    "experiment": "presets that pin a whole protocol, sweep included",
}

#: The base config of each group in :mod:`gaitbench.api`: a key an option's schema leaves
#: undescribed is described by its base, whose keys the core reads from every option.
GROUP_BASES: dict[str, type] = {
    "sim": api.SimulatorConfig,
    "gait": api.GaitModelConfig,
    "fitness": api.FitnessConfig,
    "optimizer": api.OptimizerConfig,
    "evaluator": api.EvaluatorConfig,
    "tracker": api.TrackerConfig,
}
#: The keys every option of a group has, as gaitbench.api's ``SimulatorConfig.plugin`` and
#: ``OptimizerConfig`` describe them.
COMMON_KEYS = {
    "plugin": "The registered name of the code that runs (`register(name, factory)`; "
    "`python -m gaitbench plugins` lists them).",
    "name": "Only a label: the MLflow tag `optimizer` and the report's rows.",
}


@dataclass(frozen=True)
class Key:
    """One leaf key: its dotted path, type, allowed values, value and meaning."""

    path: str
    type: str
    allowed: str
    value: str
    meaning: str
    #: Marked :func:`gaitbench.checks.experimental`: listed apart from the option's other keys.
    experimental: bool = False


@dataclass(frozen=True)
class Option:
    """One option of a group (``sim=drake``), or the top-level keys (``group`` ``""``)."""

    group: str
    name: str
    source: str
    summary: str
    keys: tuple[Key, ...]
    selects: tuple[str, ...] = ()


# --- reading descriptions -------------------------------------------------------------------


@cache
def field_comments(cls: type) -> dict[str, str]:
    """The ``#:`` comment block above each field of ``cls``'s own body, by field name."""
    try:
        source = inspect.getsource(cls)
    except (OSError, TypeError):
        return {}
    comments: dict[str, str] = {}
    block: list[str] = []
    for line in source.splitlines()[1:]:
        stripped = line.strip()
        if stripped.startswith("#:"):
            block.append(stripped[2:].strip())
            continue
        match = re.match(r"(\w+)\s*:", stripped)
        if match and block:
            comments[match.group(1)] = " ".join(block)
        block = []
    return comments


def field_doc(cls: type, name: str) -> str:
    """The ``#:`` comment of field ``name``, from the nearest class of ``cls``'s MRO with one."""
    for base in cls.__mro__:
        if dataclasses.is_dataclass(base):
            comment = field_comments(base).get(name)
            if comment:
                return comment
    return ""


def summary_of(doc: str | None) -> str:
    """The first paragraph of a docstring, on one line."""
    return " ".join((inspect.cleandoc(doc or "").split("\n\n") or [""])[0].split())


def option_file(group: str, name: str) -> str | None:
    """The text of ``conf/<group>/<name>.yaml``, or None for an option stored in code."""
    path = resources.files(CONFIG_MODULE) / group / f"{name}.yaml"
    return path.read_text(encoding="utf-8") if path.is_file() else None


def yaml_comments(text: str, prefix: str = "") -> tuple[str, dict[str, str]]:
    """A YAML file's header comment as Markdown (its indented lines, commands, as a code block),
    and the comment beside (or the block above) each key, by dotted path under ``prefix``."""
    header: list[str] = []
    comments: dict[str, str] = {}
    stack: list[tuple[int, str]] = []
    block: list[str] = []
    seen_key = False
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("#"):
            if not seen_key and not stripped.startswith("# @package"):
                header.append(stripped[1:].removeprefix(" "))
            elif seen_key:
                block.append(stripped.lstrip("#").strip())
            continue
        match = re.match(r"(\s*)([A-Za-z_]\w*):(.*)$", line)
        if not match:
            block = []
            continue
        seen_key = True
        indent, key, rest = len(match.group(1)), match.group(2), match.group(3)
        while stack and stack[-1][0] >= indent:
            stack.pop()
        stack.append((indent, key))
        path = ".".join([prefix, *(k for _, k in stack)] if prefix else [k for _, k in stack])
        beside = rest.split(" #", 1)[1].strip() if " #" in rest else ""
        if beside or block:
            comments[path] = beside or " ".join(block)
        block = []
    return header_markdown(header), comments


def header_markdown(lines: list[str]) -> str:
    """Comment lines as Markdown: prose joined into paragraphs, indented lines as a code block."""
    parts: list[str] = []
    prose: list[str] = []
    code: list[str] = []
    for line in [*lines, ""]:
        if line.startswith(" ") and line.strip():
            if prose:
                parts.append(prose_markdown(" ".join(prose)))
                prose = []
            code.append(line.strip())
            continue
        if code:
            parts.append("```bash\n" + "\n".join(code) + "\n```")
            code = []
        if line.strip():
            prose.append(line.strip())
    if prose:
        parts.append(prose_markdown(" ".join(prose)))
    return "\n\n".join(parts)


# --- formatting -----------------------------------------------------------------------------


def yaml_value(value: Any) -> str:
    """A value as it is written on the command line or in YAML."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(yaml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {yaml_value(v)}" for k, v in value.items()) + "}"
    return str(value)


def prose_markdown(text: str) -> str:
    """reST markup of docstrings and comments as Markdown."""
    text = re.sub(r":\w+:`~?([^`]+)`", r"`\1`", text)
    return text.replace("``", "`")


def markdown_text(text: str) -> str:
    """reST markup of docstrings and comments as Markdown, safe in a table cell."""
    return prose_markdown(text).replace("|", "\\|")


def class_summary(cls: Any) -> str:
    """The first paragraph of the nearest docstring in ``cls``'s MRO that is not the one
    ``dataclass`` writes (``Name(field: type = default, ...)``)."""
    for base in getattr(cls, "__mro__", ()):
        doc = base.__doc__ or ""
        if doc and not doc.startswith(f"{base.__name__}("):
            return prose_markdown(summary_of(doc))
    return ""


# --- walking the composed configs -------------------------------------------------------------


def leaves(node: Any, prefix: str) -> Iterator[tuple[str, Any]]:
    """Every leaf of a config node as (dotted path, value): scalars, lists, empty mappings."""
    if isinstance(node, dict) and node:
        for key, value in node.items():
            yield from leaves(value, f"{prefix}.{key}" if prefix else str(key))
    else:
        yield prefix, node


def describe(cfg: DictConfig, path: str, value: Any, fallback: dict[str, str]) -> Key:
    """The reference row of the leaf at ``path`` of the composed ``cfg``."""
    parent_path, _, name = path.rpartition(".")
    parent = OmegaConf.select(cfg, parent_path) if parent_path else cfg
    schema = OmegaConf.get_type(parent) if isinstance(parent, DictConfig) else None
    type_name, allowed, meaning, marked = "", "", "", False
    fields = (
        {f.name: f for f in dataclasses.fields(schema)} if dataclasses.is_dataclass(schema) else {}
    )
    if name in fields and isinstance(schema, type):
        field = fields[name]
        type_name = str(field.type)
        meaning = field_doc(schema, name)
        if not meaning and parent_path in GROUP_BASES:
            meaning = field_doc(GROUP_BASES[parent_path], name) or COMMON_KEYS.get(name, "")
        if not meaning and type_name.startswith("dict"):
            meaning = f"a mapping without schema, passed on as is: {class_summary(schema)}"
        marked = bool(field.metadata.get(EXPERIMENTAL))
        declared = field.metadata.get(RANGE)
        if declared is not None:
            allowed = ("null or " if field.default is None else "") + declared.describe()
    else:
        type_name = "any" if value is None else type(value).__name__
        if parent_path:
            meaning = f"an entry of `{parent_path}`, a mapping without schema"
            owner_path = parent_path.rpartition(".")[0]
            owner = OmegaConf.select(cfg, owner_path) if owner_path else cfg
            if isinstance(owner, DictConfig):
                meaning += f" ({class_summary(OmegaConf.get_type(owner))})"
    beside = fallback.get(path, "")
    if meaning and beside and beside not in meaning:
        # The option file's comment (a unit, the choices, a source) beside the description.
        meaning = f"{meaning} Option file: {beside}"
    meaning = meaning or beside
    return Key(
        path=path,
        type=type_name.replace("|", "or"),
        allowed=allowed,
        value=yaml_value(value),
        meaning=meaning,
        experimental=marked,
    )


def compose_all() -> list[Option]:
    """The top-level keys and every option of every group, composed."""
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    register_schemas()
    GlobalHydra.instance().clear()
    options: list[Option] = []
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        base = compose(config_name=CONFIG_NAME)
        plain = OmegaConf.to_container(base, resolve=False)
        assert isinstance(plain, dict)
        top = {k: v for k, v in plain.items() if k not in SECTION_GROUPS}
        options.append(
            Option(
                group="",
                name="top-level keys",
                source="gaitbench/config.py",
                summary="",
                keys=tuple(describe(base, path, value, {}) for path, value in leaves(top, "")),
            )
        )
        for group in GROUPS:
            for name in sorted(loader.get_group_options(group)):
                if name.endswith(SCHEMA_SUFFIX):
                    continue
                options.append(compose_option(loader, compose, group, name))
    GlobalHydra.instance().clear()
    return options


def compose_option(loader: Any, compose: Any, group: str, name: str) -> Option:
    """One option, composed as ``python -m gaitbench <group>=<name>`` would."""
    # The option's own config, defaults list and package header, as Hydra's loader reads them
    # (its ``repository``: Hydra 1.3's ConfigLoaderImpl; pyproject.toml holds hydra-core < 1.4).
    loaded = loader.repository.load_config(f"{group}/{name}")
    text = option_file(group, name)
    is_global = (loaded.header or {}).get("package") == "_global_"
    header, comments = yaml_comments(text, "" if is_global else group) if text else ("", {})
    # An option extending another of its group (gait=poly_tfs_literal) shares its comments.
    selects: list[str] = []
    for default in loaded.defaults_list or []:
        target = getattr(default, "path", None)
        if target and target != "_self_" and not target.endswith(SCHEMA_SUFFIX):
            parent_text = option_file(group, target)
            if parent_text:
                comments = {**yaml_comments(parent_text, group)[1], **comments}
        if getattr(default, "override", False):
            selects.append(f"{default.group.lstrip('/')}={default.value}")
    source = f"`conf/{group}/{name}.yaml`" if text else f"registered by `{loaded.provider}`"
    # A section's values are the option's own: without the default problem, which would
    # change some of them (problem=uniform sets gait.init.kind).
    overrides = [f"{group}={name}"] if is_global else ["~problem", f"{group}={name}"]
    cfg = compose(config_name=CONFIG_NAME, overrides=overrides, return_hydra_config=is_global)
    if is_global:
        own = OmegaConf.to_container(loaded.config, resolve=False)
        assert isinstance(own, dict)
        keys = tuple(describe_global(cfg, path, value, comments) for path, value in leaves(own, ""))
        summary = header
    else:
        section = cfg[group]
        schema = OmegaConf.get_type(section)
        plain = OmegaConf.to_container(section, resolve=False)
        assert isinstance(plain, dict)
        keys = tuple(describe(cfg, path, value, comments) for path, value in leaves(plain, group))
        summary = header or class_summary(schema)
        if schema is not None:
            source += f"; schema `{schema.__name__}` (`{schema.__module__}`)"
    return Option(group, name, source, summary, keys, tuple(selects))


def describe_global(cfg: DictConfig, path: str, value: Any, comments: dict[str, str]) -> Key:
    """A key a ``_global_`` option sets; the sweep's parameters are described as such."""
    if path.startswith("hydra.sweeper.params."):
        swept = path.removeprefix("hydra.sweeper.params.")
        return Key(
            path=path,
            type="str",
            allowed="",
            value=yaml_value(value),
            meaning=f"`--multirun` sweeps `{swept}` over these values, one job per combination",
        )
    return describe(cfg, path, value, comments)


# --- the page -------------------------------------------------------------------------------


def table(keys: tuple[Key, ...]) -> list[str]:
    rows = ["| key | type | allowed | value | meaning |", "|---|---|---|---|---|"]
    for key in keys:
        value = markdown_text(key.value).replace("`", "")
        rows.append(
            f"| `{key.path}` | {markdown_text(key.type)} | {markdown_text(key.allowed)} "
            f"| `{value}` | {markdown_text(key.meaning)} |"
        )
    return rows


def markdown(options: list[Option] | None = None) -> str:
    """The reference page."""
    options = compose_all() if options is None else options
    lines = [
        "# Configuration reference",
        "",
        "Every option of every config group, and every key it sets. This page is written from",
        "the structured configs at every `mkdocs build` (`gaitbench/config_reference.py`), so",
        "it lists exactly what `python -m gaitbench` composes:",
        "",
        "- **type**: the schema field's;",
        "- **allowed**: the range the schema declares, checked before anything runs (the",
        "  plugins check the rest, naming the key and what is allowed);",
        "- **value**: what the option sets, before a `problem` option changes some of it",
        "  (`problem=uniform`, the default, sets `gait.init.kind=uniform`); for the top-level",
        "  keys, what `python -m gaitbench` with no overrides runs with;",
        "- **meaning**: the field's description in the code, then the option file's comment.",
        "",
        "Options registered by installed plugin packages (`extras/`) are included. Override",
        "any key on the command line (`python -m gaitbench sim=mujoco sim.time_step=0.001`);",
        "`python -m gaitbench --cfg job` prints the config a command line composes, and",
        "[Bad input and failed runs](../config-checks.md) says how a wrong key or value is",
        "refused.",
        "",
    ]
    top = [o for o in options if not o.group]
    for option in top:
        lines += [
            "## Top-level keys",
            "",
            f"Defined by `GaitbenchConfig` in `{option.source}`; `problem.*` and",
            "`budget.evaluations` are set by the `problem` option (default `problem=uniform`).",
            "",
            *table(option.keys),
            "",
        ]
    for group in GROUPS:
        members = [o for o in options if o.group == group]
        lines += [
            f"## {group}",
            "",
            f"{GROUP_SUMMARIES[group].capitalize()}: "
            + ", ".join(f"[`{group}={o.name}`](#{group}{o.name})" for o in members)
            + ".",
            "",
        ]
        for option in members:
            lines += [f"### {group}={option.name}", "", f"Source: {option.source}."]
            if option.summary:
                lines += ["", option.summary]
            if option.selects:
                lines += ["", "Selects " + ", ".join(f"`{s}`" for s in option.selects) + "."]
            regular = tuple(k for k in option.keys if not k.experimental)
            lines += ["", *table(regular), ""]
            studies = tuple(k for k in option.keys if k.experimental)
            if studies:
                lines += [
                    f"**Experimental keys** of `{group}={option.name}`: they move the physics "
                    "away from the calibrated defaults, for simulator studies; every published "
                    "result ran with these values unless it says otherwise.",
                    "",
                    *table(studies),
                    "",
                ]
    # The tables in a block the site's stylesheet knows (keys on one line: md_in_html).
    body = "\n".join(lines[1:])
    return f'{lines[0]}\n\n<div class="config-reference" markdown>\n{body}\n</div>\n'
