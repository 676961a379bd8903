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

#: An empty node of the scene, keyframed along the torso's path; the camera follows it.
FOLLOW = "/gaitbench/follow"
#: The follow node takes the torso's mean position over this window (s), about one gait cycle
#: (two 0.48-s steps), so the view glides instead of swaying with every step.
FOLLOW_SECONDS = 1.0
#: Meshcat's orbit controls aim the camera at a point (``viewer.controls.target``) that no
#: keyframe can move: moving the camera alone keeps it looking back at the start. This script
#: moves that point and the camera together with the follow node before every render, from
#: the moment the page has set the camera's start pose (its last command); so the robot stays
#: where the first frame shows it, and dragging the view orbits around the robot. A page
#: opened as ``replay.html#t=<seconds>`` starts paused at that time.
FOLLOW_SCRIPT = """<script>
(function () {
  const at = parseFloat(new URLSearchParams(location.hash.slice(1)).get("t"));
  const follow = () => viewer.scene_tree.find(["gaitbench", "follow"]).object;
  let last = null;
  const setTarget = viewer.set_camera_target.bind(viewer);
  viewer.set_camera_target = function (value) {
    setTarget(value);
    last = viewer.controls.target.clone().set(0, 0, 0);
    if (!isNaN(at)) {
      viewer.animator.pause();
      viewer.animator.seek(at);
    }
    viewer.set_dirty();
  };
  const render = viewer.render.bind(viewer);
  viewer.render = function () {
    if (last !== null) {
      const now = follow().getWorldPosition(last.clone());
      const moved = now.clone().sub(last);
      viewer.camera.position.add(moved);
      viewer.controls.target.add(moved);
      last = now;
    }
    render();
  };
})();
</script>"""


class DrakeRecorder:
    """A Drake simulator that logs the robot's states and, with ``page``, records Meshcat."""

    def __init__(self, sim_cfg: Any, page: bool) -> None:
        from gaitbench_plugins.drake.simulator import drake_simulator

        self.meshcat = None
        if page:
            from pydrake.geometry import Meshcat, MeshcatParams

            self.meshcat = Meshcat(MeshcatParams(host="localhost"))  # bound to loopback
        self.simulator = drake_simulator(sim_cfg, meshcat=self.meshcat, log_states=True)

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
            _follow(self.meshcat, self.simulator.visualizer, frames)
            page = self.meshcat.StaticHtml()
            html = page.replace("</body>", FOLLOW_SCRIPT + "</body>", 1)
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


def _follow(meshcat: Any, visualizer: Any, frames: Frames) -> None:
    """Keyframes that move the follow node (:data:`FOLLOW`) along the torso's smoothed path
    across the floor, from where it starts; the page's :data:`FOLLOW_SCRIPT` moves the camera
    and the point it looks at with it. Heights are left out: the view does not bob."""
    from pydrake.math import RigidTransform

    meshcat.SetTransform(FOLLOW, RigidTransform())
    path = _smoothed(frames.torso[:, :2], frames.times, FOLLOW_SECONDS)
    animation = visualizer.get_mutable_recording()
    for time, (x, y) in zip(frames.times, path - path[0], strict=True):
        animation.SetTransform(animation.frame(time), FOLLOW, RigidTransform([x, y, 0.0]))
    visualizer.PublishRecording()


def _smoothed(values: np.ndarray, times: np.ndarray, seconds: float) -> np.ndarray:
    """Each row's mean over the rows within ``seconds / 2`` of its time."""
    half = seconds / 2
    return np.array([values[(times >= t - half) & (times <= t + half)].mean(axis=0) for t in times])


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
