"""Replay: a real run's best gait simulated again, its HTML animation in real Chromium."""

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from gaitbench.results import schema

CHROMIUM = Path("/usr/bin/chromium")
#: Headless Chromium with every network path closed: the HTML must need none.
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--host-resolver-rules=MAP * ~NOTFOUND",
    "--proxy-server=http://127.0.0.1:9",
    "--enable-logging=stderr",
    "--v=0",
    "--window-size=1000,700",
    "--timeout=4000",
]
#: Chromium's own note on software WebGL reading pixels back, not a message of the page.
GPU_NOTE = "GL Driver Message"
QUICK_RUN = [
    "optimizer.pop_size=4",
    "optimizer.generations=1",
    "sim.max_seconds=2.0",
    "evaluator=serial",
    "final.worlds=2",
]


def _only_run_id(store: str) -> str:
    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=store)
    experiment = client.get_experiment_by_name("gaitbench")
    (run,) = client.search_runs([experiment.experiment_id])
    return run.info.run_id


def _artifacts(store: str, run_id: str, folder: str) -> set[str]:
    from mlflow.tracking import MlflowClient

    listed = MlflowClient(tracking_uri=store).list_artifacts(run_id, folder)
    return {Path(entry.path).name for entry in listed}


def _assert_picture(path: Path) -> None:
    """A PNG with content: not one flat colour."""
    import matplotlib.image

    pixels = matplotlib.image.imread(path)[..., :3]
    assert pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert pixels.mean(axis=2).std() > 0.05, f"{path} looks blank"


@pytest.mark.slow
def test_replay_renders_the_page_on_demand_and_reproduces_the_logged_best(cli, store, tmp_path):
    """A default run logs the two pictures but not the 3 MB page; ``gaitbench replay`` writes
    the page, logs it to the run, and gets the logged distance and fitness."""
    from mlflow.tracking import MlflowClient

    overrides = [*QUICK_RUN, f"tracker.tracking_uri={store}", f"output_dir={tmp_path}/run"]
    done = cli(overrides, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    run_id = _only_run_id(store)
    assert _artifacts(store, run_id, "replay") == {"filmstrip.png", "torso_path.png"}

    out = tmp_path / "replay"
    replayed = cli(["replay", run_id, "--tracking-uri", store, "--out", str(out)], tmp_path)
    assert replayed.returncode == 0, replayed.stderr[-2000:]
    assert "Outcome identical to the logged evaluation" in replayed.stdout
    metrics = MlflowClient(tracking_uri=store).get_run(run_id).data.metrics
    printed = re.search(r"distance (\S+) m, fitness (\S+)\n", replayed.stdout)
    assert printed[1] == f"{metrics[schema.DISTANCE]:.3f}"  # to the millimetre, as reported
    assert printed[2] == f"{metrics[schema.FINAL_BEST]:.4f}"
    for name in ("filmstrip.png", "torso_path.png", "joints.png"):
        _assert_picture(out / name)
    assert (out / "replay.html").stat().st_size > 100_000
    assert {"replay.html", "joints.png"} <= _artifacts(store, run_id, "replay")


@pytest.mark.slow
def test_replay_html_true_logs_the_page_with_every_run(cli, store, tmp_path):
    """``finish.replay_html=true`` renders the Meshcat page at the end of the run itself."""
    overrides = [*QUICK_RUN, "finish.replay_html=true", f"tracker.tracking_uri={store}"]
    done = cli([*overrides, f"output_dir={tmp_path}/run"], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    logged = _artifacts(store, _only_run_id(store), "replay")
    assert logged == {"replay.html", "filmstrip.png", "torso_path.png"}
    assert (tmp_path / "run" / "replay" / "replay.html").stat().st_size > 100_000


def test_an_unknown_run_id_is_one_line_and_exit_2(cli_here, store, tmp_path):
    """A mistyped run id: one line naming it, exit status 2, no traceback."""
    from mlflow.tracking import MlflowClient

    MlflowClient(tracking_uri=store).search_experiments()  # creates the store's tables
    done = cli_here(["replay", "0123456789abcdef", "--tracking-uri", store], tmp_path)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "gaitbench replay: error: no run '0123456789abcdef' in this store"
    ]


def test_a_missing_store_is_not_created(cli_here, tmp_path):
    """A mistyped sqlite path is an error, not a new empty store."""
    done = cli_here(["replay", "abc", "--tracking-uri", f"sqlite:///{tmp_path}/none.db"], tmp_path)
    assert done.returncode == 2 and "no MLflow store" in done.stderr
    assert not (tmp_path / "none.db").exists()


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """The reference gait replayed in this process for 2 s, beside the plain episode."""
    from gaitbench import replay
    from gaitbench.config import compose
    from gaitbench.evaluation import EvaluationPipeline

    cfg = compose(["sim.max_seconds=2.0"])
    pipeline = EvaluationPipeline(cfg)
    chromosome = pipeline.gait.reference()
    plain = pipeline.evaluate(chromosome)
    result = replay.render(cfg, chromosome, tmp_path_factory.mktemp("replay"), joints=False)
    return plain, result


@pytest.mark.slow
def test_the_meshcat_diagram_simulates_exactly_the_plain_one(rendered):
    """The visualizer only publishes: the episode is bit-identical to the optimisation's."""
    from gaitbench.replay import differences

    plain, result = rendered
    assert differences(plain.as_row(), result.evaluation) == []
    assert result.joints is None and len(result.files) == 3


@pytest.mark.slow
def test_the_pictures_alone_need_no_meshcat_and_simulate_exactly_the_plain_one(rendered, tmp_path):
    """``html=False`` (the tracker's default) logs states without Meshcat: same episode."""
    from gaitbench import replay
    from gaitbench.config import compose
    from gaitbench.evaluation import EvaluationPipeline

    plain, _ = rendered
    cfg = compose(["sim.max_seconds=2.0"])
    chromosome = EvaluationPipeline(cfg).gait.reference()
    result = replay.render(cfg, chromosome, tmp_path, joints=False, html=False)
    assert replay.differences(plain.as_row(), result.evaluation) == []
    assert result.html is None and [p.name for p in result.files] == [
        "filmstrip.png",
        "torso_path.png",
    ]
    assert not (tmp_path / "replay.html").exists()
    _assert_picture(result.filmstrip)


@pytest.mark.slow
@pytest.mark.skipif(
    not CHROMIUM.is_file(), reason="/usr/bin/chromium is absent (Debian package chromium)"
)
def test_the_html_renders_offline_in_headless_chromium(rendered, tmp_path):
    """Self-contained: no external resource, no console message, a robot on the screenshot."""
    html = rendered[1].html
    text = html.read_text()
    assert re.search(r"<(script|link|img)[^>]*(src|href)=[\"']?https?:", text) is None
    screenshot = tmp_path / "replay.png"
    done = subprocess.run(
        [
            str(CHROMIUM),
            *CHROMIUM_FLAGS,
            f"--user-data-dir={tmp_path / 'profile'}",
            f"--screenshot={screenshot}",
            html.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    console = [
        line for line in done.stderr.splitlines() if ":CONSOLE" in line and GPU_NOTE not in line
    ]
    assert console == []
    _assert_picture(screenshot)
    import matplotlib.image

    luminance = matplotlib.image.imread(screenshot)[..., :3].mean(axis=2)
    assert np.mean(luminance < 0.25) > 0.002, "no dark robot pixels on the light scene"


def _screenshot(url: str, folder: Path) -> Path:
    """Headless Chromium's picture of ``url``, with every network path closed."""
    screenshot = folder / "screenshot.png"
    done = subprocess.run(
        [
            str(CHROMIUM),
            *CHROMIUM_FLAGS,
            f"--user-data-dir={folder / 'profile'}",
            f"--screenshot={screenshot}",
            url,
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return screenshot


@pytest.mark.slow
@pytest.mark.skipif(
    not CHROMIUM.is_file(), reason="/usr/bin/chromium is absent (Debian package chromium)"
)
def test_the_camera_follows_the_robot_to_the_end_of_a_long_walk(tmp_path):
    """The reference gait's 12.5-s walk to the goal, opened at 12 s (``#t=12``): the robot (the
    near-black pixels, below the caption) is in the middle third of the picture, not cut off
    at its right edge, and so is the red goal line it has reached (at the start, its post is
    at the right edge): the picture is of the walk's end."""
    import matplotlib.image

    from gaitbench import replay
    from gaitbench.config import compose
    from gaitbench.evaluation import EvaluationPipeline

    cfg = compose([])
    chromosome = EvaluationPipeline(cfg).gait.reference()
    result = replay.render(cfg, chromosome, tmp_path, joints=False)
    assert result.evaluation.termination == "goal" and result.evaluation.sim_seconds > 12
    pixels = matplotlib.image.imread(_screenshot(f"{result.html.as_uri()}#t=12", tmp_path))
    below_caption = pixels[60:, :, :3]
    rows, columns = np.nonzero(below_caption.max(axis=2) < 0.3)
    red, green, blue = (below_caption[..., i] for i in range(3))
    red_rows, red_columns = np.nonzero((red > 0.5) & (green < 0.3) & (blue < 0.3))
    # The soles are red too: the goal's posts are the red well above the lowest dark pixels.
    posts = red_columns[red_rows < rows.max() - 60]
    for name, found in (("robot", columns), ("goal", posts)):
        assert len(found) > 200, f"no {name} on the picture"
        left, right = np.percentile(found, [5, 95]) / below_caption.shape[1]
        assert 1 / 3 < left and right < 2 / 3, f"the {name} spans {left:.2f}-{right:.2f} of it"


@pytest.mark.slow
def test_a_run_logged_before_the_servo_armature_replays_as_it_ran(cli, store, tmp_path):
    """An older run's config.yaml lacks ``armature`` and ``servo_discretization``; replay fills
    them with what such runs simulated (no armature, Drake's own PD) and gets the logged
    outcome, instead of failing or simulating today's defaults."""
    import yaml
    from mlflow.tracking import MlflowClient

    old_physics = ["sim.armature=0.0", "sim.servo_discretization=backward_euler"]
    overrides = [*QUICK_RUN, *old_physics, f"tracker.tracking_uri={store}"]
    done = cli([*overrides, f"output_dir={tmp_path}/run"], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    run_id = _only_run_id(store)
    artifact_uri = MlflowClient(tracking_uri=store).get_run(run_id).info.artifact_uri
    logged = Path(artifact_uri.removeprefix("file://")) / "config.yaml"
    config = yaml.safe_load(logged.read_text())
    del config["sim"]["armature"], config["sim"]["servo_discretization"]
    logged.write_text(yaml.safe_dump(config))

    replayed = cli(
        ["replay", run_id, "--tracking-uri", store, "--out", str(tmp_path / "r")], tmp_path
    )
    assert replayed.returncode == 0, replayed.stderr[-2000:]
    assert "Outcome identical to the logged evaluation" in replayed.stdout
