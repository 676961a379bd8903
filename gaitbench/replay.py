"""Replaying a run's best gait, engine-neutrally: simulate it again with the simulator's recorder
(the optional capability ``gaitbench_register_recorders``; Drake's is in
``gaitbench_plugins.drake.recording``) and draw what it recorded.

The recorder only observes, so the outcome is bit-identical to the logged evaluation, and
checked to be. :func:`render` writes:

- ``replay.html``: the recorder's animation (Drake: Meshcat, three.js inlined), offline;
- ``filmstrip.png``: stick figures of the robot, side and front view, across the episode;
- ``torso_path.png``: the torso's path seen from above, with the 170 cm target line;
- ``joints.png``: the paper's Fig. 2 for the best chromosome against the reference samples.

Every run renders the two cheap pictures at its end (:mod:`gaitbench.finish`): the
page is 3 MB, nearly all of it the same library code, so ``python -m gaitbench replay`` renders
it on demand (or every run with ``finish.replay_html=true``). matplotlib is imported only when
drawing.
"""

from __future__ import annotations

import gc
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from gaitbench import plugins
from gaitbench.evaluation import Evaluation, EvaluationPipeline
from gaitbench.results.schema import REPLAY_DIR

#: Where the replay's files go among the run's artifacts.
ARTIFACT_PATH = REPLAY_DIR
#: Evaluation fields that must come out of the re-simulation exactly as they were logged.
COMPARED = ("fitness", "termination", "distance", "lateral_drift", "sim_seconds")
#: Stick-figure panels per row of the filmstrip.
FILMSTRIP_FRAMES = 10
#: The leg joints a stick figure shows, hip to ankle, and the sides (the robot's joint prefixes).
LEG_CHAIN = ("hip_pitch", "knee", "ankle_pitch")
LEG_COLORS = {"l": "tab:blue", "r": "tab:red"}


class ReplayError(Exception):
    """A user error (a simulator without a recorder): one line, exit 2."""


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


@dataclass
class Recording:
    """What a recorder kept of its last episode."""

    frames: Frames
    #: A self-contained HTML animation, when one was asked for.
    html: str | None = None


def recorder(sim: str) -> Any:
    """The recorder factory of simulator ``sim``; :class:`ReplayError` if it has none."""
    registry = plugins.registry()
    if sim not in registry.entries["recorder"]:
        able = ", ".join(registry.names("recorder")) or "none"
        raise ReplayError(
            f"sim={sim} cannot record an episode, so it has no replay; sims that can: {able}"
        )
    return registry.get("recorder", sim)


def differences(logged: dict, replayed: Evaluation) -> list[str]:
    """The compared fields whose replayed value is not exactly the logged one."""
    row = replayed.as_row()
    return [
        f"{key}: logged {logged.get(key)!r}, replayed {row[key]!r}"
        for key in COMPARED
        if logged.get(key) != row[key]
    ]


def caption(cfg: DictConfig, evaluation: Evaluation, run_id: str | None = None) -> str:
    """What the replay page says over the animation: run, optimiser, seed, fitness, distance
    and time, and what the red line is."""
    run = f"run {run_id} · " if run_id else ""
    optimizer = cfg.optimizer.get("name", cfg.optimizer.plugin)
    return (
        f"{run}{optimizer}, seed {cfg.seed} · fitness {evaluation.fitness:.4f} · "
        f"{evaluation.distance:.3f} m in {evaluation.sim_seconds:.2f} s "
        f"({evaluation.termination}) · red line: the goal, {float(cfg.sim.goal_distance):g} m"
    )


def with_caption(page: str, text: str) -> str:
    """``page`` with ``text`` as a fixed caption over its top left corner."""
    import html

    overlay = (
        '<div id="gaitbench-caption" style="position:fixed;top:8px;left:8px;z-index:1000;'
        "background:rgba(255,255,255,0.85);padding:6px 10px;border-radius:4px;"
        f'font:15px sans-serif;color:#111">{html.escape(text)}</div>'
    )
    return page.replace("</body>", overlay + "</body>", 1) if "</body>" in page else page + overlay


def render(
    cfg: DictConfig,
    chromosome: np.ndarray,
    out_dir: Path,
    joints: bool = True,
    html: bool = True,
    run_id: str | None = None,
) -> Replay:
    """Re-simulate ``chromosome`` as ``cfg`` says and write the animation and the pictures.

    ``joints=False`` skips the Fig. 2 joint figure (the tracker logs it already, as
    ``best_step.png``): it is the slowest picture. ``html=False`` skips the Meshcat page, and
    with it the Meshcat server: the pictures need only the logged states. ``run_id`` goes into
    the page's caption.
    """
    factory = recorder(cfg.sim.plugin)
    out_dir.mkdir(parents=True, exist_ok=True)
    page = out_dir / "replay.html" if html else None
    evaluation, frames, gait = record(
        cfg, np.asarray(chromosome, dtype=float), page, factory, run_id
    )
    # A recorder may sit in reference cycles (Drake's diagram and Meshcat do): collect it now, so
    # a server's port and thread go with this replay rather than pile up over a multirun's jobs.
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
    cfg: DictConfig,
    chromosome: np.ndarray,
    html: Path | None,
    factory: Any = None,
    run_id: str | None = None,
) -> tuple[Evaluation, Frames, Any]:
    """Simulate with the recorder of ``cfg.sim`` and write its HTML animation, captioned, to
    ``html`` unless it is None; return the outcome, the stick-figure frames and the gait
    model."""
    # The pipeline is the optimisation's own (same gait, fitness and failure handling); only
    # its simulator is swapped for the recorder.
    factory = factory or recorder(cfg.sim.plugin)
    pipeline = EvaluationPipeline(cfg)
    simulator = pipeline.simulator = factory(cfg.sim, html is not None)
    evaluation = pipeline.evaluate(chromosome)
    recording = simulator.recording(float(cfg.sim.goal_distance))
    if html is not None and recording.html is not None:
        html.write_text(with_caption(recording.html, caption(cfg, evaluation, run_id)))
    return evaluation, recording.frames, pipeline.gait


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
    fig, axes = plt.subplots(2, len(picks), figsize=(1.8 * len(picks), 5.6), squeeze=False)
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
            ax.tick_params(labelsize=10)
            ax.set_yticks([] if column else [0.0, 0.2, 0.4])
            if row == 0:
                ax.set_title(f"t = {frames.times[i]:.2f} s", fontsize=11)
            if column == 0:
                ax.set_ylabel(f"{label}\nz (m)", fontsize=11)
    fig.suptitle(f"{title}  (left leg blue, right red)", fontsize=13)
    # Fixed margins: tight_layout cost a second over these 20 panels.
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.06, top=0.86, wspace=0.1, hspace=0.18)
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
