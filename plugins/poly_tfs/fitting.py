"""Fitting Eq. 1 and Eq. 2 to one recorded step: linear least squares for the polynomials,
nonlinear least squares from many starts for the Fourier series (the model fits a layout whose
reference is not shipped with this; ``fit.py`` refits the shipped ones)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from gaitbench_plugins.poly_tfs import engine
from gaitbench_plugins.poly_tfs.equations import frequency_bands, role_names
from scipy.optimize import least_squares

#: Ridge weight on Fourier amplitudes: stops near-collinear terms from cancelling each other.
AMPLITUDE_RIDGE = 1e-5
#: Random starts per Fourier equation, on top of the grid over B.
RANDOM_STARTS = 12
#: Starts, best by their linear solve, that the nonlinear least squares polishes.
POLISHED_STARTS = 6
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


def fit_reference(model: Any, samples: dict, seed: int = 0) -> dict:
    """Fit every equation of ``model``'s layout to ``samples``; names, values, RMS per joint.

    ``model`` is a :class:`~.model.PolyTfsModel` of the layout (its reference unused: a zero
    chromosome stands in); ``samples`` holds step-local ``times`` and role-vector ``angles``
    (support leg then swing leg, LEG order) of one left-support step.
    """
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
        "rms_at_samples": dict(zip(role_names(), rms.tolist(), strict=True)),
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
