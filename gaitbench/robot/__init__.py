"""The Darwin-OP-class humanoid: the one description every engine simulates and the gait drives.

``darwin_op.urdf`` holds the kinematics, masses, joint limits and foot spheres (its header
cites the sources A, A', D and F of /work/shared/robots/darwin-op.md); this module names its
parts and adds what a URDF cannot hold: the walk-ready posture and the servo figures. numpy and
the standard library only, so that the core and every engine plugin can import it.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ElementTree
from importlib import resources

import numpy as np


def _frozen(values: np.ndarray) -> np.ndarray:
    """A read-only array: a robot constant that no caller can change for the others."""
    array = np.array(values, dtype=float)
    array.flags.writeable = False
    return array


URDF_FILE = "darwin_op.urdf"
#: Namespace of the URDF's Drake extensions (the foot spheres' friction); other engines skip it.
DRAKE_NAMESPACE = "http://drake.mit.edu"
#: The floating base: "distance" and the fall rules are about its origin.
TORSO = "torso"
#: The only bodies that collide, through four spheres at the corners of each sole.
FEET = ("l_foot", "r_foot")
#: The 12 driven leg joints, in the order every trajectory and simulator uses.
LEG_JOINTS: tuple[str, ...] = tuple(
    f"{side}_{joint}"
    for side in ("l", "r")
    for joint in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
)
#: Darwin-OP walk-ready posture (robots/darwin-op.md), LEG_JOINTS order.
WALK_READY = _frozen(
    [0.0, 0.015, -0.631, 0.928, -0.524, -0.015, 0.0, -0.015, -0.631, 0.928, -0.524, 0.015]
)
#: Torso-origin height above the soles with straight legs (darwin-op.md): no fall threshold
#: can lie above it.
STANDING_TORSO_HEIGHT = 0.3417
#: Servo gains (N·m/rad, N·m·s/rad): darwin-op.md's starting point for an MX-28 at the
#: framework's P = 32; kd is close to the back-EMF slope, stall torque / no-load speed.
SERVO_KP, SERVO_KD = 20.0, 0.5
#: Reflected rotor inertia of each leg servo (kg·m²): rotor inertia × gear ratio² (193:1), an
#: estimate for the MX-28 (docs/simulator.md, "Armature").
SERVO_ARMATURE = 0.0033
#: The robot's usual quoted mass (kg) and the sum of the URDF's link masses (A's values).
QUOTED_MASS, URDF_MASS = 2.9, 3.11


@functools.cache
def _urdf_text() -> str:
    return resources.files(__name__).joinpath(URDF_FILE).read_text()


def urdf(mass_scale: float = 1.0) -> ElementTree.Element:
    """The URDF as an element tree, with every link mass and inertia multiplied by ``mass_scale``.

    Scaling mass and inertia by the same factor keeps each link's geometry.
    """
    ElementTree.register_namespace("drake", DRAKE_NAMESPACE)
    robot = ElementTree.fromstring(_urdf_text())
    for inertial in robot.iter("inertial"):
        mass = inertial.find("mass")
        mass.set("value", repr(float(mass.get("value")) * mass_scale))
        inertia = inertial.find("inertia")
        for key, value in inertia.attrib.items():
            inertia.set(key, repr(float(value) * mass_scale))
    return robot


def _leg_limits() -> tuple[np.ndarray, np.ndarray, float, float]:
    """Position limits (LEG_JOINTS order) and the one effort and speed limit of the leg servos."""
    joints = {joint.get("name"): joint.find("limit") for joint in urdf().findall("joint")}
    limits = [joints[name] for name in LEG_JOINTS]
    lower, upper = (
        _frozen([float(limit.get(key)) for limit in limits]) for key in ("lower", "upper")
    )
    (effort,) = {float(limit.get("effort")) for limit in limits}
    (speed,) = {float(limit.get("velocity")) for limit in limits}
    return lower, upper, effort, speed


#: Joint limits (rad) as rotations about +axis, LEG_JOINTS order (source A'); the MX-28's stall
#: torque (N·m) and no-load speed (rad/s) at 12 V (source F). All read from the URDF.
JOINT_LOWER, JOINT_UPPER, STALL_TORQUE, NO_LOAD_SPEED = _leg_limits()
