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
from pathlib import Path
from typing import Any

import numpy as np
from gaitbench_plugins.poly_tfs import engine
from gaitbench_plugins.poly_tfs.config import default_gait_config
from gaitbench_plugins.poly_tfs.equations import REFERENCE_PATH, gene_count, role_names
from gaitbench_plugins.poly_tfs.fitting import fit_reference
from gaitbench_plugins.poly_tfs.model import PolyTfsModel, read_json

from gaitbench.trajectory import LEG_JOINTS

#: Layouts whose reference chromosome ships in reference.json (others are fitted on demand).
SHIPPED = ({"parameterisation": "conditioned"}, {"parameterisation": "literal"})


def dense_rms(model: PolyTfsModel, chromosome: np.ndarray, params: engine.EngineParams) -> dict:
    """RMS error per joint against the engine on a 5 ms grid over the step (between samples)."""
    tau, truth = engine.steady_step_samples(params, sample_seconds=0.005)
    fitted, _ = model.step_angles(chromosome, tau)
    rms = np.sqrt(np.mean((fitted - truth) ** 2, axis=0))
    return dict(zip(role_names(), rms.tolist(), strict=True))


def main(argv: list[str] | None = None) -> None:
    """Regenerate reference.json and the step figure from the walking engine."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REFERENCE_PATH)
    parser.add_argument("--figure", type=Path, default=Path("docs/gait-model-step.png"))
    args = parser.parse_args(argv)

    params = engine.EngineParams()
    tau, angles = engine.steady_step_samples(params)
    samples = {"times": tau.tolist(), "angles": angles.tolist(), "columns": role_names()}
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
        unfitted = PolyTfsModel(cfg, reference=np.zeros(gene_count(cfg)))
        entry = dict(fit_reference(unfitted, samples))
        model = PolyTfsModel(cfg, reference=np.asarray(entry["values"]))
        entry["rms_dense"] = dense_rms(model, model.reference(), params)
        data["chromosomes"][model.key] = entry
        print(f"{model.key}: {len(entry['names'])} genes; RMS (mrad) at samples / dense:")
        for joint, rms in entry["rms_at_samples"].items():
            print(f"  {joint:20s} {1e3 * rms:7.2f} / {1e3 * entry['rms_dense'][joint]:7.2f}")
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {args.out}")
    read_json.cache_clear()
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    model = PolyTfsModel(default_gait_config())
    print(f"wrote {model.plot_step(model.reference(), args.figure)}")


if __name__ == "__main__":
    main()
