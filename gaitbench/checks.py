"""Ranges declared on the config schemas, and the one generic check that reads them.

A schema field says what it allows beside its default (``step_seconds: float = ranged(0.48,
gt=0)``), so a simple range is written once, next to the key it governs, and
:func:`check_section` enforces it for every section, built-in or third-party, before anything
is simulated or tracked. It also refuses keys a section's schema lacks (``+gait.foo=1``), which
Hydra's ``+`` would otherwise add silently. Checks that involve several keys stay in the
plugins' ``gaitbench_check_config``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from omegaconf import DictConfig, OmegaConf

#: The dataclass field metadata key that holds a field's :class:`Range`.
RANGE = "gaitbench.range"
#: The dataclass field metadata key that marks a key as experimental (:func:`experimental`).
EXPERIMENTAL = "gaitbench.experimental"


@dataclass(frozen=True)
class Range:
    """Bounds on a number (any of them may be absent), or the allowed values of a string."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[str, ...] | None = None

    def allows(self, value: Any) -> bool:
        if self.choices is not None:
            return value in self.choices
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        # Written as "not below" so that NaN fails every bound.
        return not (
            (self.gt is not None and not value > self.gt)
            or (self.ge is not None and not value >= self.ge)
            or (self.lt is not None and not value < self.lt)
            or (self.le is not None and not value <= self.le)
        )

    def describe(self) -> str:
        if self.choices is not None:
            return "one of " + ", ".join(self.choices)
        bounds = [
            f"{sign} {bound:g}"
            for sign, bound in ((">", self.gt), (">=", self.ge), ("<", self.lt), ("<=", self.le))
            if bound is not None
        ]
        return " and ".join(bounds)


def ranged(
    default: Any,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: tuple[str, ...] | None = None,
) -> Any:
    """A dataclass field with ``default`` whose value :func:`check_section` keeps in range."""
    return dataclasses.field(
        default=default, metadata={RANGE: Range(gt=gt, ge=ge, lt=lt, le=le, choices=choices)}
    )


def experimental(default: Any, **declared: Any) -> Any:
    """A field like :func:`ranged` for a key that moves the physics away from the calibrated
    defaults, kept for simulator studies: the configuration reference lists such keys apart,
    as experimental; every published result ran with their defaults, unless it says so."""
    metadata = {**ranged(default, **declared).metadata} if declared else {}
    return dataclasses.field(default=default, metadata={**metadata, EXPERIMENTAL: True})


def check_section(path: str, node: DictConfig) -> None:
    """Raise ValueError naming the first key of ``node`` that its schema lacks or that is out of
    its declared range; nested sections are checked too. ``path`` is where ``node`` sits
    (``""`` for the whole config). A section with no dataclass schema (a plain mapping such as
    a baseline's pymoo ``options``) is free-form and not checked."""
    schema = OmegaConf.get_type(node)
    if not dataclasses.is_dataclass(schema):
        return
    fields = {f.name: f for f in dataclasses.fields(schema)}
    for key in node:
        name = f"{path}.{key}" if path else str(key)
        if key not in fields:
            where = f"{path} ({schema.__name__})" if path else "the config"
            raise ValueError(f"{name} is not a setting of {where}; allowed: {', '.join(fields)}")
        if OmegaConf.is_missing(node, key):
            continue
        value = node[key]
        allowed = fields[key].metadata.get(RANGE)
        # A field whose default is None is Optional: null passes (OmegaConf's type check
        # already refuses null on any other field), and the message says it is allowed.
        optional = fields[key].default is None
        if allowed is not None and not (optional and value is None) and not allowed.allows(value):
            describe = ("null or " if optional else "") + allowed.describe()
            raise ValueError(f"{name}={value!r} is out of range; allowed: {describe}")
        if isinstance(value, DictConfig):
            check_section(name, value)
