"""The paper's "MATLAB" step: fit Eq. 1 and Eq. 2 to one recorded step of the reference walk.

``python -m gaitbench_plugins.poly_tfs.fit`` records the walking engine's commanded angles
of one steady step every 0.04 s, fits every equation (linear least squares for the
polynomials; nonlinear least squares from many starts for the Fourier series), writes
``reference.json`` (samples, chromosomes with gene names, RMS per joint) and a Fig. 2-like
PNG, and prints the fit errors.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from gaitbench_plugins.poly_tfs import default_gait_config, engine
from gaitbench_plugins.poly_tfs.model import (
    LEG,
    REFERENCE_PATH,
    PolyTfsModel,
    equations,
    frequency_bands,
)
from scipy.optimize import least_squares

from gaitbench.trajectory import LEG_JOINTS

#: Ridge weight on Fourier amplitudes: stops near-collinear terms from cancelling each other.
AMPLITUDE_RIDGE = 1e-5
#: Random starts per Fourier equation, on top of the grid over B.
RANDOM_STARTS = 12
#: Starts, best by their linear solve, that the nonlinear least squares polishes.
POLISHED_STARTS = 6
#: Layouts whose reference chromosome ships in reference.json (others are fitted on demand).
SHIPPED = ({"parameterisation": "conditioned"}, {"parameterisation": "literal"})

_fitted: dict[str, dict] = {}


def _tfs_value(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    a, b, c = p[0::3], p[1::3], p[2::3]
    return (a * np.sin(np.outer(t, b) + c)).sum(axis=1)


def _linear_start(b: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """For fixed frequencies Eq. 2 is linear in (A cos C, A sin C): solve that exactly."""
    basis = np.concatenate([np.sin(np.outer(t, b)), np.cos(np.outer(t, b))], axis=1)
    ridge = np.sqrt(AMPLITUDE_RIDGE) * np.eye(basis.shape[1])
    coef = np.linalg.lstsq(
        np.vstack([basis, ridge]), np.r_[y, np.zeros(basis.shape[1])], rcond=None
    )[0]
    alpha, beta = coef[: b.size], coef[b.size :]
    return np.stack([np.hypot(alpha, beta), b, np.arctan2(beta, alpha)], axis=1).ravel()


def fit_tfs(
    t: np.ndarray, y: np.ndarray, b_bounds: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """[A1, B1, C1, ...] minimising the squared error of Eq. 2 with B inside ``b_bounds``.

    Starts: a grid over B (four values per band, or increasing tuples over a free range) and
    random draws, each completed by the exact linear solve for A and C, then polished by
    ``scipy.optimize.least_squares``. Returned with A >= 0 and C in (-pi, pi].
    """
    terms = b_bounds.shape[0]
    if np.max(np.abs(y)) < 1e-9:
        return np.stack([np.zeros(terms), b_bounds.mean(axis=1), np.zeros(terms)], axis=1).ravel()
    lo, hi = b_bounds[:, 0], b_bounds[:, 1]
    grid = np.linspace(0.1, 0.9, 4)
    if np.allclose(lo, lo[0]) and np.allclose(hi, hi[0]):
        values = lo[0] + (hi[0] - lo[0]) * np.linspace(0.05, 0.95, 7)
        combos = np.array(np.meshgrid(*[values] * terms)).reshape(terms, -1).T
        starts = [c for c in combos if np.all(np.diff(c) > 0)]
    else:
        mesh = np.meshgrid(*[lo[i] + (hi[i] - lo[i]) * grid for i in range(terms)])
        starts = list(np.array(mesh).reshape(terms, -1).T)
    starts += [
        np.sort(rng.uniform(lo, hi)) if np.allclose(lo, lo[0]) else rng.uniform(lo, hi)
        for _ in range(RANDOM_STARTS)
    ]
    p_lo = np.stack([np.full(terms, -np.inf), lo, np.full(terms, -np.inf)], axis=1).ravel()
    p_hi = np.stack([np.full(terms, np.inf), hi, np.full(terms, np.inf)], axis=1).ravel()

    def residual(p: np.ndarray) -> np.ndarray:
        return np.r_[_tfs_value(p, t) - y, np.sqrt(AMPLITUDE_RIDGE) * p[0::3]]

    # Rank the starts by their exact linear solve, polish only the most promising ones.
    candidates = [
        np.clip(_linear_start(np.asarray(b), t, y), p_lo + 1e-9, p_hi - 1e-9) for b in starts
    ]
    ranked = sorted(candidates, key=lambda p: float(np.sum(residual(p) ** 2)))
    best, best_cost = None, np.inf
    for p0 in ranked[:POLISHED_STARTS]:
        result = least_squares(residual, p0, bounds=(p_lo, p_hi), x_scale="jac")
        if result.cost < best_cost:
            best, best_cost = result.x, result.cost
    a, b, c = best[0::3].copy(), best[1::3], best[2::3].copy()
    c = np.where(a < 0, c + np.pi, c)
    a = np.abs(a)
    c = np.angle(np.exp(1j * c))
    return np.stack([a, b, c], axis=1).ravel()


def fit_reference(gait_cfg: Any, samples: dict, seed: int = 0) -> dict:
    """Fit every equation of ``gait_cfg``'s layout to ``samples``; names, values, RMS per joint.

    ``samples`` holds step-local ``times`` and role-vector ``angles`` (support leg then
    swing leg, LEG order) of one left-support step.
    """
    model = PolyTfsModel(gait_cfg, reference=np.zeros(_gene_count(gait_cfg)))
    if model.key in _fitted:
        return _fitted[model.key]
    tau = np.asarray(samples["times"], dtype=float)
    angles = np.asarray(samples["angles"], dtype=float)
    half = model.step_seconds / 2
    u = (tau - half) / half if model.conditioned else tau
    t_tfs = tau - half if model.conditioned else tau
    rng = np.random.default_rng(seed)
    x = np.zeros(len(model.names))
    for row, eq in enumerate(model.poly_eqs):
        basis = u[:, None] ** np.arange(model.degree + 1)
        x[model.poly_index[row]] = np.linalg.lstsq(basis, angles[:, eq.slots[0]], rcond=None)[0]
    if model.conditioned:
        b_bounds = frequency_bands(model.terms, model.step_seconds)
    else:
        w = 2 * np.pi / model.step_seconds
        b_bounds = np.tile([0.0, model.cfg.bounds.literal_b_max * w], (model.terms, 1))
    for row, eq in enumerate(model.tfs_eqs):
        t_all = np.tile(t_tfs, len(eq.slots))
        y_all = np.concatenate([angles[:, s] for s in eq.slots])
        x[model.tfs_index[row].ravel()] = fit_tfs(t_all, y_all, b_bounds, rng)
    fitted, _ = model.evaluate(x, tau)
    rms = np.sqrt(np.mean((fitted - angles) ** 2, axis=0))
    entry = {
        "names": list(model.names),
        "values": x.tolist(),
        "rms_at_samples": dict(zip(_role_names(), rms.tolist(), strict=True)),
    }
    _fitted[model.key] = entry
    return entry


def samples_for(step_seconds: float, data: dict) -> dict:
    """The stored samples, or, for another step time, the engine's step re-recorded at it."""
    params = engine.EngineParams(**data["engine"])
    if abs(params.step_seconds - step_seconds) < 1e-9:
        return data["samples"]
    tau, angles = engine.steady_step_samples(replace(params, step_seconds=step_seconds))
    return {"times": tau.tolist(), "angles": angles.tolist()}


def _gene_count(gait_cfg: Any) -> int:
    eqs = equations(bool(gait_cfg.share_yaw), bool(gait_cfg.share_frontal))
    per_eq = {"poly": int(gait_cfg.poly_degree) + 1, "tfs": 3 * int(gait_cfg.tfs_terms)}
    return sum(per_eq[e.kind] for e in eqs)


def _role_names() -> list[str]:
    return [f"{role}.{joint}" for role in ("support", "swing") for joint in LEG]


def dense_rms(model: PolyTfsModel, chromosome: np.ndarray, params: engine.EngineParams) -> dict:
    """RMS error per joint against the engine on a 5 ms grid over the step (between samples)."""
    tau, truth = engine.steady_step_samples(params, sample_seconds=0.005)
    fitted, _ = model.step_angles(chromosome, tau)
    rms = np.sqrt(np.mean((fitted - truth) ** 2, axis=0))
    return dict(zip(_role_names(), rms.tolist(), strict=True))


def plot_step(chromosome: np.ndarray, path: str | Path, model: PolyTfsModel | None = None) -> Path:
    """Fig. 2-like PNG: every joint over one step, the reference samples against the curve."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = model or PolyTfsModel(default_gait_config())
    samples = json.loads(REFERENCE_PATH.read_text())["samples"]
    tau_s = np.asarray(samples["times"])
    angles = np.asarray(samples["angles"])
    tau = np.linspace(0.0, model.step_seconds, 200)
    curve, _ = model.step_angles(chromosome, tau)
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
    fig.suptitle(f"One step, left leg support ({model.key})")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> None:
    """Regenerate reference.json and the step figure from the walking engine."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REFERENCE_PATH)
    parser.add_argument("--figure", type=Path, default=Path("docs/gait-model-step.png"))
    args = parser.parse_args(argv)

    params = engine.EngineParams()
    tau, angles = engine.steady_step_samples(params)
    samples = {"times": tau.tolist(), "angles": angles.tolist(), "columns": _role_names()}
    data: dict[str, Any] = {
        "description": "Commanded angles of one steady left-support step of the walking "
        "engine (engine.py), sampled every 0.04 s, and the chromosomes fitted to them.",
        "engine": params.as_dict(),
        "samples": samples,
        "leg_joints": list(LEG_JOINTS),
        "chromosomes": {},
    }
    for overrides in SHIPPED:
        cfg = default_gait_config(**overrides)
        entry = dict(fit_reference(cfg, samples))
        model = PolyTfsModel(cfg, reference=np.asarray(entry["values"]))
        entry["rms_dense"] = dense_rms(model, model.reference(), params)
        data["chromosomes"][model.key] = entry
        print(f"{model.key}: {len(entry['names'])} genes; RMS (mrad) at samples / dense:")
        for joint, rms in entry["rms_at_samples"].items():
            print(f"  {joint:20s} {1e3 * rms:7.2f} / {1e3 * entry['rms_dense'][joint]:7.2f}")
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {args.out}")
    from gaitbench_plugins.poly_tfs.model import _read_json

    _read_json.cache_clear()
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    model = PolyTfsModel(default_gait_config())
    print(f"wrote {plot_step(model.reference(), args.figure, model)}")


if __name__ == "__main__":
    main()
