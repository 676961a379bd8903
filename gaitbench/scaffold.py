"""``python -m gaitbench new-plugin <name> --kind optimizer|fitness|simulator|gait_model``:
write an installable plugin package that works as written.

The package has a ``pyproject.toml`` with the ``gaitbench`` entry point, one hook module
(a config dataclass on :mod:`gaitbench.api`'s base, the factory, the registration hooks) and a
test that runs the kind's :mod:`gaitbench.testing` contract. Each template is a small but
real plugin, so that ``pip install`` + ``pytest`` pass before the author changes a line.
"""

from __future__ import annotations

import keyword
import re
import string
from pathlib import Path

from gaitbench.commands import ArgumentParser

PYPROJECT = """\
[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "gaitbench-$name"
version = "0.1.0"
description = "A gaitbench $kind plugin: $group=$name"
requires-python = ">=3.11"
dependencies = ["gaitbench>=0.1"]

[project.optional-dependencies]
test = ["pytest>=8"]

# gaitbench finds the plugin through this entry point; its name must be unique.
[project.entry-points.gaitbench]
$name = "gaitbench_$name"

[tool.setuptools]
packages = ["gaitbench_$name"]
"""

HEADER = '''\
"""gaitbench plugin: ``$group=$name`` (written by ``python -m gaitbench new-plugin``).

Keep this module light: the plugin loader imports it before ``--help``. Import heavy libraries
inside the factory.
"""

from __future__ import annotations

from dataclasses import dataclass
'''

MODULES = {
    "optimizer": '''
import numpy as np
from gaitbench.api import (
    Algorithm,
    ConfigRegister,
    FloatArray,
    GeneLayout,
    OptimizerConfig,
    Register,
    hookimpl,
)
from gaitbench.ask_tell import AskTellAlgorithm
from gaitbench.checks import ranged
from omegaconf import DictConfig


@dataclass
class $Class(OptimizerConfig):
    """``optimizer=$name``: ``plugin`` picks the factory, ``name`` labels the runs."""

    plugin: str = "$name"
    name: str = "$name"
    #: Gaussian step around the best so far, as a share of each gene's bound width.
    sigma: float = ranged(0.1, gt=0)


class BestPlusNoise(AskTellAlgorithm):
    """Proposes the best individual so far plus Gaussian noise: replace with your algorithm."""

    def __init__(self, initial: FloatArray, pop_size: int, seed: int, sigma: float) -> None:
        super().__init__(initial, pop_size, seed)
        self.sigma = sigma
        self.rng = np.random.default_rng(seed)  # all randomness from the seed: reproducible
        self.best = np.zeros(0)
        self.best_loss = np.inf

    def start(self, lower: FloatArray, upper: FloatArray) -> None:
        self.best = (lower + upper) / 2

    def propose(self, n: int) -> FloatArray | None:
        step = self.rng.standard_normal((n, self.best.size)) * self.sigma
        return np.asarray(self.best + step * (self.upper - self.lower), dtype=np.float64)

    def observe(self, chromosomes: FloatArray, losses: FloatArray) -> None:
        i = int(np.argmin(losses))
        if losses[i] < self.best_loss:
            self.best, self.best_loss = chromosomes[i].copy(), float(losses[i])


def make_$name(
    cfg: DictConfig, layout: GeneLayout, initial_population: FloatArray, seed: int
) -> Algorithm:
    """The factory: the core calls setup(), then ask() and tell() until the budget is spent."""
    return BestPlusNoise(initial_population, int(cfg.pop_size), seed, float(cfg.sigma))


@hookimpl
def gaitbench_register_optimizers(register: Register) -> None:
    register("$name", make_$name)


@hookimpl
def gaitbench_register_configs(register: ConfigRegister) -> None:
    register("optimizer", "$name", $Class)
''',
    "fitness": '''
from gaitbench.api import ConfigRegister, Episode, FitnessConfig, Register, hookimpl
from gaitbench.checks import ranged
from omegaconf import DictConfig


@dataclass
class $Class(FitnessConfig):
    """``fitness=$name``: forward distance, less a penalty for sideways drift."""

    plugin: str = "$name"
    #: Metres of forward progress that one metre of sideways drift costs.
    drift_weight: float = ranged(2.0, ge=0)


def $name(episode: Episode, cfg: DictConfig) -> float:
    """Never called on failed episodes (the core scores those 0)."""
    return episode.distance - float(cfg.drift_weight) * abs(episode.lateral_drift)


@hookimpl
def gaitbench_register_fitness_functions(register: Register) -> None:
    register("$name", $name)


@hookimpl
def gaitbench_register_configs(register: ConfigRegister) -> None:
    register("fitness", "$name", $Class)
''',
    "simulator": '''
import numpy as np
from gaitbench.api import (
    ConfigRegister,
    Engine,
    FloatArray,
    JointTrajectory,
    Register,
    RobotState,
    SharedSimConfig,
    check_shared_sim_config,
    check_simulator_config,
    hookimpl,
)
from gaitbench.checks import ranged
from omegaconf import DictConfig


@dataclass
class $Class(SharedSimConfig):
    """``sim=$name``: the keys every engine of the robot shares (episode length, goal, fall
    thresholds, servo gains, mass scale...) come with the base; this engine's own follow."""

    plugin: str = "$name"
    #: Metres per second per radian of mean hip pitch: the toy engine's only physics.
    speed_per_radian: float = ranged(0.5, gt=0)


class ToyEngine(Engine):
    """A kinematic toy: the torso glides forward at a speed set by the mean commanded hip pitch
    and the legs follow their targets exactly. :class:`gaitbench.api.Engine` runs the episode
    around these six methods (the stops, the fall, the goal, the time limit, a failed episode
    on NaN): replace each with your engine's (build once here, reset in ``reset``)."""

    name = "$name"
    #: What the engine raises for a gait it cannot simulate: a failed episode, not a crash.
    errors = (FloatingPointError,)

    def build(self) -> None:
        """The model, once per process: here its one parameter."""
        self.gain = float(self.cfg.speed_per_radian)
        self.speed, self.t, self.x = 0.0, 0.0, 0.0
        self.times: FloatArray = np.zeros(1)
        self.targets: FloatArray = np.zeros((1, 12))
        self.joints: FloatArray = np.zeros(12)

    def load(self, trajectory: JointTrajectory, stops: FloatArray) -> FloatArray:
        """Hand the servos the targets (joints in LEG_JOINTS order); return them at the stops."""
        self.times, self.targets = trajectory.times, trajectory.positions
        hip = trajectory.positions[:, trajectory.joints.index("l_hip_pitch")]
        self.speed = self.gain * abs(float(np.mean(hip))) + 0.05
        return self.targets_at(stops)

    def targets_at(self, times: FloatArray) -> FloatArray:
        columns = [np.interp(times, self.times, joint) for joint in self.targets.T]
        return np.asarray(np.column_stack(columns), dtype=np.float64)

    def reset(self, leg_positions: FloatArray) -> None:
        """The state at t = 0: the legs set, the robot standing at the origin."""
        self.t, self.x = 0.0, 0.0
        self.joints = np.asarray(leg_positions, dtype=np.float64)

    def advance_to(self, t: float) -> None:
        self.x += self.speed * (t - self.t)
        self.t = t
        self.joints = self.targets_at(np.array([t]))[0]

    def state_is_finite(self) -> bool:
        return bool(np.isfinite(self.x) and np.all(np.isfinite(self.joints)))

    def read_state(self) -> RobotState:
        """Torso position and orientation (upright, 0.3 m up) and the leg joint angles."""
        base = np.array([self.x, 0.0, 0.3])
        return RobotState(base=base, orientation=np.eye(3), joints=self.joints)


def check_$name(sim_cfg: DictConfig) -> None:
    """The rules across this engine's keys, after the shared ones; raise ValueError naming them."""
    check_shared_sim_config(sim_cfg)


def make_$name(sim_cfg: DictConfig) -> ToyEngine:
    """The factory: called once per worker process."""
    return ToyEngine(sim_cfg)


@hookimpl
def gaitbench_register_simulators(register: Register) -> None:
    register("$name", make_$name)


@hookimpl
def gaitbench_register_configs(register: ConfigRegister) -> None:
    register("sim", "$name", $Class)


@hookimpl
def gaitbench_check_config(cfg: DictConfig) -> None:
    """Check ``cfg.sim`` when ``sim=$name``; the toy applies no world perturbation (name the
    keys of gaitbench.world.WORLD_KEYS your engine applies as the last argument)."""
    check_simulator_config(cfg, "$name", check_$name)
''',
    "gait_model": '''
import numpy as np
from gaitbench.api import (
    LEG_JOINTS,
    ConfigRegister,
    FloatArray,
    GaitModelConfig,
    GeneLayout,
    JointTrajectory,
    Register,
    hookimpl,
)
from gaitbench.checks import ranged
from omegaconf import DictConfig


@dataclass
class $Class(GaitModelConfig):
    """``gait=$name``: one sine per leg joint (an offset and an amplitude each)."""

    plugin: str = "$name"
    step_seconds: float = ranged(0.48, gt=0)
    #: Half-width of every gene's bounds (rad).
    bound: float = ranged(0.3, gt=0)


class SineGait:
    """Joint j follows offset_j + amplitude_j * sin(pi t / step_seconds)."""

    def __init__(self, cfg: DictConfig) -> None:
        self.step = float(cfg.step_seconds)
        n = 2 * len(LEG_JOINTS)
        planes = ["frontal" if "roll" in joint else "sagittal" for joint in LEG_JOINTS]
        self._layout = GeneLayout(
            names=tuple(f"{j}_{p}" for j in LEG_JOINTS for p in ("offset", "amplitude")),
            planes=tuple(plane for plane in planes for _ in range(2)),
            kinds=("poly", "A") * len(LEG_JOINTS),
            lower=np.full(n, -float(cfg.bound)),
            upper=np.full(n, float(cfg.bound)),
        )

    @property
    def layout(self) -> GeneLayout:
        return self._layout

    def reference(self) -> FloatArray:
        return np.zeros(self._layout.size)

    def initial_population(self, n: int, rng: np.random.Generator) -> FloatArray:
        lower, upper = self._layout.lower, self._layout.upper
        return np.asarray(rng.uniform(lower, upper, (n, self._layout.size)), dtype=np.float64)

    def trajectory(self, chromosome: FloatArray, seconds: float) -> JointTrajectory:
        t = np.arange(0.0, seconds + 1e-9, 0.01)
        genes = np.asarray(chromosome).reshape(len(LEG_JOINTS), 2)
        phase = np.pi * t[:, None] / self.step
        positions = genes[:, 0] + genes[:, 1] * np.sin(phase)
        velocities = genes[:, 1] * np.cos(phase) * np.pi / self.step
        return JointTrajectory(t, positions, velocities, cycle_seconds=2 * self.step)


def make_$name(gait_cfg: DictConfig) -> SineGait:
    return SineGait(gait_cfg)


@hookimpl
def gaitbench_register_gait_models(register: Register) -> None:
    register("$name", make_$name)


@hookimpl
def gaitbench_register_configs(register: ConfigRegister) -> None:
    register("gait", "$name", $Class)
''',
}

TESTS = {
    "optimizer": "check_optimizer(make_$name, $Class(pop_size=6))",
    "fitness": "check_fitness($name, $Class())",
    "simulator": "check_simulator(make_$name, $Class(max_seconds=2.0))",
    "gait_model": "check_gait_model(make_$name, $Class())",
}

TEST = '''\
"""``$group=$name`` keeps its gaitbench.testing contract (a failure names the rule)."""

from gaitbench.testing import $check

from gaitbench_$name import $Class, $factory


def test_keeps_the_${kind}_contract() -> None:
    $call
'''

GROUPS = {"optimizer": "optimizer", "fitness": "fitness", "simulator": "sim", "gait_model": "gait"}


def write_plugin(name: str, kind: str, folder: Path) -> Path:
    """Write ``gaitbench-<name>/`` into ``folder``; return its path."""
    if not re.fullmatch(r"[a-z][a-z0-9_]*", name) or keyword.iskeyword(name):
        raise ValueError(f"plugin name {name!r}: use lower-case letters, digits and _")
    root = folder / f"gaitbench-{name}"
    if root.exists():
        raise ValueError(f"{root} already exists")
    values = {
        "name": name,
        "kind": kind,
        "group": GROUPS[kind],
        "Class": "".join(part.title() for part in name.split("_")) + "Config",
        "check": f"check_{kind}",
        "factory": name if kind == "fitness" else f"make_{name}",
    }
    values["call"] = string.Template(TESTS[kind]).substitute(values)
    package = root / f"gaitbench_{name}"
    package.mkdir(parents=True)
    (root / "tests").mkdir()
    files = {
        root / "pyproject.toml": PYPROJECT,
        package / "__init__.py": HEADER + MODULES[kind],
        root / "tests" / f"test_{name}.py": TEST,
    }
    for path, template in files.items():
        path.write_text(string.Template(template).substitute(values))
    return root


def main(argv: list[str]) -> int:
    parser = ArgumentParser(
        prog="python -m gaitbench new-plugin", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("name", help="the plugin's name: option, registered name, entry point")
    parser.add_argument("--kind", required=True, choices=sorted(MODULES))
    parser.add_argument("--dir", type=Path, default=Path.cwd(), help="where to write it")
    args = parser.parse_args(argv)
    try:
        root = write_plugin(args.name, args.kind, args.dir)
    except ValueError as error:
        parser.error(str(error))
    print(f"wrote {root}\n  pip install -e {root}\n  pytest {root / 'tests'}")
    group = GROUPS[args.kind]
    print(f"  python -m gaitbench plugins --check\n  python -m gaitbench {group}={args.name}")
    return 0
