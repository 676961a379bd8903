"""The engine-independent episode, shared by every simulator plugin so that engines cannot drift.

numpy and omegaconf only (no pydrake or mujoco import, so a MuJoCo worker never pays for
Drake): the config fields every engine shares and their check, where an episode stops, which
trajectories can be simulated, :class:`Supervisor`, which decides fall / goal / timeout at
every stop and builds the :class:`~gaitbench.records.Episode`, and :class:`Engine`, the
episode loop around them. An engine plugin subclasses :class:`Engine` and only builds its
model, loads the servo targets, resets, advances to the next stop and reads the state
(docs/architecture.md, "Adding an engine").
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np
from omegaconf import MISSING, OmegaConf

from gaitbench import robot
from gaitbench.checks import ranged
from gaitbench.records import Episode
from gaitbench.robot import LEG_JOINTS, STANDING_TORSO_HEIGHT, WALK_READY
from gaitbench.trajectory import JointTrajectory
from gaitbench.world import (
    NOMINAL,
    WORLD_KEYS,
    World,
    check_held_out_support,
    check_world_support,
)

START_POSTURES = ("first_knot", "walk_ready")
#: The largest time step (s) an engine accepts.
MAX_TIME_STEP = 0.02


@dataclass
class SimulatorConfig:
    """Base of every ``sim=`` option. The core reads ``max_seconds`` (the trajectory length)."""

    #: The simulator's registered name (``register(name, factory)``): which code runs.
    plugin: str = MISSING
    #: An episode's time limit (s); the gait model is asked for a trajectory this long.
    max_seconds: float = ranged(15.0, gt=0)


@dataclass
class SharedSimConfig(SimulatorConfig):
    """Episode and servo settings every simulator of the built-in robot shares; each means the
    same in every engine.

    Engine configs extend it (their own keys, ``plugin`` first, come before these, and the
    engine's config sets ``plugin`` to its name).
    """

    #: Coulomb friction of foot on ground (static = dynamic).
    friction: float = 1.0
    #: Forward base displacement (m) that ends the episode with "goal" (the paper's 1.70 m).
    goal_distance: float = 1.70
    #: An episode's time limit (s); checked with the other shared keys
    #: (:func:`check_shared_sim_config`), not by a range.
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
    #: At the end of a run its best gait (and the next best, up to ``final_top_k``) is scored
    #: by its true value: the mean over the ``final.worlds`` held-out worlds at this time step
    #: (s), where that mean has converged (docs/simulator.md, "The true value"); None: off.
    final_time_step: float | None = None
    final_top_k: int = ranged(1, ge=1)


def check_positive(cfg: Any, keys: Iterable[str]) -> None:
    """Reject a key that is not > 0, naming it."""
    for key in keys:
        if not float(cfg[key]) > 0.0:
            raise ValueError(f"sim.{key} must be > 0, got {cfg[key]}")


def check_time_step(cfg: Any) -> None:
    """Reject an engine's ``time_step`` outside (0, MAX_TIME_STEP]."""
    check_positive(cfg, ("time_step",))
    if float(cfg.time_step) > MAX_TIME_STEP:
        raise ValueError(f"sim.time_step must be in (0, {MAX_TIME_STEP}] s, got {cfg.time_step}")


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
    final = cfg.get("final_time_step")
    if final is not None and not 0.0 < float(final) <= MAX_TIME_STEP:
        raise ValueError(
            f"sim.final_time_step={final} is out of range; allowed: null or in (0, "
            f"{MAX_TIME_STEP}] s"
        )


def final_sim_config(sim_cfg: Any) -> Any:
    """The sim settings of the final re-evaluation: ``sim_cfg`` at ``final_time_step``."""
    return OmegaConf.merge(sim_cfg, {"time_step": float(sim_cfg.final_time_step)})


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
        return Episode.not_simulated(problem, time.perf_counter() - wall_start)
    try:
        return simulate(trajectory, wall_start)
    except engine_errors as error:
        return Episode.not_simulated(f"{engine}: {error}", time.perf_counter() - wall_start)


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
            cycle_seconds=self.cycle_seconds,
            extra={
                "min_torso_height": float(self.lowest_height),
                "max_torso_tilt_deg": math.degrees(math.acos(min(1.0, self.least_cos_tilt))),
            },
        )


Orientation = TypeVar("Orientation")


def stand_on_soles(
    orientations: Sequence[Orientation], heights: Sequence[Sequence[float]], sphere_radius: float
) -> tuple[Orientation, float]:
    """The torso pose over x = y = 0 that stands the robot on its soles: no drop, no penetration.

    With the torso at the origin, ``orientations[f]`` is the torso orientation that puts foot f
    flat and ``heights[f]`` the height of each foot's lowest sphere centre under it. The first
    foot that is then the lower one is set flat; if none is, the last (in the ready posture the
    rounded angles tilt the soles 0.8 mrad against each other, and both lie within 0.1 mm of
    the ground). The torso height returned rests the lowest sphere on the ground. Engines
    compute both inputs in their own arithmetic, which keeps their episodes as they were.
    """
    lower = [foot for foot, under in enumerate(heights) if under[foot] <= min(under) + 1e-9]
    standing = lower[0] if lower else len(heights) - 1
    return orientations[standing], sphere_radius - min(heights[standing])


@dataclass(frozen=True)
class RobotState:
    """What the supervisor reads at a stop, the same from every engine."""

    #: Torso origin (x, y, z) in the world (m).
    base: np.ndarray
    #: Torso orientation R_WB (3 x 3); its last column is the torso's z axis in the world.
    orientation: np.ndarray
    #: Leg joint angles (rad), LEG_JOINTS order.
    joints: np.ndarray


class Engine(ABC):
    """One engine's robot, built once per process; :meth:`run_episode` is the shared episode.

    A subclass fills in the engine's part: :meth:`build`, :meth:`load`, :meth:`reset`,
    :meth:`advance_to`, :meth:`state_is_finite` and :meth:`read_state`. The trajectory checks,
    the joints' mapping by name, the start posture (``start_posture``), the stop schedule, the
    NaN check, the supervisor and turning the engine's ``errors`` into failed episodes are here,
    so that every engine runs the same episode.
    """

    #: The simulator's plugin name: it prefixes an engine error in a failed episode's reason.
    name: ClassVar[str]
    #: What the engine raises for a gait it cannot simulate (solver failure, bad numerics).
    errors: ClassVar[tuple[type[BaseException], ...]]
    #: The world the current episode runs in (:class:`gaitbench.world.World`): set before
    #: :meth:`load` and :meth:`reset`, which apply it; the nominal world changes nothing.
    world: World = NOMINAL

    def __init__(self, sim_cfg: Any) -> None:
        """Build the model once; ``build_seconds`` is what that cost."""
        self.cfg = sim_cfg
        build_start = time.perf_counter()
        self.build()
        self.build_seconds = time.perf_counter() - build_start

    @abstractmethod
    def build(self) -> None:
        """Build the robot and its servos from ``self.cfg``; every episode reuses them."""

    @abstractmethod
    def load(self, trajectory: JointTrajectory, stops: np.ndarray) -> np.ndarray:
        """Hand the servos ``trajectory``'s targets (its joints in LEG_JOINTS order) for an
        episode that stops at ``stops``; returns the commanded angles at the stops (stops x 12),
        which the tracking error is measured against."""

    @abstractmethod
    def reset(self, leg_positions: np.ndarray) -> None:
        """Restore the initial state at t = 0 with the legs at ``leg_positions`` (LEG_JOINTS
        order), standing on the soles (:func:`stand_on_soles`)."""

    @abstractmethod
    def advance_to(self, t: float) -> None:
        """Simulate on until time ``t`` (s)."""

    @abstractmethod
    def state_is_finite(self) -> bool:
        """Whether the engine's whole state is still finite (no NaN, no numerical reset)."""

    @abstractmethod
    def read_state(self) -> RobotState:
        """The robot's state now."""

    def set_push(self, force: tuple[float, float] | None) -> None:
        """Apply ``force`` (N, world x and y) on the torso's centre of mass from now on, or
        none. An engine that applies pushes (``push_*`` in its world keys) overrides it."""
        raise NotImplementedError(f"sim={self.name} cannot push the robot")

    def run_episode(self, trajectory: JointTrajectory, world: World = NOMINAL) -> Episode:
        """Simulate one episode in ``world``; a gait that cannot be simulated gives a failed
        Episode."""
        self.world = world
        return guarded_episode(trajectory, self._simulate, self.errors, self.name)

    def _simulate(self, trajectory: JointTrajectory, wall_start: float) -> Episode:
        cfg, world = self.cfg, self.world
        trajectory = trajectory.in_order(LEG_JOINTS)
        stops = stop_times(float(cfg.max_seconds), float(cfg.path_rate), trajectory.cycle_seconds)
        q_desired = self.load(trajectory, stops)
        posture = WALK_READY if cfg.start_posture == "walk_ready" else trajectory.positions[0]
        self.reset(world.start_posture(posture))
        supervisor = Supervisor(cfg, trajectory.cycle_seconds, self.read_state().base)
        # The push starts and ends between stops; the supervisor sees the stops only.
        pushes: list[tuple[float, tuple[float, float] | None]] = (
            [(world.push_start, world.push_force), (world.push_start + world.push_seconds, None)]
            if world.pushes
            else []
        )
        for stop, q_d in zip(stops.tolist(), q_desired, strict=True):
            while pushes and pushes[0][0] <= stop:
                at, force = pushes.pop(0)
                self.advance_to(at)
                self.set_push(force)
            self.advance_to(stop)
            if not self.state_is_finite():
                return Episode.not_simulated(
                    f"state became NaN before t = {stop:.3f} s", time.perf_counter() - wall_start
                )
            state = self.read_state()
            if supervisor.observe(stop, state.base, state.orientation[2, 2], state.joints - q_d):
                break
        return supervisor.episode(time.perf_counter() - wall_start)


# --- the plugin side -----------------------------------------------------------------


def structured_config(schema: type, **overrides: Any) -> Any:
    """A structured (typed) DictConfig of ``schema``'s defaults, for scripts and tests without
    Hydra."""
    from omegaconf import OmegaConf

    cfg = OmegaConf.structured(schema)
    for key, value in overrides.items():
        cfg[key] = value
    return cfg


def check_simulator_config(
    cfg: Any,
    name: str,
    check: Callable[[Any], None],
    world_keys: tuple[str, ...] | Callable[[Any], tuple[str, ...]] = (),
) -> None:
    """What a simulator plugin's ``gaitbench_check_config`` does for ``sim=<name>``: nothing
    when ``cfg.sim.plugin`` is another; else ``check(cfg.sim)``, then refuse a ``world``
    perturbation outside ``world_keys`` (the keys the engine applies, of
    :data:`gaitbench.world.WORLD_KEYS`, or a function of ``cfg.sim`` giving them) and, with a
    ``final_time_step``, check the held-out worlds and ``cfg.sim`` at that step too."""
    if cfg.sim.plugin != name:
        return
    applied = world_keys(cfg.sim) if callable(world_keys) else world_keys
    unknown = sorted(set(applied) - set(WORLD_KEYS))
    if unknown:
        raise ValueError(f"simulator {name}: unknown world keys {unknown}")
    check(cfg.sim)
    check_world_support(cfg.get("world"), name, applied)
    if cfg.sim.get("final_time_step") is not None:
        check_held_out_support(cfg, name, applied)
        try:
            check(final_sim_config(cfg.sim))
        except ValueError as error:
            raise ValueError(
                f"sim.final_time_step={cfg.sim.final_time_step}: at that step, {error}"
            ) from None


def upgrade_simulator_config(cfg: Any, name: str, legacy: Mapping[str, Any]) -> None:
    """What a simulator plugin's ``gaitbench_upgrade_run_config`` does for ``sim=<name>``: give
    a logged run the ``legacy`` values of the keys it predates (what it ran with)."""
    if cfg.sim.plugin == name:
        for key, value in legacy.items():
            cfg.sim.setdefault(key, value)
