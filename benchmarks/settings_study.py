"""Which evaluation setting gives the best true value per core-second of optimisation?

Runs candidate evaluation settings (Drake's step, servo and integrator, K small-perturbation
worlds, MuJoCo) as real gaitbench sweeps, one experiment per candidate in one sqlite MLflow
store, with paired seeds (the same seed is the same problem instance and generation 1 for every
optimiser and candidate); then scores every run's best gait with ONE yardstick whatever the
candidate's own physics: Drake, discrete SAP, servo ``pd_constraint``, 1 ms, the 8 held-out
worlds of the run's seed (``gaitbench.final``'s true value of the default config). A run whose
own true value was computed with exactly that yardstick (same sim settings at the final step,
same gait and fitness, the same held-out worlds: checked per run) keeps its logged
``true/fitness``; the others (MuJoCo, ``servo=spring_damper``, CENIC) are re-simulated here.

    # (a) the sweeps, one candidate after another, resuming what finished (skip_finished),
    #     each candidate's experiment archived (gaitbench archive) when its sweep ends
    python benchmarks/settings_study.py run --store /work/runs/settings \\
        --candidates d8,d4,k2,mj --seeds 0-4 [--archive-dir docs/results/settings/archive --commit]
    # (b) the yardstick, appended per run to a JSON-lines file (a cut scoring resumes)
    python benchmarks/settings_study.py score --store /work/runs/settings \\
        --out docs/results/settings/scores.jsonl
    # (c, d) the table and the anytime figure, from the JSON lines alone
    python benchmarks/settings_study.py table docs/results/settings/scores.jsonl \\
        [--figure docs/results/settings/anytime.png] [--seeds 0-4]

Every sweep runs with ``evaluator=serial`` (one process, one core) under Hydra's basic
launcher (one job at a time). Core-seconds of a run are its logged ``time/run_seconds``: the
wall time of its optimisation loop (the true value's re-simulation is not counted), one
process on one core; ``time/episode_seconds`` (the episodes alone) is kept beside it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
import warnings
from collections import defaultdict
from pathlib import Path

import numpy as np
from hydra.experimental.callback import Callback

#: name -> (label, overrides). Order: the study's priority.
CANDIDATES: dict[str, tuple[str, list[str]]] = {
    "d8": ("Drake 8 ms (default)", []),
    "d4": ("Drake 4 ms", ["sim.time_step=0.004"]),
    "k2": ("Drake 8 ms, K = 2 small worlds", ["world=small"]),
    "mj": ("MuJoCo 2 ms (default)", ["sim=mujoco"]),
    "d8x2": ("Drake 8 ms, twice the evaluations (400)", ["budget.evaluations=400"]),
    "d2": ("Drake 2 ms", ["sim.time_step=0.002"]),
    "cenic": (
        "Drake CENIC 8 ms, contact 7e4 N/m, 2 s/m",
        [
            "sim.integration_scheme=cenic",
            "sim.point_contact_stiffness=70000.0",
            "sim.hunt_crossley_dissipation=2.0",
            "sim.final_time_step=null",  # its own true value would not be the yardstick's
        ],
    ),
    "servo": (
        "Drake 8 ms, servo=spring_damper",
        ["sim.servo=spring_damper", "sim.final_time_step=null"],
    ),
}
DEFAULT = "d8"
OPTIMIZERS = ["ga2", "ga4", "de", "resample"]
PROBLEM = "paper"
#: Each job's CPU seconds (CpuClock), in the store's folder.
CPU_FILE = "cpu.jsonl"
#: The yardstick's step (s): sim.final_time_step's Drake default.
YARDSTICK_STEP = 0.001


def experiment(name: str) -> str:
    return f"settings-{name}"


def seeds_of(text: str) -> list[int]:
    """``0-4`` or ``0,1,2`` -> the seeds."""
    if "-" in text:
        low, high = (int(v) for v in text.split("-"))
        return list(range(low, high + 1))
    return [int(v) for v in text.split(",")]


# --- (a) the sweeps ---------------------------------------------------------------------------


class CpuClock(Callback):
    """A Hydra callback (``hydra.callbacks``) appending each job's CPU seconds
    (``time.process_time``: the job's process, all its threads) and wall seconds to ``out``,
    keyed by the job's output folder (the run's ``gaitbench.output_dir`` tag). With the basic
    launcher and the serial evaluator the whole job, its optimisation and its true value, runs
    in that one process; the run loop's wall time is logged by the run itself."""

    def __init__(self, out: str) -> None:
        self.out = out
        self.started = (0.0, 0.0)

    def on_job_start(self, config, **kwargs) -> None:
        self.started = (time.process_time(), time.perf_counter())

    def on_job_end(self, config, job_return, **kwargs) -> None:
        cpu, wall = self.started
        row = {
            "experiment": str(config.tracker.experiment),
            "seed": int(config.seed),
            "optimizer": str(config.optimizer.get("name", config.optimizer.plugin)),
            "output_dir": str(config.hydra.runtime.output_dir),
            "cpu_seconds": round(time.process_time() - cpu, 3),
            "wall_seconds": round(time.perf_counter() - wall, 3),
            "status": str(getattr(job_return, "status", "")),
        }
        with open(self.out, "a") as file:
            file.write(json.dumps(row) + "\n")


def sweep_command(name: str, seeds: list[int], uri: str, optimizers: list[str]) -> list[str]:
    """The real CLI's multirun of one candidate: seed-major (every optimiser of a seed before
    the next seed); ``run`` adds ``skip_finished`` with the candidate's earlier sweeps."""
    _, overrides = CANDIDATES[name]
    return [
        sys.executable,
        "-m",
        "gaitbench",
        "--multirun",
        f"problem={PROBLEM}",
        "seed=" + ",".join(map(str, seeds)),
        "optimizer=" + ",".join(optimizers),
        "evaluator=serial",
        f"tracker.tracking_uri={uri}",
        f"tracker.experiment={experiment(name)}",
        "finish.replay=false",
        "+hydra.callbacks.cpu_clock._target_=settings_study.CpuClock",
        f"+hydra.callbacks.cpu_clock.out={Path(uri[len('sqlite:///') :]).parent / CPU_FILE}",
        *overrides,
    ]


def parents(uri: str, name: str) -> list[str]:
    """The candidate's sweeps (parent run ids) with at least one finished job run: what
    ``skip_finished``, ``archive`` and the scoring take (an experiment of sweeps is not a
    target itself; a sweep with no finished job is refused by the store)."""
    import mlflow

    client = mlflow.tracking.MlflowClient(uri)
    found = client.get_experiment_by_name(experiment(name))
    if found is None:
        return []
    runs = client.search_runs([found.experiment_id], max_results=50000)
    finished = {r.data.tags.get("mlflow.parentRunId") for r in runs if r.info.status == "FINISHED"}
    return [
        r.info.run_id
        for r in sorted(runs, key=lambda r: r.info.start_time)
        if "gaitbench.sweep_dir" in r.data.tags and r.info.run_id in finished
    ]


def run(args: argparse.Namespace) -> None:
    store = Path(args.store).resolve()
    store.mkdir(parents=True, exist_ok=True)
    uri = f"sqlite:///{store / 'mlflow.db'}"
    seeds = seeds_of(args.seeds)
    optimizers = args.optimizers.split(",")
    for name in args.candidates.split(","):
        command = sweep_command(name, seeds, uri, optimizers)
        done = parents(uri, name)
        if done:
            command.append(f"hydra.sweeper.skip_finished=[{','.join(done)}]")
        print(f"[{time.strftime('%H:%M:%S')}] {name}: {' '.join(command[1:])}", flush=True)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent)}
        status = subprocess.run(command, cwd=store, env=env, check=False).returncode
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        wall = time.perf_counter() - start
        line = {
            "candidate": name,
            "seeds": seeds,
            "optimizers": optimizers,
            "status": status,
            "wall_seconds": round(wall, 1),
            "cpu_seconds": round(cpu, 1),
            "ended": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        with (store / "launches.jsonl").open("a") as file:
            file.write(json.dumps(line) + "\n")
        print(f"[{time.strftime('%H:%M:%S')}] {name}: {json.dumps(line)}", flush=True)
        if args.archive_dir:
            archive(uri, name, Path(args.archive_dir).resolve(), args.commit)
        if status != 0:
            print(f"{name}: the sweep exited {status}; stopping", file=sys.stderr)
            raise SystemExit(status)


def archive(uri: str, name: str, folder: Path, commit: bool) -> None:
    """``gaitbench archive`` of the candidate's sweeps (everything they finished so far) into
    ``folder/<name>``, replacing the previous chunk's archive of it (git keeps that one);
    committed with ``commit``."""
    import shutil

    out = folder / name
    fresh = folder / f".{name}.new"
    shutil.rmtree(fresh, ignore_errors=True)
    command = [sys.executable, "-m", "gaitbench", "archive", *parents(uri, name)]
    command += ["--out", str(fresh), "--tracking-uri", uri]
    if subprocess.run(command, check=False).returncode != 0:
        print(f"{name}: the archive failed; the previous one stays", file=sys.stderr)
        return
    shutil.rmtree(out, ignore_errors=True)
    fresh.rename(out)
    if commit:
        git_commit([out], f"Settings study: archive of candidate {name} ({CANDIDATES[name][0]})")


def git_commit(paths: list[Path], message: str) -> None:
    """Commit only ``paths`` (``git commit --only``), retrying while another commit holds the
    index lock."""
    top = Path(__file__).resolve().parents[1]
    for attempt in range(10):
        subprocess.run(["git", "add", "-A", "--", *map(str, paths)], cwd=top, check=False)
        done = subprocess.run(
            ["git", "commit", "-q", "-m", message, "--only", "--", *map(str, paths)],
            cwd=top,
            check=False,
            capture_output=True,
            text=True,
        )
        if done.returncode == 0 or "nothing" in done.stdout + done.stderr:
            return
        time.sleep(3 + attempt)
    print(f"git commit failed: {done.stderr.strip()}", file=sys.stderr)


# --- (b) the yardstick ------------------------------------------------------------------------


def reference_config(seed: int):
    """The yardstick's config: the problem's default (Drake 8 ms, discrete SAP, pd_constraint,
    nominal world) for ``seed``; its true value runs it at ``sim.final_time_step`` (1 ms)."""
    from gaitbench.config import compose

    cfg = compose([f"problem={PROBLEM}", f"seed={seed}"])
    assert float(cfg.sim.final_time_step) == YARDSTICK_STEP, cfg.sim.final_time_step
    return cfg


def same_yardstick(run_cfg, ref_cfg) -> bool:
    """Whether the run's own true value is the yardstick's: the same sim settings at the final
    step, the same gait and fitness, and the same held-out worlds."""
    from omegaconf import OmegaConf

    from gaitbench.simulation import final_sim_config
    from gaitbench.world import held_out_worlds

    if run_cfg.sim.get("final_time_step") is None or run_cfg.sim.plugin != ref_cfg.sim.plugin:
        return False

    def plain(node):
        return OmegaConf.to_container(node, resolve=True)

    return (
        plain(final_sim_config(run_cfg.sim)) == plain(final_sim_config(ref_cfg.sim))
        and plain(run_cfg.gait) == plain(ref_cfg.gait)
        and plain(run_cfg.fitness) == plain(ref_cfg.fitness)
        and held_out_worlds(run_cfg) == held_out_worlds(ref_cfg)
    )


class Yardstick:
    """The true value of the default config (gaitbench.final.true_values' pipeline and worlds),
    one pipeline for all seeds (only the held-out worlds depend on the seed)."""

    def __init__(self) -> None:
        from omegaconf import OmegaConf

        from gaitbench.evaluation import EvaluationPipeline
        from gaitbench.simulation import final_sim_config

        cfg = reference_config(0)
        self.pipeline = EvaluationPipeline(OmegaConf.merge(cfg, {"sim": final_sim_config(cfg.sim)}))

    def score(self, genes: np.ndarray, seed: int) -> tuple[float, float, float]:
        """(mean fitness, survival share, CPU seconds) of ``genes`` over the seed's held-out
        worlds at 1 ms."""
        from gaitbench.evaluation import combine
        from gaitbench.world import held_out_worlds

        start = time.process_time()
        worlds = held_out_worlds(reference_config(seed))
        combined = combine([self.pipeline.evaluate(genes, w) for w in worlds], "mean", 1.0)
        return float(combined.fitness), float(combined.worlds_survived), time.process_time() - start


def anytime(evaluations: list[dict]) -> list[list[float]]:
    """(cumulative episode seconds, best so far as optimised) after each evaluation."""
    points, seconds, best = [], 0.0, -math.inf
    for row in evaluations:
        seconds += float(row.get("wall_seconds") or 0.0)
        fitness = float(row["fitness"])
        if math.isfinite(fitness):
            best = max(best, fitness)
        points.append([round(seconds, 3), round(best, 5)])
    return points


def score(args: argparse.Namespace) -> None:
    from gaitbench.results import schema
    from gaitbench.results.store import command_store, load_best

    uri = f"sqlite:///{Path(args.store).resolve() / 'mlflow.db'}"
    store = command_store(None, uri)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    clocks = {}
    cpu_file = Path(args.store).resolve() / CPU_FILE
    if cpu_file.exists():
        for line in cpu_file.read_text().splitlines():
            clock = json.loads(line)
            clocks[clock["output_dir"]] = clock
    done = set()
    if out.exists():
        done = {json.loads(line)["run_id"] for line in out.read_text().splitlines() if line}
    yardstick = None
    for name in args.candidates.split(","):
        runs = [record for parent in parents(uri, name) for record in store.sweep(parent).runs]
        for record in sorted(runs, key=lambda r: (int(r.seed), r.optimizer)):
            if record.run_id in done:
                continue
            with tempfile.TemporaryDirectory() as folder:
                cfg, best = load_best(store, record.run_id, Path(folder))
            seed = int(cfg.seed)
            genes = np.array([float(v) for v in best["genes"].values()])
            row = {
                "candidate": name,
                "label": CANDIDATES[name][0],
                "optimizer": record.optimizer,
                "seed": seed,
                "run_id": record.run_id,
                "sim": str(cfg.sim.plugin),
                "time_step": float(cfg.sim.time_step),
                "world_samples": int(cfg.world.samples),
                "as_optimised": record.metric(schema.FINAL_BEST),
                "loop_wall_seconds": record.metric(schema.RUN_SECONDS),
                "episode_seconds": record.metric(schema.EPISODE_SECONDS),
                "episodes": record.metric(schema.EPISODES_SIMULATED),
                "own_true": record.metric(schema.TRUE_FITNESS),
                "own_survival": record.metric(schema.TRUE_SURVIVAL),
                "own_true_time_step": record.metric(schema.TRUE_TIME_STEP),
                "commit": record.commit,
            }
            clock = clocks.get(record.tags.get("gaitbench.output_dir", ""))
            if clock is None:
                print(f"{name} {record.optimizer} seed {seed}: no CPU clock; left out")
                continue
            # The loop's share of the job's CPU: the job's CPU seconds times the loop's share
            # of the job's wall time (the machine's contention taken as even over the job).
            row["job_cpu_seconds"] = clock["cpu_seconds"]
            row["job_wall_seconds"] = clock["wall_seconds"]
            row["core_seconds"] = clock["cpu_seconds"] * min(
                1.0, row["loop_wall_seconds"] / clock["wall_seconds"]
            )
            if same_yardstick(cfg, reference_config(seed)) and math.isfinite(row["own_true"]):
                row.update(true=row["own_true"], survival=row["own_survival"], rescored=False)
                row["rescore_cpu_seconds"] = 0.0
            else:
                yardstick = yardstick or Yardstick()
                value, survival, cpu = yardstick.score(genes, seed)
                row.update(true=value, survival=survival, rescored=True)
                row["rescore_cpu_seconds"] = round(cpu, 2)
            row["anytime"] = anytime(record.evaluations)
            with out.open("a") as file:
                file.write(json.dumps(row) + "\n")
            print(
                f"{name} {row['optimizer']} seed {seed}: as optimised {row['as_optimised']:.3f}, "
                f"true {row['true']:.3f} (survival {row['survival']:.2f}"
                f"{', re-scored' if row['rescored'] else ''}), {row['core_seconds']:.0f} core-s",
                flush=True,
            )


def check(args: argparse.Namespace) -> None:
    """Re-score runs whose logged true value is the yardstick's and print both: they must be
    equal (the driver's re-scoring is the runs' own true value)."""
    rows = [json.loads(line) for line in Path(args.scores).read_text().splitlines() if line]
    from gaitbench.results.store import command_store, load_best

    store = command_store(None, f"sqlite:///{Path(args.store).resolve() / 'mlflow.db'}")
    yardstick = Yardstick()
    for row in [r for r in rows if not r["rescored"]][: args.runs]:
        with tempfile.TemporaryDirectory() as folder:
            _, best = load_best(store, row["run_id"], Path(folder))
        genes = np.array([float(v) for v in best["genes"].values()])
        value, survival, cpu = yardstick.score(genes, row["seed"])
        same = value == row["true"] and survival == row["survival"]
        print(
            f"{row['candidate']} {row['optimizer']} seed {row['seed']}: logged {row['true']!r}, "
            f"re-scored {value!r} ({cpu:.0f} CPU s): {'identical' if same else 'DIFFERENT'}"
        )


# --- (c) the table, (d) the figure -------------------------------------------------------------


def load(path: Path, seeds: list[int] | None) -> list[dict]:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line]
    if seeds is not None:
        rows = [r for r in rows if r["seed"] in seeds]
    return rows


def complete_seeds(rows: list[dict], candidate: str, optimizers: list[str]) -> list[int]:
    """The seeds with a run of every optimiser under ``candidate``."""
    have = defaultdict(set)
    for r in rows:
        if r["candidate"] == candidate:
            have[r["seed"]].add(r["optimizer"])
    return sorted(s for s, o in have.items() if set(optimizers) <= o)


def rank_biserial(differences: np.ndarray) -> float:
    """Matched-pairs rank-biserial correlation of paired differences (zeros dropped, as
    Wilcoxon's default): (R+ - R-) / (R+ + R-), in [-1, 1]."""
    from scipy.stats import rankdata

    d = differences[differences != 0]
    if d.size == 0:
        return 0.0
    ranks = rankdata(np.abs(d))
    return float((ranks[d > 0].sum() - ranks[d < 0].sum()) / ranks.sum())


def d_z(differences: np.ndarray) -> float:
    """Paired Cohen's d: mean difference over its standard deviation (NaN without spread)."""
    spread = float(np.std(differences, ddof=1)) if differences.size > 1 else 0.0
    return float(differences.mean()) / spread if spread > 0 else math.nan


def wilcoxon_p(differences: np.ndarray) -> float:
    from scipy.stats import wilcoxon

    if np.all(differences == 0) or differences.size < 2:
        return math.nan
    return float(wilcoxon(differences).pvalue)


def table(args: argparse.Namespace) -> str:
    from scipy.stats import kendalltau

    from gaitbench.analysis.stats import holm, median_iqr, share_interval, vargha_delaney_a

    rows = load(Path(args.scores), seeds_of(args.seeds) if args.seeds else None)
    optimizers = [o for o in OPTIMIZERS if any(r["optimizer"] == o for r in rows)]
    wanted = args.candidates.split(",") if getattr(args, "candidates", None) else CANDIDATES
    names = [n for n in CANDIDATES if n in wanted and any(r["candidate"] == n for r in rows)]
    cell = {(r["candidate"], r["optimizer"], r["seed"]): r for r in rows}
    # Only a complete paired block: the seeds that every candidate has for every optimiser.
    common = sorted(set.intersection(*(set(complete_seeds(rows, n, optimizers)) for n in names)))
    blocks = {n: common for n in names}
    lines = []
    lines.append(
        f"Per candidate and optimiser, over the paired block every candidate completed for "
        f"every optimiser: seeds {common}. true: mean fitness over the 8 held-out worlds in "
        "Drake at 1 ms (discrete SAP, pd_constraint), whatever the candidate's physics; "
        "[95 % percentile bootstrap CI of the "
        "mean]; optimism = as optimised - true; core-s: CPU seconds of the run's optimisation "
        "loop (one process, serial evaluator); true per core-h: mean true value / mean "
        "core-hours per run."
    )
    lines.append("")
    lines.append(
        "| candidate | optimiser | seeds | true: mean [95 % CI] | true: median | survival | "
        "as optimised | optimism | core-s per run | true per core-h |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|---|")
    summary: dict[tuple[str, str], dict] = {}
    for name in names:
        seeds = blocks[name]
        for optimizer in optimizers + ["all"]:
            opts = optimizers if optimizer == "all" else [optimizer]
            group = [cell[(name, o, s)] for o in opts for s in seeds if (name, o, s) in cell]
            if not group:
                continue
            true = np.array([r["true"] for r in group])
            fast = np.array([r["as_optimised"] for r in group])
            cost = np.array([r["core_seconds"] for r in group])
            mean, low, high = share_interval(true)
            per_hour = mean / (cost.mean() / 3600)
            summary[(name, optimizer)] = {"true": mean, "fast": fast.mean(), "cost": cost.mean()}
            label = CANDIDATES[name][0] if optimizer == optimizers[0] else ""
            lines.append(
                f"| {label} | {optimizer} | {len(seeds)} | {mean:.3f} [{low:.3f}, {high:.3f}] | "
                f"{median_iqr(true)[0]:.3f} | "
                f"{np.mean([r['survival'] for r in group]):.0%} | {fast.mean():.3f} | "
                f"{(fast - true).mean():+.3f} | {cost.mean():.0f} | {per_hour:.1f} |"
            )
    lines += [
        "",
        "Kendall's tau between the optimisers' ranking by mean true value and by mean fitness as "
        "optimised, per candidate (4 optimisers: tau moves in steps of 1/3; 1 = the same order):",
        "",
        "| candidate | order by true value | order as optimised | tau | p |",
        "|---|---|---|---|---|",
    ]
    for name in names:
        if not all((name, o) in summary for o in optimizers):
            continue
        true = [summary[(name, o)]["true"] for o in optimizers]
        fast = [summary[(name, o)]["fast"] for o in optimizers]
        tau = kendalltau(true, fast)
        by_true = " > ".join(o for _, o in sorted(zip(true, optimizers, strict=True))[::-1])
        by_fast = " > ".join(o for _, o in sorted(zip(fast, optimizers, strict=True))[::-1])
        lines.append(
            f"| {CANDIDATES[name][0]} | {by_true} | {by_fast} | {tau.statistic:+.2f} | "
            f"{tau.pvalue:.2f} |"
        )
    # Paired tests of the comparisons (candidate, baseline): by default every candidate against
    # the default; per optimiser (the declared family: every comparison x optimiser, Holm over
    # all of them) and pooled over optimisers (pairs = optimiser x seed; Holm over the
    # comparisons).
    comparisons = [tuple(c.split(":")) for c in args.pairs.split(",")] if args.pairs else None
    comparisons = comparisons or [(name, DEFAULT) for name in names if name != DEFAULT]
    tests = []
    for name, baseline in comparisons:
        seeds = sorted(set(blocks.get(name, [])) & set(blocks.get(baseline, [])))
        for optimizer in optimizers + ["all"]:
            opts = optimizers if optimizer == "all" else [optimizer]
            pairs = [
                (cell[(name, o, s)], cell[(baseline, o, s)])
                for o in opts
                for s in seeds
                if (name, o, s) in cell and (baseline, o, s) in cell
            ]
            if not pairs:
                continue
            a = np.array([p[0]["true"] for p in pairs])
            b = np.array([p[1]["true"] for p in pairs])
            ca = np.array([p[0]["core_seconds"] for p in pairs])
            cb = np.array([p[1]["core_seconds"] for p in pairs])
            tests.append(
                {
                    "candidate": name,
                    "baseline": baseline,
                    "optimizer": optimizer,
                    "n": len(pairs),
                    "diff": float((a - b).mean()),
                    "median_diff": float(np.median(a - b)),
                    "dz": d_z(a - b),
                    "p": wilcoxon_p(a - b),
                    "rbc": rank_biserial(a - b),
                    "A": vargha_delaney_a(a, b),
                    "cost_ratio": float(ca.sum() / cb.sum()),
                }
            )
    for family in ("per optimiser", "pooled"):
        members = [t for t in tests if (t["optimizer"] == "all") == (family == "pooled")]
        adjusted = holm([t["p"] for t in members]) if members else []
        m = int(np.isfinite([t["p"] for t in members]).sum()) if members else 0
        paired = "pairs = seeds" if family == "per optimiser" else "pairs = optimiser x seed"
        lines += [
            "",
            f"Paired Wilcoxon signed-rank tests of the true value, candidate against baseline "
            f"({family}; {paired}; two-sided; Holm over the {m} tests of this family). "
            "rbc: matched-pairs "
            "rank-biserial correlation (+1: the candidate better in every pair); A: "
            "Vargha-Delaney A (gaitbench.analysis.stats, unpaired); cost: the candidate's "
            "core-seconds over the baseline's on the same jobs; d_z: mean difference over its "
            "standard deviation.",
            "",
            "| candidate | baseline | optimiser | pairs | mean diff | median diff | d_z | p | "
            "p (Holm) | rbc | A | cost |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for t, p_holm in zip(members, adjusted, strict=True):
            lines.append(
                f"| {CANDIDATES[t['candidate']][0]} | {CANDIDATES[t['baseline']][0]} | "
                f"{t['optimizer']} | {t['n']} | "
                f"{t['diff']:+.3f} | {t['median_diff']:+.3f} | {t['dz']:+.2f} | {t['p']:.3f} | "
                f"{p_holm:.3f} | "
                f"{t['rbc']:+.2f} | {t['A']:.2f} | {t['cost_ratio']:.2f}x |"
            )
    mj = [r for r in rows if r["candidate"] == "mj" and math.isfinite(r.get("own_true", math.nan))]
    if mj:
        lines += [
            "",
            f"MuJoCo's own true value (MuJoCo, 2 ms, the same held-out worlds), {len(mj)} runs: "
            f"mean {np.mean([r['own_true'] for r in mj]):.3f}, survival "
            f"{np.mean([r['own_survival'] for r in mj]):.0%}; the same gaits in Drake at 1 ms "
            f"(the yardstick): {np.mean([r['true'] for r in mj]):.3f}, survival "
            f"{np.mean([r['survival'] for r in mj]):.0%}.",
        ]
    text = "\n".join(lines)
    if args.figure:
        figure(rows, names, optimizers, blocks, Path(args.figure))
    return text


def figure(rows, names, optimizers, blocks, path: Path) -> None:
    """Best-so-far fitness as optimised (mean over seeds) against core-seconds (each run's
    cumulative episode wall seconds scaled to end at its core-seconds), one panel per
    optimiser, one line per candidate; a dot at (mean core-seconds per run, mean true value)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(optimizers), figsize=(4 * len(optimizers), 3.6), sharey=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, optimizer in zip(np.atleast_1d(axes), optimizers, strict=True):
        for index, name in enumerate(names):
            group = [
                r
                for r in rows
                if r["candidate"] == name
                and r["optimizer"] == optimizer
                and r["seed"] in blocks[name]
            ]
            if not group:
                continue
            colour = colours[index % len(colours)]
            end = max(r["core_seconds"] for r in group)
            grid = np.linspace(0, end, 200)
            curves = []
            for r in group:
                # Episode wall seconds scaled so the run ends at its core-seconds (CPU).
                scale = r["core_seconds"] / max(r["anytime"][-1][0], 1e-9)
                t = np.array([p[0] for p in r["anytime"]]) * scale
                v = np.array([p[1] for p in r["anytime"]])
                idx = np.searchsorted(t, grid, side="right") - 1
                curves.append(np.where(idx >= 0, v[np.clip(idx, 0, None)], np.nan))
            with warnings.catch_warnings():  # before a run's first evaluation: no value yet
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.nanmean(np.array(curves), axis=0)
            ax.plot(grid, mean, color=colour, label=CANDIDATES[name][0])
            ax.plot(
                np.mean([r["core_seconds"] for r in group]),
                np.mean([r["true"] for r in group]),
                marker="o",
                color=colour,
                markeredgecolor="black",
            )
        ax.set_title(optimizer)
        ax.set_xlabel("core-seconds of optimisation")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("fitness (line: best so far as optimised; dot: true)")
    np.atleast_1d(axes)[-1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    p = commands.add_parser("run", help="the candidates' sweeps, one after another")
    p.add_argument("--store", default="/work/runs/settings")
    p.add_argument("--candidates", default=",".join(CANDIDATES))
    p.add_argument("--seeds", default="0-4")
    p.add_argument("--optimizers", default=",".join(OPTIMIZERS))
    p.add_argument("--archive-dir", help="archive each candidate's sweeps here after it")
    p.add_argument("--commit", action="store_true", help="git commit each archive")
    p.set_defaults(handler=run)
    p = commands.add_parser("score", help="every finished run's best gait with the yardstick")
    p.add_argument("--store", default="/work/runs/settings")
    p.add_argument("--candidates", default=",".join(CANDIDATES))
    p.add_argument("--out", required=True)
    p.set_defaults(handler=score)
    p = commands.add_parser("check", help="re-score runs whose logged true value is used")
    p.add_argument("scores")
    p.add_argument("--store", default="/work/runs/settings")
    p.add_argument("--runs", type=int, default=1)
    p.set_defaults(handler=check)
    p = commands.add_parser("table", help="the table (and figure) from the scores")
    p.add_argument("scores")
    p.add_argument("--seeds", help="only these seeds, e.g. 0-4")
    p.add_argument("--candidates", help="only these candidates (default: all that ran)")
    p.add_argument("--figure", help="write the anytime figure here (PNG)")
    p.add_argument(
        "--pairs",
        help="the paired comparisons, candidate:baseline,... (default: each against d8)",
    )
    p.set_defaults(handler=lambda a: print(table(a)))
    args = parser.parse_args(argv)
    os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")
    args.handler(args)


if __name__ == "__main__":
    main()
