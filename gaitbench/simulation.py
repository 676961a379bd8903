"""The paper's episode rules, shared by every simulator plugin so that engines cannot drift apart.

Engine-independent (numpy only, no pydrake or mujoco import, so a MuJoCo worker never pays for
Drake): the config fields every engine shares and their check, where an episode stops, which
trajectories can be simulated, and :class:`Supervisor`, which an engine feeds at every stop
and which decides fall / goal / timeout and builds the :class:`~gaitbench.episode.Episode`.
An engine only builds its model, resets it, advances it to the next stop and reads the state.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gaitbench import robot
from gaitbench.episode import Episode
from gaitbench.robot import LEG_JOINTS, STANDING_TORSO_HEIGHT
from gaitbench.trajectory import JointTrajectory

START_POSTURES = ("first_knot", "walk_ready")


@dataclass
class SharedSimConfig:
    """Episode and servo settings every simulator shares; each means the same in every engine.

    Engine configs extend it (their own keys, ``plugin`` first, come before these).
    """

    #: Coulomb friction of foot on ground (static = dynamic).
    friction: float = 1.0
    #: Forward base displacement (m) that ends the episode with "goal" (the paper's 1.70 m).
    goal_distance: float = 1.70
    max_seconds: float = 15.0
    #: The episode ends with "fell" when the torso origin drops below this height (m) ...
    fall_height: float = 0.20
    #: ... or the torso's z axis tilts more than this from vertical (deg).
    fall_tilt_deg: float = 45.0
    #: Servo position gain (N·m/rad) and velocity gain (N·m·s/rad): kp (q_d - q) + kd (v_d - v).
    kp: float = robot.SERVO_KP
    kd: float = robot.SERVO_KD
    #: Servo torque clamp (N·m): MX-28 stall torque at 12 V.
    effort_limit: float = robot.STALL_TORQUE
    #: Commanded joint speeds are clipped to this (rad/s): MX-28 no-load speed at 12 V.
    velocity_limit: float = robot.NO_LOAD_SPEED
    #: Reflected rotor inertia of each leg servo (kg·m²), added to the joint's inertia; without
    #: it the PD acts on the bare, tiny distal-link inertias and episodes depend on the time step.
    armature: float = robot.SERVO_ARMATURE
    #: Every link mass and inertia is multiplied by this: the source URDF totals 3.11 kg, the
    #: robot is usually quoted at 2.9 kg.
    mass_scale: float = robot.QUOTED_MASS / robot.URDF_MASS
    #: "first_knot": start in the trajectory's first commanded posture, so the robot starts
    #: exactly where the gait begins; "walk_ready": the walking engine's ready posture.
    start_posture: str = "first_knot"
    #: Base path samples per second (the Episode's coarse ``base_path``).
    path_rate: float = 4.0


def check_positive(cfg: Any, keys: Iterable[str]) -> None:
    """Reject a key that is not > 0, naming it."""
    for key in keys:
        if not float(cfg[key]) > 0.0:
            raise ValueError(f"sim.{key} must be > 0, got {cfg[key]}")


def fill_legacy_sim_keys(cfg: Any, plugin: str, legacy: Mapping[str, Any]) -> None:
    """Give a logged run of simulator ``plugin`` the ``legacy`` values of keys it predates."""
    if cfg.sim.plugin == plugin:
        for key, value in legacy.items():
            cfg.sim.setdefault(key, value)


def check_choices(cfg: Any, choices: Mapping[str, Iterable[str]]) -> None:
    """Reject a key whose value is not one of the allowed, naming them."""
    for key, allowed in choices.items():
        if cfg[key] not in allowed:
            raise ValueError(f"sim.{key} must be one of {', '.join(allowed)}; got {cfg[key]!r}")


def check_shared_sim_config(cfg: Any) -> None:
    """Reject shared settings that would make episodes meaningless (engines check theirs after)."""
    check_positive(
        cfg,
        (
            "max_seconds",
            "goal_distance",
            "kp",
            "effort_limit",
            "velocity_limit",
            "mass_scale",
            "path_rate",
            "friction",
            "fall_height",
        ),
    )
    for key in ("kd", "armature"):
        if not float(cfg[key]) >= 0.0:
            raise ValueError(f"sim.{key} must be >= 0, got {cfg[key]}")
    if float(cfg.fall_height) >= STANDING_TORSO_HEIGHT:
        raise ValueError(
            f"sim.fall_height must be in (0, {STANDING_TORSO_HEIGHT}) m (below the standing "
            f"torso height), got {cfg.fall_height}"
        )
    if not 0.0 < float(cfg.fall_tilt_deg) <= 90.0:
        raise ValueError(f"sim.fall_tilt_deg must be in (0, 90], got {cfg.fall_tilt_deg}")
    check_choices(cfg, {"start_posture": START_POSTURES})


def stop_times(max_seconds: float, path_rate: float, cycle_seconds: float) -> np.ndarray:
    """Where an episode stops to check: every half cycle, every path sample, the end.

    Stopping at every half cycle puts a stop on every cycle boundary (the two-step samples).
    """
    chunk = cycle_seconds / 2
    candidates = np.concatenate(
        [
            np.arange(1, math.floor(max_seconds / chunk + 1e-9) + 1) * chunk,
            np.arange(1, math.floor(max_seconds * path_rate + 1e-9) + 1) / path_rate,
            [max_seconds],
        ]
    )
    return np.unique(np.round(candidates[candidates <= max_seconds + 1e-9], 9))


def trajectory_problem(trajectory: JointTrajectory) -> str | None:
    """Why a trajectory cannot be simulated, or None."""
    missing = sorted(set(LEG_JOINTS) - set(trajectory.joints))
    if missing:
        return f"trajectory lacks joints {missing}"
    if trajectory.times.size < 2 or not np.all(np.diff(trajectory.times) > 0):
        return "trajectory knot times must be at least two and strictly increasing"
    for name in ("times", "positions", "velocities"):
        if not np.all(np.isfinite(getattr(trajectory, name))):
            return f"trajectory {name} contain NaN or infinity"
    if not trajectory.cycle_seconds > 0:
        return f"trajectory cycle_seconds must be > 0, got {trajectory.cycle_seconds}"
    return None


def guarded_episode(
    trajectory: JointTrajectory,
    simulate: Callable[[JointTrajectory, float], Episode],
    engine_errors: tuple[type[BaseException], ...],
    engine: str,
) -> Episode:
    """Run ``simulate(trajectory, wall_start)``; a bad trajectory or an engine error (solver
    failure, bad numerics) becomes a failed Episode, so a bad gait scores instead of crashing."""
    wall_start = time.perf_counter()
    problem = trajectory_problem(trajectory)
    if problem is not None:
        return Episode.failed(problem, time.perf_counter() - wall_start)
    try:
        return simulate(trajectory, wall_start)
    except engine_errors as error:
        return Episode.failed(f"{engine}: {error}", time.perf_counter() - wall_start)


class Supervisor:
    """The paper's per-stop supervisor: fed the robot's state at every stop, it ends the episode.

    It keeps the base path, the two-step (one gait cycle) samples the fitness sums over, the
    lowest torso height and largest tilt, and the joint tracking errors; ``episode`` builds the
    Episode.
    """

    def __init__(self, sim_cfg: Any, cycle_seconds: float, start: np.ndarray) -> None:
        """``start`` is the torso origin (x, y, z) after reset, at t = 0."""
        self.cycle_seconds = cycle_seconds
        self.cos_fall_tilt = math.cos(math.radians(float(sim_cfg.fall_tilt_deg)))
        self.fall_height = float(sim_cfg.fall_height)
        self.goal_distance = float(sim_cfg.goal_distance)
        self.start = np.array(start, dtype=float)
        self.path = [(0.0, *self.start)]
        self.interval_xy = [self.start[:2].copy()]
        self.interval_times = [0.0]
        self.squared_errors: list[float] = []
        self.termination = "timeout"
        self.fall_time = None
        self.goal_time = None
        self.end_time = 0.0
        self.previous_time, self.previous_x = 0.0, self.start[0]
        self.lowest_height, self.least_cos_tilt = self.start[2], 1.0

    def observe(
        self, time: float, base: np.ndarray, cos_tilt: float, joint_error: np.ndarray
    ) -> bool:
        """Record one stop; True when the episode is over (fell or reached the goal).

        ``base`` is the torso origin (x, y, z), ``cos_tilt`` the cosine of its z axis's angle
        from vertical, ``joint_error`` q - q_d of the leg joints.
        """
        self.end_time = float(time)
        self.path.append((time, *base))
        cycles = time / self.cycle_seconds
        if abs(cycles - round(cycles)) < 1e-7:
            self.interval_xy.append(np.array(base[:2], dtype=float))
            self.interval_times.append(time)
        self.squared_errors.append(float(np.mean(joint_error**2)))

        self.lowest_height = min(self.lowest_height, base[2])
        self.least_cos_tilt = min(self.least_cos_tilt, cos_tilt)
        if base[2] < self.fall_height or cos_tilt < self.cos_fall_tilt:
            self.termination, self.fall_time = "fell", time
            return True
        travelled = base[0] - self.start[0]
        if travelled >= self.goal_distance:
            self.termination = "goal"
            fraction = (self.goal_distance - (self.previous_x - self.start[0])) / (
                base[0] - self.previous_x
            )
            self.goal_time = self.previous_time + fraction * (time - self.previous_time)
            return True
        self.previous_time, self.previous_x = time, base[0]
        return False

    def episode(self, wall_seconds: float) -> Episode:
        """The Episode so far; an episode that ended mid-cycle gets its end as a last sample."""
        interval_xy, interval_times = list(self.interval_xy), list(self.interval_times)
        if interval_times[-1] != self.end_time:
            interval_xy.append(np.array(self.path[-1][1:3]))
            interval_times.append(self.end_time)
        return Episode(
            interval_xy=np.array(interval_xy),
            interval_times=np.array(interval_times),
            base_path=np.array(self.path),
            termination=self.termination,
            sim_seconds=self.end_time,
            wall_seconds=wall_seconds,
            fall_time=self.fall_time,
            goal_time=self.goal_time,
            tracking_rms=math.sqrt(float(np.mean(self.squared_errors))),
            extra={
                "min_torso_height": float(self.lowest_height),
                "max_torso_tilt_deg": math.degrees(math.acos(min(1.0, self.least_cos_tilt))),
            },
        )
