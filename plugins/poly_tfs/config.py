"""The schema of ``gait=poly_tfs`` and its cross-key check (no numpy: the plugin module and
the model both read it)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from gaitbench.checks import ranged

PARAMETERISATIONS = ("conditioned", "literal")
INIT_KINDS = ("around_reference", "uniform")


@dataclass
class InitConfig:
    """How ``initial_population`` draws chromosomes."""

    #: ``around_reference`` (reference + Gaussian noise) or ``uniform`` over the bounds.
    kind: str = ranged("around_reference", choices=INIT_KINDS)
    #: Noise standard deviation as a share of each gene's bound width.
    sigma: float = ranged(0.02, ge=0)
    #: Row 0 is the reference itself (around_reference only).
    include_reference: bool = True


@dataclass
class BoundsConfig:
    """Half-widths of the gene bounds around the reference, per gene type."""

    #: Polynomial coefficients (rad); in centred time each moves the curve by at most this.
    poly: float = ranged(0.10, gt=0)
    #: Fourier amplitudes A (rad).
    A: float = ranged(0.10, gt=0)
    #: Fourier phases C (rad), conditioned only; literal phases are free within +-pi.
    C: float = ranged(0.30, gt=0, le=math.pi)
    #: Literal only: B is free in [0, literal_b_max * 2 pi / step_seconds].
    literal_b_max: float = ranged(2.0, gt=0)


@dataclass
class PolyTfsConfig:
    """Schema of ``gait=poly_tfs``; the gene count follows from degree, terms and sharing."""

    plugin: str = "poly_tfs"
    #: One step; a gait cycle is two mirrored steps.
    step_seconds: float = ranged(0.48, gt=0)
    #: ``conditioned`` (centred time, B in bands) or ``literal`` (raw seconds, free B).
    parameterisation: str = ranged("conditioned", choices=PARAMETERISATIONS)
    #: At least linear: a constant polynomial holds the support leg's pitch joints still.
    poly_degree: int = ranged(4, ge=1)
    tfs_terms: int = ranged(3, ge=1)
    #: One hip-yaw equation drives both legs (gives the paper's 87 genes with the defaults).
    share_yaw: bool = True
    #: One hip-roll and one ankle-roll equation for both legs (Section 3.2's other reading).
    share_frontal: bool = False
    bounds: BoundsConfig = field(default_factory=BoundsConfig)
    #: Spacing of the trajectory's knots (the simulator holds them first-order).
    knot_seconds: float = ranged(0.01, gt=0)
    #: Cross-fade between consecutive steps' equations at every step boundary.
    blend_seconds: float = ranged(0.04, ge=0)
    #: If > 0, the gait is ramped in from the walk-ready posture over this long. Off by
    #: default: starting at the gait's first knot walked better (docs/gait-model.md).
    ramp_seconds: float = ranged(0.0, ge=0)
    init: InitConfig = field(default_factory=InitConfig)
    #: A JSON with the reference chromosome (``names``/``values``); null: the shipped one.
    reference: str | None = None


def default_gait_config(**overrides: Any) -> DictConfig:
    """The default ``gait=poly_tfs`` config; nested keys as ``init__sigma=0.1`` or a dict."""
    cfg = OmegaConf.structured(PolyTfsConfig)
    for key, value in overrides.items():
        OmegaConf.update(cfg, key.replace("__", "."), value, merge=True)
    return cfg


def check_gait_config(cfg: Any) -> None:
    """The cross-key rules of ``gait`` (single ranges are on the schema): the time grid must fit
    in a step and an episode, and the reference file must exist (its content is checked when
    the model is built, still before the run starts)."""
    gait, max_seconds = cfg.gait, float(cfg.sim.max_seconds)
    step = float(gait.step_seconds)
    for key in ("knot_seconds", "blend_seconds"):
        if not float(gait[key]) < step:
            raise ValueError(
                f"gait.{key}={gait[key]} must be < gait.step_seconds={step} (one step)"
            )
    if not float(gait.knot_seconds) < max_seconds:
        raise ValueError(
            f"gait.knot_seconds={gait.knot_seconds} must be < sim.max_seconds={max_seconds}: "
            "a trajectory needs two knots"
        )
    if gait.reference is not None and not Path(gait.reference).is_file():
        raise ValueError(f"gait.reference={gait.reference!r}: no such file")
