"""What one simulated evaluation produced: the simulator's output, the fitness's input."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Episode:
    """The record of one episode, from reset to termination.

    ``interval_xy`` holds the base x/y at the start and after every two steps
    (one gait cycle), which is what the paper's Eq. 3 sums over; the last row is
    the position where the episode ended if it ended mid-interval.
    ``base_path`` is (t, x, y, z) at a coarse rate for plots and drift.
    ``termination`` is one of ``goal``, ``timeout``, ``fell``, ``failed``.
    """

    interval_xy: np.ndarray
    interval_times: np.ndarray
    base_path: np.ndarray
    termination: str
    sim_seconds: float
    wall_seconds: float
    fall_time: float | None = None
    goal_time: float | None = None
    tracking_rms: float = float("nan")
    failure: str | None = None
    #: One gait cycle (two steps): the spacing of complete rows in ``interval_xy``.
    cycle_seconds: float = 0.96
    extra: dict = field(default_factory=dict)

    @property
    def fell(self) -> bool:
        return self.termination == "fell"

    def complete_intervals(self) -> int:
        """How many rows after the first in ``interval_xy`` end a whole gait cycle."""
        if self.interval_times.size < 2:
            return 0
        boundaries = np.round(self.interval_times[1:] / self.cycle_seconds, 6)
        return int(np.sum(boundaries == np.round(boundaries)))

    @property
    def distance(self) -> float:
        """Forward distance (m) from the start to the last recorded base position."""
        if self.base_path.size == 0:
            return 0.0
        return float(self.base_path[-1, 1] - self.base_path[0, 1])

    @property
    def lateral_drift(self) -> float:
        """Signed sideways displacement (m) from the start to the end."""
        if self.base_path.size == 0:
            return 0.0
        return float(self.base_path[-1, 2] - self.base_path[0, 2])

    @classmethod
    def failed(cls, reason: str, wall_seconds: float = 0.0) -> Episode:
        """An episode that could not be simulated (bad genes, solver error)."""
        empty = np.zeros((0, 2))
        return cls(
            interval_xy=empty,
            interval_times=np.zeros(0),
            base_path=np.zeros((0, 4)),
            termination="failed",
            sim_seconds=0.0,
            wall_seconds=wall_seconds,
            failure=reason,
        )
