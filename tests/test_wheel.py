"""The built wheel carries conf/, the robot model and the reference chromosome, and runs alone."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent


@pytest.fixture(scope="module")
def wheel_site(tmp_path_factory) -> Path:
    """gaitbench built as a wheel and installed (without dependencies) into its own site dir."""
    dist = tmp_path_factory.mktemp("dist")
    site = tmp_path_factory.mktemp("site")
    pip = [sys.executable, "-m", "pip", "--quiet"]
    subprocess.run([*pip, "wheel", "--no-deps", "--wheel-dir", str(dist), str(ROOT)], check=True)
    (wheel,) = dist.glob("gaitbench-*.whl")
    subprocess.run([*pip, "install", "--no-deps", "--target", str(site), str(wheel)], check=True)
    return site


@pytest.mark.slow
def test_wheel_runs_outside_the_checkout(cli, quick, wheel_site, tmp_path, store):
    """From the installed wheel, in a directory far from the checkout, a whole run succeeds."""
    env = {"PYTHONPATH": str(wheel_site)}
    where = cli(["--info", "searchpath"], tmp_path, env=env)
    assert where.returncode == 0, where.stderr[-2000:]
    assert "pkg://gaitbench_conf" in where.stdout
    probe = subprocess.run(
        [
            sys.executable,
            "-c",
            "import gaitbench_conf, gaitbench_plugins; "
            "print(gaitbench_conf.__file__); print(gaitbench_plugins.__file__)",
        ],
        env={**os.environ, **env},
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert probe.returncode == 0, probe.stderr[-2000:]
    assert all(line.startswith(str(wheel_site)) for line in probe.stdout.split()), probe.stdout
    assert (wheel_site / "gaitbench" / "robot" / "darwin_op.urdf").is_file()
    out = cli(
        [*quick, f"tracker.tracking_uri={store}", f"output_dir={tmp_path}/out"], tmp_path, env=env
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert (tmp_path / "out" / "best_chromosome.json").is_file()
