"""Joint targets over an episode: the gait model's output, the simulator's input.

Plain numpy knots, so that any simulator (Drake, MuJoCo, ...) can consume them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitbench.robot import LEG_JOINTS


@dataclass(frozen=True)
class JointTrajectory:
    """Commanded positions and velocities of the leg joints at knot times.

    ``positions`` and ``velocities`` have shape (len(times), len(joints)); between
    knots a simulator interpolates linearly (first-order hold). ``cycle_seconds``
    is one gait cycle (two steps): the simulator samples the base position at
    this interval, which is what the paper's Eq. 3 sums over.
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    cycle_seconds: float
    joints: tuple[str, ...] = LEG_JOINTS

    def __post_init__(self) -> None:
        shape = (self.times.size, len(self.joints))
        if self.positions.shape != shape or self.velocities.shape != shape:
            raise ValueError(f"trajectory arrays must have shape {shape}")

    def in_order(self, joints: tuple[str, ...]) -> JointTrajectory:
        """The same targets with the columns in ``joints`` order (simulators map by name)."""
        columns = [self.joints.index(name) for name in joints]
        return JointTrajectory(
            self.times,
            self.positions[:, columns],
            self.velocities[:, columns],
            self.cycle_seconds,
            joints=joints,
        )

    def at(self, t: float) -> np.ndarray:
        """Positions at time ``t`` by linear interpolation (for tests and plots)."""
        return np.array(
            [np.interp(t, self.times, self.positions[:, j]) for j in range(len(self.joints))]
        )
