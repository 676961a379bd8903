"""A gait's robustness map: its episodes over a grid of worlds, as rows, a CSV and figures.

The grid is deterministic (no draws): friction x lateral push impulse (each cell pushed once
to the left and once to the right), and one-key sweeps of payload and forward slope. Each
gait is simulated in every world of the grid (:func:`simulate`, one batch on an evaluator);
:func:`rows` tabulates the outcomes, :func:`write` saves the CSV, the map (survival and
distance per gait) and the sweeps. Both the ``robustness`` command and a run's end
(``finish.robustness_map=true``) use these.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gaitbench.checks import ranged
from gaitbench.records import SURVIVED
from gaitbench.results import schema
from gaitbench.world import GRAVITY, MAX_SLOPE_DEG, NOMINAL, World

MAP = "robustness_map.png"
SWEEPS = "robustness_sweeps.png"
TABLE = "robustness.csv"
COLUMNS = (
    "gait",
    "sweep",
    "friction",
    "push",
    "payload",
    "slope_deg",
    "fitness",
    "distance",
    "termination",
    "survived",
)


@dataclass(frozen=True)
class Grid:
    """The worlds of a robustness map (push: N·s sideways, over ``push_seconds``)."""

    friction: tuple[float, ...] = (0.05, 0.1, 0.2, 0.4, 0.7, 1.0)
    push: tuple[float, ...] = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
    payload: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3, 0.45, 0.6)
    slope_deg: tuple[float, ...] = (-4.0, -2.0, -1.0, 0.0, 1.0, 2.0, 4.0)
    push_start: float = 2.0
    push_seconds: float = 0.1

    def worlds(self) -> list[tuple[dict[str, Any], World]]:
        """(cell, world) of every episode: the map's cells twice (push left, push right), then
        the payload and slope sweeps (slope > 0: downhill ahead)."""
        cells: list[tuple[dict[str, Any], World]] = []
        for friction in self.friction:
            for push in self.push:
                for sign in (1.0, -1.0):
                    force = (0.0, sign * push / self.push_seconds + 0.0)
                    world = World(friction=friction)
                    if push:
                        world = World(
                            friction=friction,
                            push_force=force,
                            push_start=self.push_start,
                            push_seconds=self.push_seconds,
                        )
                    cells.append(({"sweep": "map", "friction": friction, "push": push}, world))
        for payload in self.payload:
            cells.append(({"sweep": "payload", "payload": payload}, World(payload=payload)))
        for degrees in self.slope_deg:
            tilt = math.radians(degrees)
            gravity = (GRAVITY * math.sin(tilt) + 0.0, 0.0, -GRAVITY * math.cos(tilt))
            world = World(gravity=gravity) if degrees else NOMINAL
            cells.append(({"sweep": "slope", "slope_deg": degrees}, world))
        return cells


@dataclass
class RobustnessConfig:
    """The ``robustness`` section: the grid of the map a run draws of its best gait at its end
    with ``finish.robustness_map`` (the grid's defaults are :class:`Grid`'s)."""

    #: The map's foot-ground friction coefficients (one axis of its grid).
    friction: list[float] = field(default_factory=lambda: list(Grid.friction))
    #: The map's sideways pushes (N·s; its other axis), each tried to the left and the right.
    push: list[float] = field(default_factory=lambda: list(Grid.push))
    #: The payload sweep: masses (kg) added at the torso, at nominal friction.
    payload: list[float] = field(default_factory=lambda: list(Grid.payload))
    #: The slope sweep: ground slopes (deg; > 0 downhill ahead), at nominal friction.
    slope_deg: list[float] = field(default_factory=lambda: list(Grid.slope_deg))
    #: When (s after the start) the map's pushes begin.
    push_start: float = ranged(Grid.push_start, ge=0)


def grid_of(section: Any) -> Grid:
    """The :class:`Grid` a ``robustness`` config section describes."""
    return Grid(
        friction=tuple(float(v) for v in section.friction),
        push=tuple(float(v) for v in section.push),
        payload=tuple(float(v) for v in section.payload),
        slope_deg=tuple(float(v) for v in section.slope_deg),
        push_start=float(section.push_start),
    )


def check_grid(grid: Grid, max_seconds: float, names: dict[str, str] | None = None) -> None:
    """Raise ValueError naming the first list that is empty or unphysical, or a push that
    would end after an episode of ``max_seconds``; ``names`` are how the user spelt the keys
    (default: ``robustness.<field>``)."""

    def name(key: str) -> str:
        return (names or {}).get(key, f"robustness.{key}")

    for key, values, low, strict in (
        ("friction", grid.friction, 0.0, True),
        ("push", grid.push, 0.0, False),
        ("payload", grid.payload, 0.0, False),
        ("slope_deg", grid.slope_deg, -MAX_SLOPE_DEG, False),
    ):
        bad = not values or not all(math.isfinite(v) for v in values)
        bad = bad or any(v <= low if strict else v < low for v in values)
        allowed = f"{'>' if strict else '>='} {low:g}"
        if key == "slope_deg":
            bad = bad or any(v > MAX_SLOPE_DEG for v in values)
            allowed = f"in [{-MAX_SLOPE_DEG:g}, {MAX_SLOPE_DEG:g}]"
        if bad:
            raise ValueError(
                f"{name(key)}={list(values)} is refused; allowed: a non-empty list, each {allowed}"
            )
    if not (math.isfinite(grid.push_start) and grid.push_start >= 0):
        raise ValueError(f"{name('push_start')}={grid.push_start:g} is refused; allowed: >= 0")
    push_end = grid.push_start + grid.push_seconds
    if push_end > max_seconds:
        raise ValueError(
            f"{name('push_start')}={grid.push_start:g}: the push ends at {push_end:g} s, after "
            f"the episode's sim.max_seconds={max_seconds:g}"
        )


def gaits_of(gait_model: Any, best: np.ndarray) -> dict[str, np.ndarray]:
    """The gaits a map shows: the best, and the gait model's reference walk if it has one."""
    gaits = {"best": np.asarray(best, dtype=float)}
    if hasattr(gait_model, "reference"):
        gaits["reference"] = np.asarray(gait_model.reference(), dtype=float)
    return gaits


def simulate(gaits: dict[str, np.ndarray], grid: Grid, evaluator: Any) -> list[dict]:
    """Every gait in every world of ``grid``, as one batch on ``evaluator``: the table's rows."""
    cells = grid.worlds()
    batch = np.array([x for x in gaits.values() for _ in cells])
    evaluations = evaluator.evaluate(batch, [world for _ in gaits for _, world in cells])
    table = []
    for index, name in enumerate(gaits):
        table += rows(name, cells, evaluations[index * len(cells) : (index + 1) * len(cells)])
    return table


def title(name: str, cfg: Any) -> str:
    """The figures' title: the run's ``name``, its engine, how long its episodes are."""
    return f"{name} ({cfg.sim.plugin}, {cfg.sim.max_seconds:g}-s episodes)"


def write(table: list[dict], grid: Grid, folder: Path, title: str) -> tuple[list[Path], dict]:
    """The CSV and both figures in ``folder``, and each gait's survival metric."""
    gaits = list(dict.fromkeys(r["gait"] for r in table))
    folder.mkdir(parents=True, exist_ok=True)
    paths = [write_csv(table, folder / TABLE), *draw(table, grid, gaits, folder, title)]
    return paths, {schema.robustness_metric(g): survival(table, g) for g in gaits}


def rows(gait: str, cells: list[tuple[dict[str, Any], World]], evaluations: list[Any]) -> list:
    """One row per episode (:data:`COLUMNS`)."""
    table = []
    for (cell, _), evaluation in zip(cells, evaluations, strict=True):
        row = {"gait": gait, "friction": "", "push": "", "payload": "", "slope_deg": "", **cell}
        row.update(
            fitness=evaluation.fitness,
            distance=evaluation.distance,
            termination=evaluation.termination,
            survived=int(evaluation.termination in SURVIVED),
        )
        table.append(row)
    return table


def write_csv(table: list[dict], path: Path) -> Path:
    with path.open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(table)
    return path


def _map(table: list[dict], gait: str, grid: Grid, value: str) -> np.ndarray:
    """friction x push matrix of ``value``, the mean of the left and right push."""
    out = np.full((len(grid.friction), len(grid.push)), np.nan)
    for i, friction in enumerate(grid.friction):
        for j, push in enumerate(grid.push):
            values = [
                float(r[value])
                for r in table
                if r["gait"] == gait
                and r["sweep"] == "map"
                and r["friction"] == friction
                and r["push"] == push
            ]
            out[i, j] = np.mean(values)
    return out


def survival(table: list[dict], gait: str) -> float:
    """Share of the map's episodes the gait survived."""
    return float(
        np.mean([r["survived"] for r in table if r["gait"] == gait and r["sweep"] == "map"])
    )


def draw(table: list[dict], grid: Grid, gaits: list[str], folder: Path, title: str) -> list[Path]:
    """The map (survival and distance, a column per gait) and the sweeps, as PNGs."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.6 * len(gaits), 7.6), layout="constrained")
    axes = fig.subplots(2, len(gaits), squeeze=False)
    distances = [_map(table, gait, grid, "distance") for gait in gaits]
    top = max(float(np.nanmax(d)) for d in distances)
    bottom = min(0.0, *(float(np.nanmin(d)) for d in distances))
    for column, gait in enumerate(gaits):
        for row, (value, label, limits, cmap) in enumerate(
            (
                ("survived", "survival (share of 2 pushes)", (0.0, 1.0), "RdYlGn"),
                ("distance", "distance (m)", (bottom, top), "viridis"),
            )
        ):
            ax = axes[row, column]
            matrix = _map(table, gait, grid, value)
            image = ax.imshow(
                matrix, origin="lower", cmap=cmap, vmin=limits[0], vmax=limits[1], aspect="auto"
            )
            for (i, j), v in np.ndenumerate(matrix):
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=7)
            ax.set_xticks(range(len(grid.push)), [f"{p:g}" for p in grid.push])
            ax.set_yticks(range(len(grid.friction)), [f"{f:g}" for f in grid.friction])
            ax.set_xlabel(
                f"lateral push (N·s over {grid.push_seconds:g} s at {grid.push_start:g} s)"
            )
            ax.set_ylabel("friction")
            ax.set_title(f"{gait}: {label}")
            fig.colorbar(image, ax=ax, shrink=0.8)
    fig.suptitle(title)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / MAP]
    fig.savefig(paths[0], dpi=100)

    fig = Figure(figsize=(10, 7), layout="constrained")
    axes = fig.subplots(2, 2, squeeze=False)
    for column, (sweep, key, label) in enumerate(
        (
            ("payload", "payload", "payload at the torso (kg)"),
            ("slope", "slope_deg", "slope (deg, > 0 downhill)"),
        )
    ):
        for gait in gaits:
            picked = [r for r in table if r["gait"] == gait and r["sweep"] == sweep]
            x = [float(r[key]) for r in picked]
            axes[0, column].plot(x, [float(r["distance"]) for r in picked], "o-", label=gait)
            axes[1, column].plot(x, [r["survived"] for r in picked], "o-", label=gait)
        axes[0, column].set_ylabel("distance (m)")
        axes[1, column].set_ylabel("survived")
        axes[1, column].set_ylim(-0.05, 1.05)
        axes[1, column].set_xlabel(label)
        axes[0, column].legend()
    fig.suptitle(title)
    paths.append(folder / SWEEPS)
    fig.savefig(paths[1], dpi=100)
    return paths
