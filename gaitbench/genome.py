"""What a chromosome is: named genes, each with bounds and a plane of motion.

The gait model owns this description; optimisers read it (GA-3 needs the plane
partition, mutation needs the bounds) and never hard-code index ranges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SAGITTAL = "sagittal"
FRONTAL = "frontal"
PLANES = (SAGITTAL, FRONTAL)


@dataclass(frozen=True)
class GeneLayout:
    """Names, planes, kinds and bounds of every gene, in chromosome order.

    ``kinds`` say what a gene is in its equation (``poly``, ``A``, ``B``, ``C``), so
    mutation can use a scale per gene type.
    """

    names: tuple[str, ...]
    planes: tuple[str, ...]
    kinds: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.names)
        if not (len(self.planes) == len(self.kinds) == self.lower.size == self.upper.size == n):
            raise ValueError("gene layout: names, planes, kinds and bounds differ in length")
        if len(set(self.names)) != n:
            raise ValueError("gene layout: gene names are not unique")
        bad = set(self.planes) - set(PLANES)
        if bad:
            raise ValueError(f"gene layout: unknown planes {sorted(bad)}; allowed: {PLANES}")
        if np.any(self.lower > self.upper):
            raise ValueError("gene layout: a lower bound exceeds its upper bound")

    @property
    def size(self) -> int:
        return len(self.names)

    def plane_mask(self, plane: str) -> np.ndarray:
        """Boolean mask of the genes that move the robot in ``plane``."""
        return np.array([p == plane for p in self.planes])

    def check(self, chromosome: np.ndarray) -> np.ndarray:
        """Return ``chromosome`` as a float array, or raise ValueError saying what is wrong."""
        x = np.asarray(chromosome, dtype=float)
        if x.shape != (self.size,):
            raise ValueError(f"chromosome has {x.size} genes; this gait model needs {self.size}")
        bad = ~np.isfinite(x)
        if bad.any():
            names = [self.names[i] for i in np.flatnonzero(bad)[:5]]
            raise ValueError(f"chromosome has non-finite genes: {', '.join(names)}")
        return x
