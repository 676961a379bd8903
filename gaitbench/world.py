"""Perturbed worlds: the ``world`` config group, the :class:`World` one episode runs in, and how
the episodes of one evaluation in K worlds become one fitness.

numpy only. A :class:`World` is a small frozen value drawn from the run's seed
(:func:`draw_worlds`): the same K worlds for every chromosome compared together (common random
numbers), redrawn each generation with ``world.resample=generation``. Engines apply it from the
same keys (:data:`WORLD_KEYS`, docs/worlds.md); the nominal world is today's episode, exactly.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from gaitbench.checks import ranged
from gaitbench.robot import JOINT_LOWER, JOINT_UPPER, LEG_JOINTS

AGGREGATES = ("mean", "min", "cvar")
RESAMPLES = ("run", "generation")
#: The perturbations a world can carry, by config key; an engine names those it applies.
WORLD_KEYS = (
    "friction",
    "payload",
    "mass_scale",
    "kp_scale",
    "kd_scale",
    "effort_scale",
    "push_lateral",
    "push_frontal",
    "slope_deg",
    "posture_noise",
)
#: Mixed into the seed so that the worlds' stream is not the optimiser's or the population's.
_WORLD_STREAM = 1701
#: The held-out worlds' stream: a seed sequence of another length than the run's worlds'
#: ``[seed, 1701, generation]``, so no run world is ever a held-out one.
_HELD_OUT_STREAM = 1702
#: The largest ground slope (deg) a world may have: beyond it the robot slides off by design.
MAX_SLOPE_DEG = 15.0


def _span(low: float, high: float | None = None) -> Any:
    return field(default_factory=lambda: [low, low if high is None else high])


@dataclass
class WorldConfig:
    """The ``world`` group: what the K worlds of one evaluation are drawn from, and how their
    episodes are combined. Every range is ``[low, high]``, drawn uniformly; ``[x, x]`` is fixed."""

    #: Episodes (worlds) per evaluation: K.
    samples: int = ranged(1, ge=1)
    #: How the K fitnesses become one: their mean, their minimum, or their CVaR (the mean of the
    #: worst ``cvar_share`` of them).
    aggregate: str = ranged("mean", choices=AGGREGATES)
    #: The share of the K worlds whose mean is the CVaR (``aggregate=cvar``): the worst
    #: ``ceil(cvar_share K)`` of them.
    cvar_share: float = ranged(0.25, gt=0, le=1)
    #: "run": the same K worlds all run long (a deterministic objective); "generation": K new
    #: worlds every generation (a noisy one), still common to the whole generation.
    resample: str = ranged("run", choices=RESAMPLES)
    #: Coulomb friction of foot on ground; null: ``sim.friction``.
    friction: list[float] | None = None
    #: Mass (kg) added at the torso's centre of mass (a battery, a sensor).
    payload: list[float] = _span(0.0)
    #: Every link's mass and inertia times this, on top of ``sim.mass_scale``.
    mass_scale: list[float] = _span(1.0)
    #: The servos' proportional gain kp times this, the same for every leg servo.
    kp_scale: list[float] = _span(1.0)
    #: The servos' damping gain kd times this, the same for every leg servo.
    kd_scale: list[float] = _span(1.0)
    #: The servos' torque limit times this, the same for every leg servo.
    effort_scale: list[float] = _span(1.0)
    #: Impulse (N·s) on the torso's centre of mass sideways (y), with a random sign, in one
    #: push of ``push_seconds`` starting at a time drawn from ``push_time``.
    push_lateral: list[float] = _span(0.0)
    #: Impulse (N·s) on the torso's centre of mass forwards (x), with a random sign, in the same
    #: push as ``push_lateral``.
    push_frontal: list[float] = _span(0.0)
    #: How long (s) the push lasts: its force is the impulse over this.
    push_seconds: float = ranged(0.1, gt=0)
    #: When (s after the start) the push begins.
    push_time: list[float] = _span(1.0, 3.0)
    #: Ground slope (deg), in a random direction: gravity tilted by it.
    slope_deg: list[float] = _span(0.0)
    #: Standard deviation (rad) of the Gaussian noise on each leg joint's start angle.
    posture_noise: float = ranged(0.0, ge=0)


#: Range key -> (lowest allowed low, whether that bound is excluded): "> 0" or ">= 0".
_RANGES = {
    "friction": (0.0, True),
    "payload": (0.0, False),
    "mass_scale": (0.0, True),
    "kp_scale": (0.0, True),
    "kd_scale": (0.0, False),
    "effort_scale": (0.0, True),
    "push_lateral": (0.0, False),
    "push_frontal": (0.0, False),
    "push_time": (0.0, False),
    "slope_deg": (0.0, False),
}


def check_world(world: Any, max_seconds: float) -> None:
    """Raise ValueError naming the first ``world.*`` range that is malformed, empty or
    unphysical, or a push that would not end within an episode of ``max_seconds``."""
    for key, (bound, strict) in _RANGES.items():
        span = world[key]
        if span is None:
            continue
        allowed = f"[low, high] with {'0 <' if strict else '0 <='} low <= high"
        if key == "slope_deg":
            allowed += f" <= {MAX_SLOPE_DEG:g}"
        values = [float(v) for v in span]
        if (
            len(values) != 2
            or not all(math.isfinite(v) for v in values)
            or not (values[0] > bound if strict else values[0] >= bound)
            or values[0] > values[1]
            or (key == "slope_deg" and values[1] > MAX_SLOPE_DEG)
        ):
            raise ValueError(f"world.{key}={values} is out of range; allowed: {allowed}")
    pushes = max(float(world.push_lateral[1]), float(world.push_frontal[1])) > 0
    end = float(world.push_time[1]) + float(world.push_seconds)
    if pushes and end > max_seconds:
        raise ValueError(
            f"world.push_time={list(world.push_time)} with world.push_seconds="
            f"{world.push_seconds:g} ends at {end:g} s; allowed: a push that ends within "
            f"sim.max_seconds={max_seconds:g}"
        )


def perturbed_keys(world: Any) -> list[str]:
    """The :data:`WORLD_KEYS` a ``world`` config varies or moves off the nominal value."""
    nominal = WorldConfig()
    keys = []
    for key in WORLD_KEYS:
        value = world.get(key, getattr(nominal, key))
        if value != getattr(nominal, key) and not (key == "friction" and value is None):
            keys.append(key)
    return keys


def check_world_support(world: Any, engine: str, supported: tuple[str, ...]) -> None:
    """Refuse, naming the key, a perturbation engine ``engine`` cannot apply."""
    if world is None:
        return
    for key in perturbed_keys(world):
        if key not in supported:
            applies = ", ".join(supported) or "none"
            raise ValueError(
                f"world.{key}={world[key]} cannot be applied by sim={engine}; it applies: {applies}"
            )


@dataclass(frozen=True)
class World:
    """One episode's world; the defaults are the nominal world (today's episode, exactly)."""

    #: Foot-ground friction; None: ``sim.friction``.
    friction: float | None = None
    payload: float = 0.0
    mass_scale: float = 1.0
    kp_scale: float = 1.0
    kd_scale: float = 1.0
    effort_scale: float = 1.0
    #: Force (N) on the torso's centre of mass, (x, y) in the world, from ``push_start`` for
    #: ``push_seconds``.
    push_force: tuple[float, float] = (0.0, 0.0)
    push_start: float = 0.0
    push_seconds: float = 0.0
    #: Gravity (m/s²) in the world frame: tilted by the slope.
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    #: Offsets (rad) of the leg joints' start angles, LEG_JOINTS order; () for none.
    posture_offset: tuple[float, ...] = ()

    @property
    def nominal(self) -> bool:
        return self == NOMINAL

    @property
    def pushes(self) -> bool:
        return self.push_force != (0.0, 0.0)

    def key(self) -> bytes:
        """The world's part of a duplicate-cache key: empty for the nominal world, so that a
        nominal run's cache keys are the chromosome's bytes as before worlds existed."""
        return b"" if self.nominal else json.dumps(self.as_dict(), sort_keys=True).encode()

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def start_posture(self, posture: np.ndarray) -> np.ndarray:
        """``posture`` with the world's start noise added, kept within the joint limits."""
        if not self.posture_offset:
            return posture
        return np.clip(posture + np.array(self.posture_offset), JOINT_LOWER, JOINT_UPPER)


NOMINAL = World()
#: The gravity every engine uses in the nominal world (m/s²).
GRAVITY = 9.81


def _uniform(rng: np.random.Generator, span: Any) -> float:
    """Uniform in ``span``, one draw from ``rng`` even when it is fixed (then exactly low)."""
    low, high = (float(v) for v in span)
    return low + (high - low) * float(rng.random())


def _signed(rng: np.random.Generator, span: Any) -> float:
    """A magnitude drawn from ``span`` with a random sign (0 stays +0)."""
    magnitude = _uniform(rng, span)
    sign = 1.0 if rng.random() < 0.5 else -1.0
    return sign * magnitude + 0.0


def draw_world(world: Any, rng: np.random.Generator, time_step: float) -> World:
    """One :class:`World` from the ``world`` config, push times on multiples of ``time_step``.

    Every key draws from ``rng`` whether it varies or not, so that changing one range leaves
    the other keys' draws as they were.
    """
    friction = _uniform(rng, world.friction or [1.0, 1.0])
    drawn: dict[str, Any] = {
        "friction": None if world.friction is None else friction,
        "payload": _uniform(rng, world.payload),
        "mass_scale": _uniform(rng, world.mass_scale),
        "kp_scale": _uniform(rng, world.kp_scale),
        "kd_scale": _uniform(rng, world.kd_scale),
        "effort_scale": _uniform(rng, world.effort_scale),
    }
    seconds = float(world.push_seconds)
    frontal = _signed(rng, world.push_frontal) / seconds
    lateral = _signed(rng, world.push_lateral) / seconds
    start = round(_uniform(rng, world.push_time) / time_step) * time_step
    if (frontal, lateral) != (0.0, 0.0):
        drawn.update(
            push_force=(frontal, lateral),
            push_start=start,
            push_seconds=max(1, round(seconds / time_step)) * time_step,
        )
    slope = math.radians(_uniform(rng, world.slope_deg))
    heading = float(rng.uniform(0.0, 2 * math.pi))
    if slope:
        horizontal = GRAVITY * math.sin(slope)
        drawn["gravity"] = (
            horizontal * math.cos(heading),
            horizontal * math.sin(heading),
            -GRAVITY * math.cos(slope),
        )
    noise = rng.normal(0.0, 1.0, len(LEG_JOINTS)) * float(world.posture_noise)
    if float(world.posture_noise) > 0:
        drawn["posture_offset"] = tuple(float(v) for v in noise)
    return replace(NOMINAL, **drawn)


def draw_worlds(world: Any, seed: int, generation: int, time_step: float) -> list[World]:
    """The K worlds of ``generation`` (0 for all generations with ``resample=run``) of the run
    with ``seed``: a function of those alone, so a resumed run draws the same ones."""
    index = 0 if world.resample == "run" else generation
    rng = np.random.default_rng([seed, _WORLD_STREAM, index])
    return [draw_world(world, rng, time_step) for _ in range(int(world.samples))]


def aggregate(values: np.ndarray, how: str, cvar_share: float) -> float:
    """One fitness from the K worlds' fitnesses: mean, min, or CVaR (the mean of the worst
    ``ceil(cvar_share K)``)."""
    values = np.asarray(values, dtype=float)
    if how == "mean":
        return float(values.mean())
    if how == "min":
        return float(values.min())
    worst = max(1, math.ceil(cvar_share * len(values) - 1e-9))
    return float(np.sort(values)[:worst].mean())


@dataclass
class HeldOutConfig:
    """The ``final`` section: the M held-out worlds a run's recommendation is scored in at the
    end (its true value, :mod:`gaitbench.final`; sizes justified in docs/worlds.md).

    Small perturbations, each below what the benchmark can know of a real robot, so that the
    mean over them measures the gait and not one episode's numerical luck. A key the run's own
    ``world`` already varies keeps the run's range (the problem's worlds); the others get these.
    """

    #: M: held-out worlds (episodes) per recommended gait.
    worlds: int = ranged(8, ge=1)
    #: Standard deviation (rad) of each leg joint's start-angle noise: the MX-28's backlash.
    posture_noise: float = ranged(0.006, ge=0)
    #: Foot-ground friction times a factor from this range (around ``sim.friction``).
    friction_scale: list[float] = _span(0.95, 1.05)
    #: Servo proportional gain kp times a factor from this range, the same for every leg servo.
    kp_scale: list[float] = _span(0.95, 1.05)
    #: Servo damping gain kd times a factor from this range, the same for every leg servo.
    kd_scale: list[float] = _span(0.95, 1.05)


#: ``final`` range key -> the world key it perturbs.
HELD_OUT_KEYS = {
    "posture_noise": "posture_noise",
    "friction_scale": "friction",
    "kp_scale": "kp_scale",
    "kd_scale": "kd_scale",
}


def check_held_out(final: Any) -> None:
    """Raise ValueError naming the first ``final.*`` range that is malformed or not > 0."""
    for key in ("friction_scale", "kp_scale", "kd_scale"):
        values = [float(v) for v in final[key]]
        if (
            len(values) != 2
            or not all(math.isfinite(v) for v in values)
            or not (0 < values[0] <= values[1])
        ):
            raise ValueError(
                f"final.{key}={values} is out of range; allowed: [low, high] with 0 < low <= high"
            )


def held_out_section(cfg: Any) -> Any:
    """``cfg.final`` over its defaults: a run configured before the section existed (an old
    store's config, a checkpoint) gets them, for the keys it lacks."""
    from omegaconf import OmegaConf

    return OmegaConf.merge(OmegaConf.structured(HeldOutConfig), cfg.get("final") or {})


def check_held_out_support(cfg: Any, engine: str, supported: tuple[str, ...]) -> None:
    """Refuse, naming the ``final.*`` key, a held-out perturbation ``engine`` cannot apply:
    dropping it would score this run's true value in other worlds than its rivals'."""
    final = held_out_section(cfg)
    for key, world_key in HELD_OUT_KEYS.items():
        off = 0.0 if key == "posture_noise" else [1.0, 1.0]
        if final[key] != off and world_key not in supported:
            raise ValueError(
                f"final.{key}={final[key]} cannot be applied by sim={engine} with these sim "
                f"settings; it applies: {', '.join(supported)}; set final.{key}={off}"
            )


def held_out_spec(cfg: Any) -> Any:
    """The ``world`` config the held-out worlds are drawn from: the run's own, M samples, with
    ``final``'s small ranges on the keys the run's worlds leave nominal."""
    from omegaconf import OmegaConf

    world = world_section(cfg)
    final = held_out_section(cfg)
    spec = OmegaConf.merge(world, {"samples": int(final.worlds), "resample": "run"})
    varied = perturbed_keys(world)
    if "friction" not in varied:
        base = float(cfg.sim.friction)
        spec.friction = [base * float(v) for v in final.friction_scale]
    for key in ("kp_scale", "kd_scale"):
        if key not in varied:
            spec[key] = [float(v) for v in final[key]]
    if "posture_noise" not in varied:
        spec.posture_noise = float(final.posture_noise)
    return spec


def held_out_worlds(cfg: Any) -> list[World]:
    """The M held-out worlds of a run: a function of its seed and config alone, so every
    optimiser on that problem seed is scored in the same ones (common random numbers) and a
    resumed run draws them again; push times on multiples of the run's own step."""
    rng = np.random.default_rng([int(cfg.seed), _HELD_OUT_STREAM])
    spec = held_out_spec(cfg)
    step = float(cfg.sim.get("time_step", 0.001))
    return [draw_world(spec, rng, step) for _ in range(int(spec.samples))]


def world_section(cfg: Any) -> Any:
    """``cfg.world``, or the nominal world's config for a run logged before worlds existed."""
    from omegaconf import OmegaConf

    world = cfg.get("world") if hasattr(cfg, "get") else None
    return world if world is not None else OmegaConf.structured(WorldConfig)
