"""Drake's recorder (``gaitbench_register_recorders``): the simulator with a state log and, for
the replay page, a Meshcat visualizer, which only publish, so episodes stay bit-identical.

It draws the robot's stick figure from the plant (joint frames, foot contact spheres) into the
engine-neutral :class:`gaitbench.replay.Frames`; ``gaitbench.replay`` makes the pictures.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gaitbench.replay import LEG_CHAIN, LEG_COLORS, Frames, Recording
from gaitbench.trajectory import JointTrajectory


class DrakeRecorder:
    """A Drake simulator that logs the robot's states and, with ``page``, records Meshcat."""

    def __init__(self, sim_cfg: Any, page: bool) -> None:
        from gaitbench_plugins.drake import make_simulator

        self.meshcat = None
        if page:
            from pydrake.geometry import Meshcat, MeshcatParams

            self.meshcat = Meshcat(MeshcatParams(host="localhost"))  # bound to loopback
        self.simulator = make_simulator(sim_cfg, meshcat=self.meshcat, log_states=True)

    def run_episode(self, trajectory: JointTrajectory):
        visualizer = self.simulator.visualizer
        if visualizer is None:
            return self.simulator.run_episode(trajectory)
        visualizer.StartRecording(set_transforms_while_recording=False)
        episode = self.simulator.run_episode(trajectory)
        visualizer.StopRecording()
        visualizer.PublishRecording()
        return episode

    def recording(self, goal_distance: float) -> Recording:
        frames = stick_frames(self.simulator)
        html = None
        if self.meshcat is not None:
            _decorate_scene(self.meshcat, goal_distance)
            _follow(self.simulator.visualizer, frames)
            html = self.meshcat.StaticHtml()
        return Recording(frames, html)


def _decorate_scene(meshcat: Any, goal_distance: float) -> None:
    """A red line across the floor at the goal distance, with a post at each end so that it
    shows from the side (the page's caption names it), and the camera beside the robot's
    start, close enough that the legs show."""
    from pydrake.geometry import Box, Rgba
    from pydrake.math import RigidTransform

    red = Rgba(0.85, 0.1, 0.1, 1.0)
    meshcat.SetObject("/gaitbench/target", Box(0.01, 0.8, 0.002), red)
    meshcat.SetTransform("/gaitbench/target", RigidTransform([goal_distance, 0.0, 0.001]))
    for side in (-1, 1):
        post = f"/gaitbench/target_post_{'lr'[side > 0]}"
        meshcat.SetObject(post, Box(0.01, 0.01, 0.3), red)
        meshcat.SetTransform(post, RigidTransform([goal_distance, 0.4 * side, 0.15]))
    meshcat.SetCameraPose(
        camera_in_world=np.array([0.15, -0.9, 0.45]), target_in_world=np.array([0.15, 0, 0.2])
    )


def _follow(visualizer: Any, frames: Frames) -> None:
    """Keyframes that move the camera (Meshcat's ``/Cameras/default``) along x with the torso,
    so the robot stays in view at the size the start frame has."""
    from pydrake.math import RigidTransform

    animation = visualizer.get_mutable_recording()
    for time, x in zip(frames.times, frames.torso[:, 0], strict=True):
        animation.SetTransform(
            animation.frame(time),
            "/Cameras/default",
            RigidTransform([x - frames.torso[0, 0], 0, 0]),
        )
    visualizer.PublishRecording()


def stick_frames(simulator: Any) -> Frames:
    """Joint and sole positions of every logged frame of the simulator's last episode."""
    from pydrake.math import RigidTransform

    times, positions = simulator.logged_states()
    plant, model = simulator.plant, simulator.model
    context = plant.CreateDefaultContext()
    torso, neck, head = (plant.GetBodyByName(name, model) for name in ("torso", "neck", "head"))
    joints = {
        side: [plant.GetJointByName(f"{side}_{name}", model).frame_on_child() for name in LEG_CHAIN]
        for side in LEG_COLORS
    }
    corners = {}
    for side, foot, centers in zip(
        LEG_COLORS, simulator.foot_bodies, simulator.foot_sphere_centers, strict=True
    ):
        middle = centers.mean(axis=0)
        order = np.argsort(np.arctan2(centers[:, 1] - middle[1], centers[:, 0] - middle[0]))
        sole = centers[order] - [0.0, 0.0, simulator.foot_sphere_radius]
        corners[side] = (foot, sole)
    points: dict[str, list] = {"torso": [], "neck": [], "head": []}
    legs: dict[str, list] = {side: [] for side in LEG_COLORS}
    soles: dict[str, list] = {side: [] for side in LEG_COLORS}
    for q in positions:
        plant.SetPositions(context, model, q)
        for name, body in (("torso", torso), ("neck", neck), ("head", head)):
            points[name].append(plant.EvalBodyPoseInWorld(context, body).translation())
        for side in LEG_COLORS:
            legs[side].append([f.CalcPoseInWorld(context).translation() for f in joints[side]])
            foot, sole = corners[side]
            X_WF: RigidTransform = plant.EvalBodyPoseInWorld(context, foot)
            soles[side].append(X_WF.multiply(sole.T).T)
    return Frames(
        times=times,
        **{name: np.array(values) for name, values in points.items()},
        legs={side: np.array(values) for side, values in legs.items()},
        soles={side: np.array(values) for side, values in soles.items()},
    )
