"""The paper's joint-trajectory model: Eq. 1 polynomials and Eq. 2 truncated Fourier series.

One step is modelled with the left leg as support; the next step swaps the roles and
mirrors the angles (M on [yaw, roll, pitch, knee, ankle pitch, roll]). Every gene is one
coefficient of one equation; :class:`PolyTfsModel` turns a chromosome into a
:class:`~gaitbench.trajectory.JointTrajectory` for the simulator. See docs/gait-model.md.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

import numpy as np
from gaitbench_plugins.poly_tfs.config import PARAMETERISATIONS
from gaitbench_plugins.poly_tfs.equations import (
    LEG,
    MIRROR,
    REFERENCE_PATH,
    equations,
    frequency_bands,
)

from gaitbench.genome import GeneLayout
from gaitbench.robot import JOINT_LOWER, JOINT_UPPER, LEG_JOINTS, WALK_READY
from gaitbench.trajectory import JointTrajectory


def _smoothstep(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C1 smoothstep on [0, 1] and its derivative."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x), 6 * x * (1 - x)


class PolyTfsModel:
    """Chromosome -> joint targets, for one configured layout (degree, terms, sharing)."""

    def __init__(self, cfg: Any, reference: np.ndarray | None = None) -> None:
        """``reference`` overrides the stored one (the fit passes its result this way)."""
        if cfg.parameterisation not in PARAMETERISATIONS:
            raise ValueError(
                f"unknown parameterisation {cfg.parameterisation!r}; allowed: {PARAMETERISATIONS}"
            )
        if cfg.poly_degree < 0 or cfg.tfs_terms < 1:
            raise ValueError("poly_degree must be >= 0 and tfs_terms >= 1")
        self.cfg = cfg
        self.step_seconds = float(cfg.step_seconds)
        self.conditioned = cfg.parameterisation == "conditioned"
        self.degree = int(cfg.poly_degree)
        self.terms = int(cfg.tfs_terms)
        self.equations = equations(bool(cfg.share_yaw), bool(cfg.share_frontal))
        self.poly_eqs = [e for e in self.equations if e.kind == "poly"]
        self.tfs_eqs = [e for e in self.equations if e.kind == "tfs"]
        self.names, self.planes, self.kinds = self._gene_names()
        n_poly = len(self.poly_eqs) * (self.degree + 1)
        self.poly_index = np.arange(n_poly).reshape(len(self.poly_eqs), self.degree + 1)
        self.tfs_index = n_poly + np.arange(len(self.tfs_eqs) * self.terms * 3).reshape(
            len(self.tfs_eqs), self.terms, 3
        )
        self.slot_source = self._slot_source()
        self._reference = (
            self._load_reference() if reference is None else np.asarray(reference, dtype=float)
        )
        self.layout = self._layout(self._reference)

    @property
    def key(self) -> str:
        """Identifies the layout whose reference chromosome reference.json stores."""
        return (
            f"{self.cfg.parameterisation}-deg{self.degree}-terms{self.terms}"
            f"-yaw{'shared' if self.cfg.share_yaw else 'split'}"
            f"-frontal{'shared' if self.cfg.share_frontal else 'split'}"
            f"-T{self.step_seconds:g}"
        )

    def _gene_names(self) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
        names, planes, kinds = [], [], []
        for eq in self.poly_eqs:
            for k in range(self.degree + 1):
                names.append(f"{eq.name}.a{k}")
                planes.append(eq.plane)
                kinds.append("poly")
        for eq in self.tfs_eqs:
            for i in range(1, self.terms + 1):
                for kind in ("A", "B", "C"):
                    names.append(f"{eq.name}.{kind}{i}")
                    planes.append(eq.plane)
                    kinds.append(kind)
        return tuple(names), tuple(planes), tuple(kinds)

    def _slot_source(self) -> np.ndarray:
        """For each of the 12 role slots, the index of the equation (poly, then TFS) driving it."""
        source = np.full(12, -1)
        for row, eq in enumerate(self.poly_eqs + self.tfs_eqs):
            source[list(eq.slots)] = row
        return source

    # --- bounds and reference -------------------------------------------------

    def _layout(self, reference: np.ndarray) -> GeneLayout:
        """Bounds in absolute units per gene type, around the reference (docs: "Bounds")."""
        b = self.cfg.bounds
        half = np.zeros(len(self.names))
        kinds = np.array(self.kinds)
        half[kinds == "poly"] = b.poly
        half[kinds == "A"] = b.A
        half[kinds == "C"] = b.C if self.conditioned else np.pi
        lower, upper = reference - half, reference + half
        if self.conditioned:
            bands = frequency_bands(self.terms, self.step_seconds)
            b_lower = np.broadcast_to(bands[:, 0], self.tfs_index[..., 1].shape)
            b_upper = np.broadcast_to(bands[:, 1], self.tfs_index[..., 1].shape)
        else:
            b_lower, b_upper = 0.0, b.literal_b_max * 2 * np.pi / self.step_seconds
        lower[self.tfs_index[..., 1]] = b_lower
        upper[self.tfs_index[..., 1]] = b_upper
        return GeneLayout(self.names, self.planes, self.kinds, lower, upper)

    def _load_reference(self) -> np.ndarray:
        path = Path(self.cfg.reference) if self.cfg.reference else REFERENCE_PATH
        data = read_json(str(path))
        if "names" in data and "values" in data:
            entry = data
        elif self.key in data.get("chromosomes", {}):
            entry = data["chromosomes"][self.key]
        else:
            from gaitbench_plugins.poly_tfs.fitting import fit_reference, samples_for

            unfitted = PolyTfsModel(self.cfg, reference=np.zeros(len(self.names)))
            entry = fit_reference(unfitted, samples_for(self.step_seconds, data))
        names, values = entry["names"], entry["values"]
        if len(names) != len(values):
            raise ValueError(
                f"reference {path} has {len(names)} names but {len(values)} values; "
                "they must pair up, one value per gene name"
            )
        by_name = dict(zip(names, values, strict=True))
        missing = [n for n in self.names if n not in by_name]
        if missing:
            raise ValueError(f"reference {path} lacks genes {missing[:5]} for layout {self.key}")
        values = np.array([by_name[n] for n in self.names], dtype=float)
        bad = [n for n, v in zip(self.names, values, strict=True) if not np.isfinite(v)]
        if bad:
            raise ValueError(f"reference {path} has non-finite genes: {', '.join(bad[:5])}")
        return values

    def reference(self) -> np.ndarray:
        """The reference chromosome: the fit of the hand-designed walk (a copy)."""
        return self._reference.copy()

    def initial_population(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` chromosomes: reference plus Gaussian noise, or uniform over the bounds."""
        lo, hi = self.layout.lower, self.layout.upper
        init = self.cfg.init
        if init.kind == "uniform":
            return rng.uniform(lo, hi, size=(n, self.layout.size))
        if init.kind != "around_reference":
            raise ValueError(f"unknown init.kind {init.kind!r}; allowed: around_reference, uniform")
        noise = rng.normal(size=(n, self.layout.size)) * init.sigma * (hi - lo)
        population = np.clip(self._reference + noise, lo, hi)
        if init.include_reference and n > 0:
            population[0] = self._reference
        return population

    # --- evaluation -----------------------------------------------------------

    def step_angles(self, chromosome: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Role-vector angles and rates (len(tau), 12) of one left-support step at local times.

        Columns 0-5 are the support (left) leg, 6-11 the swing (right) leg, each in LEG order.
        The equations are evaluated as written, also outside [0, T] (used for blending).
        """
        return self.evaluate(self.layout.check(chromosome), tau)

    def evaluate(self, x: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`step_angles` without the gene check (for the fit, before bounds exist)."""
        tau = np.asarray(tau, dtype=float)
        half = self.step_seconds / 2
        if self.conditioned:
            u, du, t_tfs = (tau - half) / half, 1.0 / half, tau - half
        else:
            u, du, t_tfs = tau, 1.0, tau
        powers = np.arange(self.degree + 1)
        basis = np.ones((tau.size, self.degree + 1))
        basis[:, 1:] = np.cumprod(np.broadcast_to(u[:, None], (tau.size, self.degree)), axis=1)
        dbasis = np.zeros_like(basis)
        dbasis[:, 1:] = powers[1:] * basis[:, :-1] * du
        coeffs = x[self.poly_index]
        abc = x[self.tfs_index]
        a, b, c = abc[..., 0], abc[..., 1], abc[..., 2]
        arg = t_tfs[:, None, None] * b + c
        # Element-wise sums, not matmul: BLAS threads crawl when workers share the cores.
        values = np.concatenate(
            [(basis[:, None, :] * coeffs).sum(axis=-1), (a * np.sin(arg)).sum(axis=-1)], axis=1
        )
        rates = np.concatenate(
            [(dbasis[:, None, :] * coeffs).sum(axis=-1), (a * b * np.cos(arg)).sum(axis=-1)],
            axis=1,
        )
        return values[:, self.slot_source], rates[:, self.slot_source]

    def trajectory(self, chromosome: np.ndarray, seconds: float) -> JointTrajectory:
        """Joint targets for an episode of ``seconds``, on ``knot_seconds`` knots.

        Steps alternate left/right support with mirrored angles; at each step boundary the
        two steps' equations are cross-faded over ``blend_seconds`` (C1, so positions and
        rates are continuous); the whole gait is ramped in from the walk-ready posture over
        ``ramp_seconds``; targets are clipped to the joint limits.
        """
        T = self.step_seconds
        times = np.arange(0.0, seconds + 1e-9, self.cfg.knot_seconds)
        step = np.floor(times / T)
        tau = times - step * T
        x = self.layout.check(chromosome)
        q, dq = self._legs(x, tau, step)
        w = self.cfg.blend_seconds
        if w > 0:
            # Offset from the nearest boundary, and which step lies on its other side.
            offset = np.where(tau < T / 2, tau, tau - T)
            idx = np.flatnonzero(np.abs(offset) < w / 2)
            after = offset[idx] >= 0
            other_q, other_dq = self._legs(
                x, tau[idx] + np.where(after, T, -T), step[idx] + np.where(after, -1, 1)
            )
            # s weighs the later step: 0 at the window's start, 1 at its end.
            s, ds = _smoothstep((offset[idx] + w / 2) / w)
            s, ds = s[:, None], ds[:, None] / w
            sign = np.where(after, 1.0, -1.0)[:, None]
            # later - earlier, seen from this knot's own step.
            gap_q, gap_dq = sign * (q[idx] - other_q), sign * (dq[idx] - other_dq)
            earlier_q = np.where(after[:, None], other_q, q[idx])
            earlier_dq = np.where(after[:, None], other_dq, dq[idx])
            q[idx] = earlier_q + s * gap_q
            dq[idx] = earlier_dq + s * gap_dq + ds * gap_q
        if self.cfg.ramp_seconds > 0:
            r, dr = _smoothstep(times / self.cfg.ramp_seconds)
            dr = dr / self.cfg.ramp_seconds
            dq = r[:, None] * dq + dr[:, None] * (q - WALK_READY)
            q = WALK_READY + r[:, None] * (q - WALK_READY)
        clipped = (q < JOINT_LOWER) | (q > JOINT_UPPER)
        q = np.clip(q, JOINT_LOWER, JOINT_UPPER)
        dq = np.where(clipped, 0.0, dq)
        return JointTrajectory(times, q, dq, cycle_seconds=2 * T, joints=LEG_JOINTS)

    def _legs(
        self, x: np.ndarray, tau: np.ndarray, step: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """LEG_JOINTS angles and rates: even steps left support, odd steps mirrored and swapped."""
        role_q, role_dq = self.evaluate(x, tau)
        odd = (step % 2 == 1)[:, None]
        return _swap_mirror(role_q, odd), _swap_mirror(role_dq, odd)

    def plot_step(self, chromosome: np.ndarray, path: str | Path) -> Path:
        """Save a Fig. 2-like PNG of one step of ``chromosome``: every joint's curve against the
        reference samples."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        samples = json.loads(REFERENCE_PATH.read_text())["samples"]
        tau_s = np.asarray(samples["times"])
        angles = np.asarray(samples["angles"])
        tau = np.linspace(0.0, self.step_seconds, 200)
        curve, _ = self.step_angles(chromosome, tau)
        fig, axes = plt.subplots(4, 3, figsize=(11, 10), sharex=True)
        order = [
            ("support", LEG[2:5]),
            ("swing", LEG[2:5]),
            ("support", (LEG[0], LEG[1], LEG[5])),
            ("swing", (LEG[0], LEG[1], LEG[5])),
        ]
        for r, (role, joints) in enumerate(order):
            for c, joint in enumerate(joints):
                slot = (0 if role == "support" else 6) + LEG.index(joint)
                ax = axes[r, c]
                ax.plot(tau_s, angles[:, slot], "o", ms=4, label="reference samples")
                ax.plot(tau, curve[:, slot], "-", label="model")
                ax.set_title(f"{role} {joint.replace('_', ' ')}", fontsize=9)
                ax.grid(alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("step time (s)")
        for ax in axes[:, 0]:
            ax.set_ylabel("angle (rad)")
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"One step, left leg support ({self.key})")
        fig.tight_layout()
        path = Path(path)
        fig.savefig(path, dpi=90)
        plt.close(fig)
        return path


def _swap_mirror(role: np.ndarray, odd: np.ndarray) -> np.ndarray:
    """Left/right leg angles from a role vector; on odd steps the right leg supports."""
    mirrored = np.concatenate([role[:, 6:] * MIRROR, role[:, :6] * MIRROR], axis=1)
    return np.where(odd, mirrored, role)


@functools.lru_cache(maxsize=8)
def read_json(path: str) -> dict:
    """A JSON file's content, read once per path (the reference chromosomes)."""
    return json.loads(Path(path).read_text())
