"""A small ROBOTIS-style walking engine: the hand-designed walk the reference is fitted to.

Foot trajectories (sinusoidal lift, forward swing, lateral hip sway, vertical bob) are
turned into leg angles by analytic inverse kinematics for the Darwin-OP leg (thigh and
calf 93 mm, ankle to sole 33.5 mm). The structure follows ROBOTIS' ``Walking.cpp``; the
code is our own. Defaults are the set that walked at the paper's 0.48 s per step in the
gait notes (the stock set falls sideways at that timing).

Time origin: step 0 starts in the middle of a double-support phase with the left leg as
support, so the right foot swings during the single-support phase centred in step 0.
Angles follow the project convention (rotations about +x/+y/+z, hip flexion negative,
knee flexion positive), in :data:`gaitbench.trajectory.LEG_JOINTS` order.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

THIGH = 0.093
CALF = 0.093
ANKLE_TO_SOLE = 0.0335
HIP_TO_SOLE = THIGH + CALF + ANKLE_TO_SOLE


@dataclass(frozen=True)
class EngineParams:
    """Walking-engine parameters (metres, seconds, radians)."""

    #: One step (half a gait cycle).
    step_seconds: float = 0.48
    #: Share of the cycle with both feet on the ground (ROBOTIS stock: 0.1).
    dsp_ratio: float = 0.2
    #: Forward amplitude X: each foot moves from -X to +X relative to its hip (stock: 20 mm).
    step_x: float = 0.035
    #: Lateral hip sway amplitude (stock: 20 mm).
    sway_y: float = 0.030
    #: Foot lift height (stock: 40 mm).
    lift_z: float = 0.030
    #: Vertical body bob, peak to peak 2 * bob_z (stock: 5 mm).
    bob_z: float = 0.005
    #: Fore-aft body swing as a share of step_x (ROBOTIS STEP_FB_RATIO).
    fb_ratio: float = 0.28
    x_offset: float = -0.010
    #: Total lateral foot spread added to the hip offset (each foot gets half, outward).
    y_offset: float = 0.005
    #: Hips lowered by this much below the straight-leg height.
    z_offset: float = 0.020
    #: Torso lean, subtracted from both hip pitches (stock: 13 degrees).
    hip_pitch_offset: float = float(np.deg2rad(10.0))
    #: Step length X ramps in linearly over this long from standing.
    x_ramp_seconds: float = 1.0

    def as_dict(self) -> dict:
        return asdict(self)


def leg_ik(ankle: np.ndarray) -> np.ndarray:
    """Joint angles [yaw, roll, pitch, knee, ankle pitch, ankle roll] for a flat foot.

    ``ankle`` (..., 3) is the ankle-axes point relative to the hip roll/pitch centre in an
    upright pelvis frame. Yaw is zero (straight walking); the foot stays parallel to the
    pelvis, so ankle pitch cancels hip and knee pitch and ankle roll cancels hip roll.
    """
    x, y, z = ankle[..., 0], ankle[..., 1], ankle[..., 2]
    roll = np.arctan2(y, -z)
    z_plane = -np.hypot(y, z)
    reach = np.hypot(x, z_plane)
    cos_knee = (reach**2 - THIGH**2 - CALF**2) / (2 * THIGH * CALF)
    if np.any(np.abs(cos_knee) > 1):
        raise ValueError("leg IK: foot target out of reach")
    knee = np.arccos(cos_knee)
    hip_pitch = np.arctan2(-x, -z_plane) - np.arctan2(
        CALF * np.sin(knee), THIGH + CALF * np.cos(knee)
    )
    ankle_pitch = -(hip_pitch + knee)
    zeros = np.zeros_like(x)
    return np.stack([zeros, roll, hip_pitch, knee, ankle_pitch, -roll], axis=-1)


def _swing_progress(tau: np.ndarray, p: EngineParams) -> np.ndarray:
    """0 -> 1 across the single-support phase of a step, clamped in double support."""
    dsp_half = p.dsp_ratio * p.step_seconds / 2
    ssp = p.step_seconds - 2 * dsp_half
    return np.clip((tau - dsp_half) / ssp, 0.0, 1.0)


def joint_angles(times: np.ndarray, p: EngineParams = EngineParams()) -> np.ndarray:
    """Commanded angles (len(times), 12) of both legs, LEG_JOINTS order, at absolute times."""
    t = np.asarray(times, dtype=float)
    step = np.floor(t / p.step_seconds)
    tau = t - step * p.step_seconds
    left_support = (step % 2) == 0
    s = _swing_progress(tau, p)

    ramp = np.clip(t / p.x_ramp_seconds, 0.0, 1.0) if p.x_ramp_seconds > 0 else 1.0
    amplitude = p.step_x * ramp
    phase = 2 * np.pi * t / p.step_seconds
    x_body = -amplitude * p.fb_ratio * np.sin(phase)
    y_sway = p.sway_y * np.sin(np.pi * t / p.step_seconds)
    z_bob = p.bob_z * (1 + np.cos(phase))

    swing_x = -amplitude * np.cos(np.pi * s)
    support_x = -swing_x
    lift = p.lift_z * (1 - np.cos(2 * np.pi * s)) / 2
    x_left = np.where(left_support, support_x, swing_x)
    x_right = np.where(left_support, swing_x, support_x)
    z_left = np.where(left_support, 0.0, lift)
    z_right = np.where(left_support, lift, 0.0)

    height = THIGH + CALF - p.z_offset - z_bob
    angles = []
    for side, x_move, z_lift in ((1.0, x_left, z_left), (-1.0, x_right, z_right)):
        ankle = np.stack(
            [
                p.x_offset + x_body + x_move,
                side * p.y_offset / 2 - y_sway,
                -(height - z_lift),
            ],
            axis=-1,
        )
        q = leg_ik(ankle)
        q[..., 2] -= p.hip_pitch_offset
        angles.append(q)
    return np.concatenate(angles, axis=-1)


def steady_step_samples(
    p: EngineParams = EngineParams(), sample_seconds: float = 0.04, settle_steps: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """Step-local times and commanded angles (n, 12) of one steady left-support step.

    As in the paper: one step, sampled every ``sample_seconds`` from its start to its end
    inclusive (13 samples at 0.48 s / 0.04 s), after the step-length ramp has finished.
    """
    n = int(round(p.step_seconds / sample_seconds)) + 1
    tau = np.linspace(0.0, p.step_seconds, n)
    steps = max(settle_steps, 2 * int(np.ceil(p.x_ramp_seconds / (2 * p.step_seconds))) + 2)
    start = 2 * (steps // 2) * p.step_seconds
    return tau, joint_angles(start + tau, p)
