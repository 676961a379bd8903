"""Built-in plugin ``gait=poly_tfs``: the paper's polynomial + truncated-Fourier gait model.

Light on purpose: the model (numpy) and the fit (scipy, matplotlib) load when the factory
runs, not when the plugin manager imports this module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import DictConfig, OmegaConf

from gaitbench.hookspecs import hookimpl


@dataclass
class InitConfig:
    """How ``initial_population`` draws chromosomes."""

    #: ``around_reference`` (reference + Gaussian noise) or ``uniform`` over the bounds.
    kind: str = "around_reference"
    #: Noise standard deviation as a share of each gene's bound width.
    sigma: float = 0.02
    #: Row 0 is the reference itself (around_reference only).
    include_reference: bool = True


@dataclass
class BoundsConfig:
    """Half-widths of the gene bounds around the reference, per gene type."""

    #: Polynomial coefficients (rad); in centred time each moves the curve by at most this.
    poly: float = 0.10
    #: Fourier amplitudes A (rad).
    A: float = 0.10
    #: Fourier phases C (rad), conditioned only; literal phases are free within +-pi.
    C: float = 0.30
    #: Literal only: B is free in [0, literal_b_max * 2 pi / step_seconds].
    literal_b_max: float = 2.0


@dataclass
class PolyTfsConfig:
    """Schema of ``gait=poly_tfs``; the gene count follows from degree, terms and sharing."""

    plugin: str = "poly_tfs"
    #: One step; a gait cycle is two mirrored steps.
    step_seconds: float = 0.48
    #: ``conditioned`` (centred time, B in bands) or ``literal`` (raw seconds, free B).
    parameterisation: str = "conditioned"
    poly_degree: int = 4
    tfs_terms: int = 3
    #: One hip-yaw equation drives both legs (gives the paper's 87 genes with the defaults).
    share_yaw: bool = True
    #: One hip-roll and one ankle-roll equation for both legs (Section 3.2's other reading).
    share_frontal: bool = False
    bounds: BoundsConfig = field(default_factory=BoundsConfig)
    #: Spacing of the trajectory's knots (the simulator holds them first-order).
    knot_seconds: float = 0.01
    #: Cross-fade between consecutive steps' equations at every step boundary.
    blend_seconds: float = 0.04
    #: If > 0, the gait is ramped in from the walk-ready posture over this long. Off by
    #: default: starting at the gait's first knot walked better (docs/gait-model.md).
    ramp_seconds: float = 0.0
    init: InitConfig = field(default_factory=InitConfig)
    #: A JSON with the reference chromosome (``names``/``values``); null: the shipped one.
    reference: str | None = None


def default_gait_config(**overrides: Any) -> DictConfig:
    """The default ``gait=poly_tfs`` config; nested keys as ``init__sigma=0.1`` or a dict."""
    cfg = OmegaConf.structured(PolyTfsConfig)
    for key, value in overrides.items():
        OmegaConf.update(cfg, key.replace("__", "."), value, merge=True)
    return cfg


def make_gait_model(gait_cfg: Any) -> Any:
    """Factory registered as ``poly_tfs``: a :class:`~.model.PolyTfsModel` for ``gait_cfg``."""
    from gaitbench_plugins.poly_tfs.model import PolyTfsModel

    if not isinstance(gait_cfg, DictConfig):
        gait_cfg = OmegaConf.structured(gait_cfg)
    return PolyTfsModel(gait_cfg)


@hookimpl
def gaitbench_register_gait_models(register: Any) -> None:
    register("poly_tfs", make_gait_model)


@hookimpl
def gaitbench_register_configs(register: Any) -> None:
    register("gait", "poly_tfs_schema", PolyTfsConfig)
