"""The paper's equations: which joint of which leg each Eq. 1 polynomial and Eq. 2 truncated
Fourier series drives, their frequency bands and the gene count of a layout (numpy only; the
model and the fit both read them)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gaitbench.genome import FRONTAL, SAGITTAL

#: Per-leg joint order inside a step's role vector (support leg then swing leg).
LEG = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
#: Mirror of one leg's angles onto the other: roll and yaw flip, pitch joints keep their sign.
MIRROR = np.array([-1.0, -1.0, 1.0, 1.0, 1.0, -1.0])

REFERENCE_PATH = Path(__file__).with_name("reference.json")


@dataclass(frozen=True)
class Equation:
    """One equation of the model and the role-vector slots (0-5 support, 6-11 swing) it drives."""

    name: str
    kind: str
    plane: str
    slots: tuple[int, ...]


def _slot(role: str, joint: str) -> int:
    return (0 if role == "support" else 6) + LEG.index(joint)


def equations(share_yaw: bool = True, share_frontal: bool = False) -> tuple[Equation, ...]:
    """The model's equations in chromosome order (Fig. 4: polynomials first, then TFS).

    A shared equation (``both.<joint>``) drives the joint of both legs with the same angle
    (about the same +axis), which is how hip sway moves both hip rolls in a step. Yaw is
    grouped with the frontal plane: GA-3 swaps "all pitches" against everything else.
    """
    eqs = [Equation(f"support.{j}", "poly", SAGITTAL, (_slot("support", j),)) for j in LEG[2:5]]
    eqs += [Equation(f"swing.{j}", "tfs", SAGITTAL, (_slot("swing", j),)) for j in LEG[2:5]]
    frontal = [("hip_yaw", share_yaw), ("hip_roll", share_frontal), ("ankle_roll", share_frontal)]
    for joint, shared in frontal:
        if shared:
            slots = (_slot("support", joint), _slot("swing", joint))
            eqs.append(Equation(f"both.{joint}", "tfs", FRONTAL, slots))
    for role in ("support", "swing"):
        for joint, shared in frontal:
            if not shared:
                eqs.append(Equation(f"{role}.{joint}", "tfs", FRONTAL, (_slot(role, joint),)))
    return tuple(eqs)


def frequency_bands(terms: int, step_seconds: float) -> np.ndarray:
    """B bands (terms, 2) in rad/s, as multiples of the step frequency w = 2 pi / T.

    Term 1 lies in [0, 0.25] w (an offset and a slow trend, since Eq. 2 has no constant);
    term i >= 2 in [0.3, 0.9] w shifted by 0.65 w per term, so the bands cover the cycle
    frequency w/2, the step frequency w and the swing phase's 1.25 w. Disjoint bands stop
    fits from choosing beating pairs of nearly equal frequencies.
    """
    w = 2 * np.pi / step_seconds
    bands = [(0.0, 0.25)] + [
        (0.3 + 0.65 * (i - 2), 0.9 + 0.65 * (i - 2)) for i in range(2, terms + 1)
    ]
    return np.array(bands) * w


def gene_count(gait_cfg: Any) -> int:
    """How many genes ``gait_cfg``'s layout has (its equations' coefficients)."""
    eqs = equations(bool(gait_cfg.share_yaw), bool(gait_cfg.share_frontal))
    per_eq = {"poly": int(gait_cfg.poly_degree) + 1, "tfs": 3 * int(gait_cfg.tfs_terms)}
    return sum(per_eq[e.kind] for e in eqs)


def role_names() -> list[str]:
    """The columns of a step's role vector: ``support.<joint>`` then ``swing.<joint>``."""
    return [f"{role}.{joint}" for role in ("support", "swing") for joint in LEG]
