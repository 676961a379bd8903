"""See a run's best gait: ``python -m gaitbench replay <MLflow run id>``.

Researchers would rather watch a gait than read its 87 coefficients. The replay reads the run's
``config.yaml`` and ``best_chromosome.json`` back from MLflow, simulates the best chromosome
again in the main process with a Meshcat visualizer in the diagram (which only publishes, so
the outcome is bit-identical to the logged evaluation, and checked to be), and writes:

- ``replay.html``: the recorded Meshcat animation, self-contained (three.js inlined), offline;
- ``filmstrip.png``: stick figures of the robot, side and front view, across the episode;
- ``torso_path.png``: the torso's path seen from above, with the 170 cm target line;
- ``joints.png``: the paper's Fig. 2 for the best chromosome against the reference samples.

The files are logged to the run under ``replay/``. The tracker calls :func:`render` at the end
of every run for the two cheap pictures only: the page is 3 MB, nearly all of it the same
library code, so it is rendered on demand here (or per run with ``tracker.replay_html=true``).
Heavy modules (pydrake, mlflow, matplotlib) are imported only when needed.
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gaitbench.config import upgraded_run_config
from gaitbench.evaluation import Evaluation, EvaluationPipeline

#: Where the replay's files go among the run's artifacts.
ARTIFACT_PATH = "replay"
#: Evaluation fields that must come out of the re-simulation exactly as they were logged.
COMPARED = ("fitness", "termination", "distance", "lateral_drift", "sim_seconds")
#: Stick-figure panels per row of the filmstrip.
FILMSTRIP_FRAMES = 10
LEG_CHAIN = ("hip_pitch", "knee", "ankle_pitch")
LEG_COLORS = {"l": "tab:blue", "r": "tab:red"}


class ReplayError(Exception):
    """A user error (unknown run, missing artifact, unsupported simulator): one line, exit 2."""


@dataclass
class Replay:
    """What a replay produced: the re-simulated evaluation and the files written."""

    evaluation: Evaluation
    html: Path | None
    filmstrip: Path
    torso_path: Path
    joints: Path | None

    @property
    def files(self) -> list[Path]:
        return [p for p in (self.html, self.filmstrip, self.torso_path, self.joints) if p]


@dataclass
class Frames:
    """Stick-figure points per frame (world coordinates, m), from the logged robot states."""

    times: np.ndarray
    torso: np.ndarray  # (frames, 3) torso origin
    neck: np.ndarray  # (frames, 3)
    head: np.ndarray  # (frames, 3)
    legs: dict[str, np.ndarray]  # side -> (frames, len(LEG_CHAIN), 3) hip, knee, ankle
    soles: dict[str, np.ndarray]  # side -> (frames, 4, 3) sole corners, in polygon order


def differences(logged: dict, replayed: Evaluation) -> list[str]:
    """The compared fields whose replayed value is not exactly the logged one."""
    row = replayed.as_row()
    return [
        f"{key}: logged {logged.get(key)!r}, replayed {row[key]!r}"
        for key in COMPARED
        if logged.get(key) != row[key]
    ]


def render(
    cfg: DictConfig,
    chromosome: np.ndarray,
    out_dir: Path,
    joints: bool = True,
    html: bool = True,
) -> Replay:
    """Re-simulate ``chromosome`` as ``cfg`` says and write the animation and the pictures.

    ``joints=False`` skips the Fig. 2 joint figure (the tracker logs it already, as
    ``best_step.png``): it is the slowest picture. ``html=False`` skips the Meshcat page, and
    with it the Meshcat server: the pictures need only the logged states.
    """
    if cfg.sim.plugin != "drake":
        raise ReplayError(f"replay needs sim=drake (Meshcat); this run used sim={cfg.sim.plugin}")
    out_dir.mkdir(parents=True, exist_ok=True)
    page = out_dir / "replay.html" if html else None
    evaluation, frames, gait = record(cfg, np.asarray(chromosome, dtype=float), page)
    # The diagram and Meshcat sit in reference cycles: collect them now, so the server's port
    # and thread go with this replay rather than pile up over a multirun's jobs.
    gc.collect()
    title = (
        f"{cfg.optimizer.get('name', cfg.optimizer.plugin)}: {evaluation.termination}, "
        f"{evaluation.distance:.3f} m in {evaluation.sim_seconds:.2f} s, "
        f"fitness {evaluation.fitness:.4f}"
    )
    filmstrip = plot_filmstrip(frames, out_dir / "filmstrip.png", title)
    torso_path = plot_torso_path(
        frames, float(cfg.sim.goal_distance), out_dir / "torso_path.png", title
    )
    plot_step = getattr(gait, "plot_step", None) if joints else None
    figure = plot_step(chromosome, out_dir / "joints.png") if plot_step else None
    return Replay(evaluation, page, filmstrip, torso_path, figure)


def record(
    cfg: DictConfig, chromosome: np.ndarray, html: Path | None
) -> tuple[Evaluation, Frames, Any]:
    """Simulate logging the states, and write the Meshcat HTML to ``html`` unless it is None;
    return the outcome, the stick-figure frames and the gait model."""
    from gaitbench_plugins.drake import make_simulator

    # The pipeline is the optimisation's own (same gait, fitness and failure handling); only
    # its simulator is swapped for one that also logs states and, for the page, drives
    # Meshcat, bound to loopback.
    pipeline = EvaluationPipeline(cfg)
    meshcat = None
    if html is not None:
        from pydrake.geometry import Meshcat, MeshcatParams

        meshcat = Meshcat(MeshcatParams(host="localhost"))
    simulator = pipeline.simulator = make_simulator(cfg.sim, meshcat=meshcat, log_states=True)
    if meshcat is None:
        evaluation = pipeline.evaluate(chromosome)
    else:
        simulator.visualizer.StartRecording(set_transforms_while_recording=False)
        evaluation = pipeline.evaluate(chromosome)
        simulator.visualizer.StopRecording()
        simulator.visualizer.PublishRecording()
        _decorate_scene(meshcat, float(cfg.sim.goal_distance))
        html.write_text(meshcat.StaticHtml())
    return evaluation, stick_frames(simulator), pipeline.gait


def _decorate_scene(meshcat: Any, goal_distance: float) -> None:
    """A red line across the floor at the goal distance, and a camera seeing the whole walk."""
    from pydrake.geometry import Box, Rgba
    from pydrake.math import RigidTransform

    meshcat.SetObject("/gaitbench/target", Box(0.01, 0.8, 0.002), Rgba(0.85, 0.1, 0.1, 1.0))
    meshcat.SetTransform("/gaitbench/target", RigidTransform([goal_distance, 0.0, 0.001]))
    middle = goal_distance / 2
    meshcat.SetCameraPose(
        camera_in_world=np.array([middle, -1.6, 0.7]), target_in_world=np.array([middle, 0, 0.15])
    )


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


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _draw_stick(ax: Any, frames: Frames, i: int, axes: tuple[int, int]) -> None:
    """One robot posture projected on two world axes (0 x, 1 y, 2 z)."""
    a, b = axes
    hips = np.mean([frames.legs[side][i, 0] for side in LEG_COLORS], axis=0)
    body = np.array([hips, frames.torso[i], frames.neck[i], frames.head[i]])
    ax.plot(body[:, a], body[:, b], "k-", lw=2.5)
    ax.plot(frames.head[i, a], frames.head[i, b], "ko", ms=7)
    for side, color in LEG_COLORS.items():
        sole = frames.soles[side][i]
        chain = np.vstack([hips, frames.legs[side][i], sole.mean(axis=0)])
        ax.plot(chain[:, a], chain[:, b], "-o", color=color, lw=2, ms=3)
        outline = np.vstack([sole, sole[:1]])
        ax.plot(outline[:, a], outline[:, b], "-", color=color, lw=2)


def plot_filmstrip(frames: Frames, path: Path, title: str) -> Path:
    """Stick figures at evenly spaced times: side view (x-z) above, front view (y-z) below."""
    plt = _pyplot()
    count = min(FILMSTRIP_FRAMES, len(frames.times))
    picks = np.unique(np.linspace(0, len(frames.times) - 1, count).round().astype(int))
    fig, axes = plt.subplots(2, len(picks), figsize=(1.6 * len(picks), 5.2), squeeze=False)
    half_width = 0.22
    for column, i in enumerate(picks):
        for row, (axis, label) in enumerate(((0, "side (x–z)"), (1, "front (y–z)"))):
            ax = axes[row, column]
            _draw_stick(ax, frames, i, (axis, 2))
            centre = frames.torso[i, axis]
            ax.axhline(0.0, color="0.5", lw=1)
            ax.set_xlim(centre - half_width, centre + half_width)
            ax.set_ylim(-0.02, 0.48)
            ax.set_aspect("equal")
            ax.set_xticks([round(centre, 2)])
            ax.tick_params(labelsize=7)
            ax.set_yticks([] if column else [0.0, 0.2, 0.4])
            if row == 0:
                ax.set_title(f"t = {frames.times[i]:.2f} s", fontsize=8)
            if column == 0:
                ax.set_ylabel(f"{label}\nz (m)", fontsize=8)
    fig.suptitle(f"{title}  (left leg blue, right red)", fontsize=9)
    # Fixed margins: tight_layout cost a second over these 20 panels.
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.06, top=0.88, wspace=0.08, hspace=0.15)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_torso_path(frames: Frames, goal_distance: float, path: Path, title: str) -> Path:
    """The torso origin's path from above, with the goal line the episode ends at."""
    plt = _pyplot()
    x, y = frames.torso[:, 0], frames.torso[:, 1]
    fig, ax = plt.subplots(figsize=(8, 3.4))
    target = f"target {goal_distance * 100:.0f} cm"
    ax.axvline(goal_distance, color="tab:red", ls="--", label=target)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.plot(x, y, "-", color="k", lw=1.5, label="torso origin")
    for side, color in LEG_COLORS.items():
        sole = frames.soles[side].mean(axis=1)
        ax.plot(sole[:, 0], sole[:, 1], ".", color=color, ms=2, label=f"{side} sole centre")
    ax.plot(x[0], y[0], "go", label=f"start (t = {frames.times[0]:.1f} s)")
    ax.plot(x[-1], y[-1], "ks", label=f"end (t = {frames.times[-1]:.1f} s)")
    ax.set_xlim(min(-0.1, x.min() - 0.05), max(goal_distance + 0.1, x.max() + 0.05))
    reach = max(0.25, np.abs(y).max() + 0.05)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.set_xlabel("x, forward (m)")
    ax.set_ylabel("y, left (m)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper left", ncols=3)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# --- the command -------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m gaitbench replay",
        description="Re-simulate a run's best chromosome; write an HTML animation and pictures.",
    )
    parser.add_argument("run_id", help="the MLflow run id of one optimisation run")
    parser.add_argument(
        "--tracking-uri", help="MLflow store (default: $MLFLOW_TRACKING_URI or ./mlflow.db)"
    )
    parser.add_argument("--out", type=Path, help="output folder (default: replays/<run id>)")
    return parser


def _client(uri: str) -> Any:
    """An MlflowClient, after failing fast on a server that is down or a missing sqlite file."""
    from gaitbench_plugins.mlflow_tracker import check_reachable

    if uri.startswith(("http://", "https://")):
        try:
            check_reachable(uri)
        except ValueError as error:
            raise ReplayError(str(error)) from None
    elif uri.startswith("sqlite:///") and not Path(uri[len("sqlite:///") :]).is_file():
        raise ReplayError(f"no MLflow store at {uri} (set --tracking-uri or MLFLOW_TRACKING_URI)")
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=uri)


def load_run(client: Any, run_id: str) -> tuple[DictConfig, np.ndarray, dict]:
    """The run's config, best chromosome and the best evaluation as it was logged."""
    from mlflow.exceptions import MlflowException

    try:
        client.get_run(run_id)
    except MlflowException:
        raise ReplayError(f"no run {run_id!r} in this store") from None
    with tempfile.TemporaryDirectory() as folder:
        try:
            config = client.download_artifacts(run_id, "config.yaml", folder)
            best = client.download_artifacts(run_id, "best_chromosome.json", folder)
        except (MlflowException, OSError):
            raise ReplayError(
                f"run {run_id} has no config.yaml and best_chromosome.json (did it finish?)"
            ) from None
        cfg = upgraded_run_config(OmegaConf.load(config))
        saved = json.loads(Path(best).read_text())
    return cfg, np.array(list(saved["genes"].values()), dtype=float), saved["evaluation"]


def main(argv: list[str] | None = None) -> None:
    """``python -m gaitbench replay``: exit 2 with one line on a user error, 1 on a mismatch."""
    from gaitbench_plugins.mlflow_tracker import resolve_tracking_uri

    args = _parser().parse_args(argv)
    uri = resolve_tracking_uri(args.tracking_uri)
    try:
        client = _client(uri)
        cfg, chromosome, logged = load_run(client, args.run_id)
        out_dir = (args.out or Path("replays") / args.run_id).resolve()
        replay = render(cfg, chromosome, out_dir)
    except ReplayError as error:
        print(f"gaitbench replay: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    for path in replay.files:
        client.log_artifact(args.run_id, str(path), ARTIFACT_PATH)
    evaluation = replay.evaluation
    print(
        f"Replayed run {args.run_id}: {evaluation.termination}, distance {evaluation.distance!r} m,"
        f" fitness {evaluation.fitness!r}"
    )
    for path in replay.files:
        print(f"  {path}")
    print(f"Logged to run {args.run_id} under artifacts/{ARTIFACT_PATH}/")
    mismatch = differences(logged, evaluation)
    if mismatch:
        print("gaitbench replay: the outcome differs from the logged one:", file=sys.stderr)
        for line in mismatch:
            print(f"  {line}", file=sys.stderr)
        raise SystemExit(1)
    print("Outcome identical to the logged evaluation (" + ", ".join(COMPARED) + ").")
